"""Tests of fleetplan.model.consistency: the cross-field checks, against closed-form distances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleetplan.model.consistency import (
    DRIVE_TIME_MAX_S,
    SEPARATION_TOLERANCE_M,
    check_consistency,
    separation_matrix,
)
from fleetplan.model.obstacles import Circle, Polygon
from fleetplan.model.scenario import Scenario, ScenarioError
from fleetplan.model.vehicle import Vehicle

LIMITS = {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0}


def vehicle(k: int, start: tuple[float, float], radius: float = 0.0) -> Vehicle:
    return Vehicle(
        id=f"v{k}", start=(*start, 0.0), goal=(start[0], start[1] + 50.0, 0.0), radius=radius
    )


def test_separation_matrix_closed_forms() -> None:
    radii = np.array([0.1, 0.2, 0.5])
    by_radii = separation_matrix(radii, None)
    assert by_radii == pytest.approx(np.array([[0, 0.3, 0.6], [0.3, 0, 0.7], [0.6, 0.7, 0]]))
    assert np.array_equal(by_radii, by_radii.T)
    fixed = separation_matrix(radii, 2.0)
    assert np.array_equal(fixed, 2.0 * (1 - np.eye(3)))
    assert separation_matrix(np.zeros(0), None).shape == (0, 0)


def test_scenario_separation_matches_the_matrix() -> None:
    doc = {
        "name": "three",
        "limits": LIMITS,
        "vehicles": [
            {"id": f"v{k}", "start": [3.0 * k, 0, 0], "goal": [3.0 * k, 9, 0], "radius": 0.1 * k}
            for k in range(3)
        ],
    }
    sc = Scenario.from_dict(doc)
    matrix = sc.separation_matrix()
    for i in range(3):
        for j in range(3):
            assert matrix[i, j] == sc.separation(i, j)
    assert matrix[1, 2] == pytest.approx(0.3)


@pytest.mark.parametrize("gap", [0.5, 0.5 - 0.5 * SEPARATION_TOLERANCE_M])
def test_discs_exactly_at_the_separation_are_allowed(gap: float) -> None:
    check_consistency([vehicle(0, (0, 0)), vehicle(1, (gap, 0))], None, (), 0.5)


def test_the_first_problem_is_named_and_the_rest_counted() -> None:
    vehicles = [vehicle(0, (0, 0), 0.2), vehicle(1, (0.3, 0), 0.2), vehicle(2, (0.6, 0), 0.2)]
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(
            {"name": "row", "limits": LIMITS, "vehicles": [v.to_dict() for v in vehicles]}
        )
    # Sum of radii 0.4: pairs (1,0) and (2,1) at 0.3 m are too close, (2,0) at 0.6 m is not;
    # the goals lie in the same row, so four problems in all.
    assert info.value.field == "vehicles[1].start"
    assert info.value.reason == (
        "0.3 m from vehicles[0].start, closer than the sum of radii 0.4 m (and 3 more problems)"
    )


def test_workspace_edges_are_inside() -> None:
    radius = 0.25
    bounds = (0.0, 0.0, 10.0, 100.0)
    touching = [vehicle(0, (radius, 1.0), radius), vehicle(1, (10.0 - radius, 1.0), radius)]
    check_consistency(touching, bounds, (), None)
    # Up to WORKSPACE_TOLERANCE_M (1e-6 m) outside still counts as inside.
    check_consistency([vehicle(0, (radius - 5e-7, 1.0), radius)], bounds, (), None)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(
            {
                "name": "edge",
                "workspace": list(bounds),
                "limits": LIMITS,
                "vehicles": [vehicle(0, (radius - 1e-5, 1.0), radius).to_dict()],
            }
        )
    # Its goal, straight ahead, leaves too: one more problem.
    assert str(info.value) == (
        "vehicles[0].start: disc leaves workspace [0, 0, 10, 100] (and 1 more problem)"
    )


def test_obstacle_clearance_uses_the_true_distance() -> None:
    # A disc of 0.5 m at distance d from a unit circle's centre overlaps when d < 1.5.
    circle = Circle(center=(0.0, 0.0), radius=1.0)
    d = 1.5
    angle = math.radians(30)
    at = (d * math.cos(angle), d * math.sin(angle))
    check_consistency([vehicle(0, at, 0.5)], None, (circle,), None)
    inside = (0.999 * at[0], 0.999 * at[1])
    with pytest.raises(ScenarioError, match=r"overlaps obstacles\[0\]"):
        Scenario.from_dict(
            {
                "name": "c",
                "limits": LIMITS,
                "vehicles": [vehicle(0, inside, 0.5).to_dict()],
                "obstacles": [circle.to_dict()],
            }
        )
    # A square: a point inside overlaps even with radius 0; one outside by 0.1 clears 0.09.
    square = Polygon(vertices=((0, 0), (1, 0), (1, 1), (0, 1)))
    check_consistency([vehicle(0, (1.1, 0.5), 0.09)], None, (square,), None)
    for start, radius in (((0.5, 0.5), 0.0), ((1.1, 0.5), 0.11)):
        with pytest.raises(ScenarioError, match=r"overlaps obstacles\[0\]"):
            Scenario.from_dict(
                {
                    "name": "p",
                    "limits": LIMITS,
                    "vehicles": [vehicle(0, start, radius).to_dict()],
                    "obstacles": [square.to_dict()],
                }
            )


def test_a_vehicle_must_move_but_a_full_turn_is_no_move() -> None:
    still = {"id": "s", "start": [1, 1, 0.0], "goal": [1, 1, 2 * math.pi]}
    doc = {"name": "still", "limits": LIMITS, "vehicles": [still]}
    with pytest.raises(ScenarioError, match=r"^vehicles\[0\]\.goal: equals its start pose"):
        Scenario.from_dict(doc)
    still["goal"] = [1, 1, math.pi / 2]  # turning on the spot is a move
    assert Scenario.from_dict(doc).vehicles[0].goal[2] == math.pi / 2


# -- the drive-time bound: memory grows with the time driven ----------------------------------
def _slow_scene(limits: dict, override: dict | None = None) -> dict:
    a = {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [10.0, 0.0, 0.0], "radius": 0.2}
    if override is not None:
        a["limits"] = override
    b = {"id": "b", "start": [0.0, 2.0, 0.0], "goal": [1.0, 2.0, 0.0], "radius": 0.2}
    return {"name": "slow", "limits": limits, "vehicles": [a, b]}


@pytest.mark.parametrize(
    ("limits", "override", "field", "seconds"),
    [
        ({"v_max": 1e-6, "a_t_max": 1.0, "a_r_max": 1.0}, None, "limits.v_max", "1e+07 s"),
        (
            {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
            {"v_max": 1e-4},
            "vehicles[0].limits.v_max",
            "1e+05 s",
        ),
        ({"v_max": 1.0, "a_t_max": 1e-9, "a_r_max": 1.0}, None, "limits.a_t_max", "2e+05 s"),
    ],
)
def test_a_drive_longer_than_the_limit_is_refused_naming_the_limit(
    limits: dict, override: dict | None, field: str, seconds: str
) -> None:
    with pytest.raises(ScenarioError) as err:
        Scenario.from_dict(_slow_scene(limits, override))
    assert str(err.value).startswith(f"{field}: "), err.value
    assert seconds in str(err.value) and "10000 s" in str(err.value), err.value


def test_a_slow_drive_within_the_limit_validates() -> None:
    # 10 m at 0.002 m/s: 5000 s, inside DRIVE_TIME_MAX_S.
    Scenario.from_dict(_slow_scene({"v_max": 0.002, "a_t_max": 1.0, "a_r_max": 1.0}))
    assert DRIVE_TIME_MAX_S == 10_000.0
