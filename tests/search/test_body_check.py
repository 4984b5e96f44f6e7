"""The planner's final check of rectangular bodies: pairs, obstacles and the workspace.

Two of CL-CBS's cars (front 2 m, rear 1 m, width 2 m) drive head-on along one line, stop with
their rear axles ``gap`` m apart and back off again (one forward piece to a via-point, one
reverse piece to the goal: their bodies keep facing each other). Their front bumpers then are
``gap - 4`` m apart: at 3.6 m (1.8 m discs touching) the bodies overlap by 0.4 m, at 4.01 m they
clear by 1 cm. Every plan also goes through the independent verifier.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.build import build_plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.verification.judge import verify

CAR = {"front": 2.0, "rear": 1.0, "width": 2.0}
LIMITS = {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0, "allow_reverse": True}


def head_on(radius: float | None = None, **extra: Any) -> Scenario:
    """Cars a and b facing each other on y = 0, their starts 20 m apart, goals 12 m apart;
    CL-CBS's car, or discs of ``radius``."""
    body = {"footprint": CAR} if radius is None else {}
    disc = {} if radius is None else {"radius": radius}
    return Scenario.from_dict(
        {
            "name": "head-on bodies",
            "limits": LIMITS,
            **body,
            **extra,
            "vehicles": [
                {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [4.0, 0.0, 0.0], **disc},
                {"id": "b", "start": [20.0, 0.0, np.pi], "goal": [16.0, 0.0, np.pi], **disc},
            ],
        }
    )


def via_encoding(start, via, goal) -> VehicleEncoding:
    """Forward to ``via`` and reverse to ``goal``: one straight line, the heading kept."""
    return VehicleEncoding(
        np.asarray(start, dtype=float),
        np.asarray(goal, dtype=float),
        np.asarray([via], dtype=float),
        np.zeros((1, 3)),
        (1, -1),
    )


def meet(sc: Scenario, gap: float) -> Plan:
    """The final plan of both cars stopping with their poses ``gap`` m apart at x = 10 m (the
    drives are mirror images: they stop at the same time)."""
    problem = compile_problem(sc)
    encodings = [
        via_encoding(v.start, (10.0 + side * gap / 2, 0.0, v.start[2]), v.goal)
        for v, side in zip(sc.vehicles, (-1.0, 1.0))
    ]
    cand = Candidate.of(encodings, [e.initial() for e in encodings])
    return build_plan(SearchContext.start(problem, 0), cand, 0.01).plan


def closest_poses(p: Plan) -> float:
    a, b = (tr.samples.positions for tr in p.vehicles)
    return float(np.min(np.linalg.norm(a - b, axis=-1)))


def body_misses(p: Plan) -> list:
    return [v for v in p.violations if v.kind == "separation" and "bodies" in v.message]


def test_cars_whose_discs_touch_overlap_and_are_flagged() -> None:
    sc = head_on()
    p = meet(sc, 3.6)
    assert closest_poses(p) == pytest.approx(3.6, abs=1e-4)  # the stop falls between samples
    assert not p.feasible
    [v] = body_misses(p)
    assert v.vehicles == ("a", "b")
    # Bumpers at x = 10 -+ 1.8 + 2: overlapping by 0.4 m, at the middle, when both stop (the
    # drive is 8.2 m: 1 s up to 2 m/s, 3.1 s at it, 1 s down).
    assert v.amount == pytest.approx(0.4, abs=1e-3)
    assert v.position[0] == pytest.approx(10.0, abs=0.01) and abs(v.position[1]) < 1e-9
    assert v.time == pytest.approx(5.1, abs=0.02)
    assert "a and b bodies overlap by 0.400 m" in v.message
    report = verify(sc, p)
    assert not report.ok


def test_discs_that_clear_accept_what_the_bodies_reject() -> None:
    """The old disc model (1.8 m about the rear axle) passes poses 3.61 m apart; the cars'
    bodies overlap there by 0.39 m."""
    discs = head_on(radius=1.8)
    p = meet(discs, 3.61)
    assert p.feasible, [v.message for v in p.violations]
    assert verify(discs, p).ok
    cars = head_on()
    p = meet(cars, 3.61)
    assert not p.feasible
    [v] = body_misses(p)
    assert v.amount == pytest.approx(0.39, abs=1e-3)
    assert not verify(cars, p).ok


def test_cars_one_centimetre_apart_are_accepted() -> None:
    sc = head_on()
    p = meet(sc, 4.01)
    assert p.feasible, [v.message for v in p.violations]
    assert verify(sc, p).ok
    # The bodies keep facing each other in reverse: the sampled heading is the body's.
    a, b = (tr.samples.heading for tr in p.vehicles)
    assert np.allclose(np.cos(a), 1.0) and np.allclose(np.cos(b), -1.0)
    # With min_clearance 2 cm the same plan is 1 cm short.
    sc2 = head_on(min_clearance=0.02)
    p2 = meet(sc2, 4.01)
    [v] = body_misses(p2)
    assert v.amount == pytest.approx(0.01, abs=1e-3)
    assert "need 0.020 m apart" in v.message
    assert not verify(sc2, p2).ok


def test_the_pose_rule_holds_as_well_when_asked() -> None:
    """CL-CBS's fast rule: rear axles at least 4.4721 m apart; bodies 1 cm apart do not meet
    it, and the miss is a pose one (no body miss)."""
    sc = head_on(min_separation=4.4721)
    p = meet(sc, 4.01)
    assert not p.feasible and not body_misses(p)
    [v] = [v for v in p.violations if v.kind == "separation"]
    assert v.amount == pytest.approx(0.4621, abs=1e-3)
    assert "need 4.472 m" in v.message
    assert not verify(sc, p).ok


def drive(sc: Scenario, via: tuple[float, float, float]) -> Plan:
    """Vehicle 0 forward through ``via`` to its goal."""
    problem = compile_problem(sc)
    v = sc.vehicles[0]
    enc = VehicleEncoding(
        np.asarray(v.start, dtype=float),
        np.asarray(v.goal, dtype=float),
        np.asarray([via], dtype=float),
        np.zeros((1, 3)),
        (1, 1),
    )
    return build_plan(
        SearchContext.start(problem, 0), Candidate.of([enc], [enc.initial()]), 0.01
    ).plan


def one_car(**extra: Any) -> Scenario:
    return Scenario.from_dict(
        {
            "name": "one car",
            "limits": LIMITS,
            "footprint": CAR,
            **extra,
            "vehicles": [{"id": "a", "start": [0.0, 0.0, 0.0], "goal": [10.0, 0.0, 0.0]}],
        }
    )


@pytest.mark.parametrize(
    ("obstacle", "depth"),
    [
        ({"circle": {"center": [5.0, 1.15], "radius": 0.2}}, 0.05),
        ({"polygon": [[4.0, 0.97], [6.0, 0.97], [5.0, 3.0]]}, 0.03),
    ],
)
def test_a_body_side_that_clips_an_obstacle_is_flagged(obstacle: dict, depth: float) -> None:
    """Straight along y = 0: the pose passes the obstacle 1.15 m (0.97 m) away, the body's side
    at y = 1 m goes into it."""
    sc = one_car(obstacles=[obstacle])
    p = drive(sc, (5.0, 0.0, 0.0))
    assert not p.feasible
    [v] = p.violations
    assert v.kind == "obstacle" and v.vehicles == ("a",)
    assert "a's body hits obstacles[0]" in v.message
    assert v.amount >= depth - 1e-3
    if "circle" in obstacle:
        assert v.amount == pytest.approx(depth, abs=1e-3)
    assert not verify(sc, p).ok
    clear = one_car(obstacles=[_shifted(obstacle, 2 * depth)])
    p = drive(clear, (5.0, 0.0, 0.0))
    assert p.feasible, [v.message for v in p.violations]
    assert verify(clear, p).ok


def _shifted(obstacle: dict, dy: float) -> dict:
    """``obstacle`` moved ``dy`` m along y."""
    if "circle" in obstacle:
        (x, y), r = obstacle["circle"]["center"], obstacle["circle"]["radius"]
        return {"circle": {"center": [x, y + dy], "radius": r}}
    return {"polygon": [[x, y + dy] for x, y in obstacle["polygon"]]}


def test_a_body_corner_past_the_workspace_edge_is_flagged() -> None:
    """A swerve to y = 0.6 m carries the body's side past y = 1.5 m; the pose stays 0.9 m
    inside the edge."""
    sc = one_car(workspace=[-2.0, -1.5, 12.5, 1.5])
    p = drive(sc, (5.0, 0.6, 0.0))
    assert max(float(np.max(tr.samples.y)) for tr in p.vehicles) < 0.7
    assert not p.feasible
    [v] = p.violations
    assert v.kind == "workspace" and "a's body hits the workspace" in v.message
    assert v.amount > 0.05
    assert not verify(sc, p).ok
    wide = one_car(workspace=[-2.0, -1.5, 12.5, 1.8])
    p = drive(wide, (5.0, 0.6, 0.0))
    assert p.feasible, [v.message for v in p.violations]
    assert verify(wide, p).ok
