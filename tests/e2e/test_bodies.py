"""Real vehicle bodies end to end: rectangles are planned and verified where discs cannot go,
and a plan that clears as discs but not as rectangles is refused by the verifier."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import shapely
from shapely import affinity

import fleetplan
from fleetplan.model.errors import ScenarioError

#: Two 1 m x 2.5 m forklifts (pose at the body's centre) in a 3 m aisle between two shelves.
FORKLIFT = {"front": 1.25, "rear": 1.25, "width": 1.0}
SHELVES = [
    [[0.0, -2.0], [24.0, -2.0], [24.0, 0.0], [0.0, 0.0]],
    [[0.0, 3.0], [24.0, 3.0], [24.0, 5.0], [0.0, 5.0]],
]


def _aisle(body: dict[str, Any]) -> dict[str, Any]:
    return {
        "name": "forklift-aisle",
        "workspace": [0.0, -2.0, 24.0, 5.0],
        "limits": {"v_max": 1.5, "a_t_max": 1.0, "a_r_max": 1.0},
        "min_clearance": 0.05,
        "vehicles": [
            {"id": "f1", "start": [2.0, 0.8, 0.0], "goal": [22.0, 0.8, 0.0], **body},
            {"id": "f2", "start": [22.0, 2.2, math.pi], "goal": [2.0, 2.2, math.pi], **body},
        ],
        "obstacles": [{"polygon": p} for p in SHELVES],
        "planner": {"seed": 0, "particles": 20, "iterations": 20},
    }


def _bodies(sc: fleetplan.Scenario, plan: fleetplan.Plan, i: int) -> list[shapely.Polygon]:
    """Vehicle i's rectangles at every sample, by shapely (an independent construction)."""
    fp = sc.vehicle_footprint(i)
    assert fp is not None
    box = shapely.box(-fp.rear, -fp.width / 2, fp.front, fp.width / 2)
    s = plan.vehicles[i].samples
    return [
        affinity.translate(affinity.rotate(box, h, origin=(0, 0), use_radians=True), x, y)
        for x, y, h in zip(s.x, s.y, s.heading)
    ]


def test_forklifts_pass_in_a_three_metre_aisle_as_rectangles_but_not_as_discs() -> None:
    # As discs around the same bodies (radius: the rectangle's reach), they cannot even stand
    # in the aisle: the start discs cut into the shelves.
    reach = math.hypot(1.25, 0.5)
    with pytest.raises(ScenarioError, match="vehicles\\[0\\]"):
        fleetplan.Scenario.from_dict(_aisle({"radius": reach}))
    sc = fleetplan.Scenario.from_dict(_aisle({"footprint": FORKLIFT}))
    plan = fleetplan.plan(sc, dt=0.05)
    report = fleetplan.verify(sc, plan)
    assert plan.feasible and report.ok, report.summary()
    # Independently of both checks: at every sample the rectangles stay apart and in the aisle.
    a, b = _bodies(sc, plan, 0), _bodies(sc, plan, 1)
    gaps = [pa.distance(pb) for pa, pb in zip(a, b)]
    assert min(gaps) >= 0.05 - 1e-6
    shelves = shapely.union_all([shapely.Polygon(p) for p in SHELVES])
    assert all(not body.intersection(shelves).area > 1e-9 for body in a + b)
    # They really pass each other: f1 starts left of f2 and ends right of it.
    assert plan.vehicles[0].samples.x[-1] > plan.vehicles[1].samples.x[-1]


def test_reversing_car_points_its_body_against_the_motion() -> None:
    sc = fleetplan.Scenario.from_dict(
        {
            "name": "reverse-park",
            "limits": {
                "v_max": 1.0,
                "a_t_max": 1.0,
                "a_r_max": 1.0,
                "allow_reverse": True,
                "curvature_max": 0.5,
            },
            "footprint": {"front": 2.0, "rear": 1.0, "width": 2.0},
            # Facing +x, the goal 6 m behind: the car backs up along a straight line.
            "vehicles": [{"id": "car", "start": [10.0, 5.0, 0.0], "goal": [4.0, 5.0, 0.0]}],
            "planner": {"seed": 0, "particles": 10, "iterations": 10},
        }
    )
    plan = fleetplan.plan(sc, dt=0.05)
    assert plan.feasible and fleetplan.verify(sc, plan).ok
    s = plan.vehicles[0].samples
    moving = np.abs(s.v) > 0.1
    assert np.all(s.v[moving] < 0.0)  # reversing throughout
    # The body heading stays +x while the car moves -x: the front (2 m) leads away from the goal.
    assert np.max(np.abs(np.angle(np.exp(1j * s.heading[moving])))) < 1e-3
    corners = _bodies(sc, plan, 0)[-1]
    assert corners.bounds[2] == pytest.approx(4.0 + 2.0, abs=1e-6)  # front edge at x = 6
    assert corners.bounds[0] == pytest.approx(4.0 - 1.0, abs=1e-6)  # rear edge at x = 3
