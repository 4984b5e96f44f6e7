"""Initial routes (routing.via): head-on pairs keeping right, routes around obstacles, the
route shapes of reverse gear, boxed-in poses, and the visibility graph's segment test.

The one plan made here goes through the independent verifier (:func:`fleetplan.verify`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

import fleetplan
from fleetplan.geometry.bezier import CubicBezier
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance
from fleetplan.model.scenario import Scenario
from fleetplan.routing.via import (
    BOXED_TRAVEL_M,
    CAR_CLEARANCE,
    MARGIN_M,
    boxed_in,
    candidate_encodings,
    free_travel,
    head_on_vehicles,
    initial_encodings,
    keep_right_encoding,
    router_for,
    segments_clear_of_circles,
    straight_line,
)

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"
CAR_LIMITS = {"v_max": 2, "a_t_max": 1, "a_r_max": 1, "curvature_max": 1 / 3, "allow_reverse": True}


def _field(sc: Scenario) -> ObstacleField:
    return ObstacleField.from_model(sc.obstacles, sc.workspace)


def _limits(sc: Scenario) -> list:
    return [sc.vehicle_limits(i) for i in range(len(sc.vehicles))]


def _line(a: tuple[float, float, float], b: tuple[float, float, float]) -> VehicleEncoding:
    return VehicleEncoding.direct(np.array(a, dtype=float), np.array(b, dtype=float))


# -- head-on pairs -------------------------------------------------------------------------------
def test_head_on_vehicles_meet_along_one_line() -> None:
    sep = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    pair = [_line((0, 0, 0), (10, 0, 0)), _line((10, 0.5, np.pi), (0, 0.5, np.pi))]
    # A third one driving the same way as the first, beside it (2 m from the second): not
    # head-on with anybody.
    same_way = _line((0, -1.5, 0), (10, -1.5, 0))
    assert head_on_vehicles([*pair, same_way], sep) == [0, 1]
    # Lines 2 m apart (more than the separation): no conflict.
    apart = [_line((0, 0, 0), (10, 0, 0)), _line((10, 2.0, np.pi), (0, 2.0, np.pi))]
    assert head_on_vehicles(apart, sep[:2, :2]) == []


def test_keep_right_moves_the_midpoint_right_by_the_offset() -> None:
    enc = keep_right_encoding(_line((0, 0, 0), (10, 0, 0)), 1.5, ObstacleField())
    assert enc.directions == (1, 1)
    np.testing.assert_allclose(enc.via[0], [5.0, -1.5, 0.0], atol=1e-12)  # right of +x is -y
    # The offset is capped at 0.45 of the chord.
    short = keep_right_encoding(_line((0, 0, np.pi / 2), (0, 2, np.pi / 2)), 5.0, ObstacleField())
    np.testing.assert_allclose(short.via[0, :2], [0.9, 1.0], atol=1e-12)


def test_initial_encodings_of_a_swap_keep_right() -> None:
    """The paper's swap scene has no head-on pair; a generated two-vehicle swap along one line
    has: each vehicle's via-point lies right of its own travel direction, by the separation."""
    sc = Scenario.from_dict(
        {
            "name": "swap",
            "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
            "min_separation": 1.0,
            "vehicles": [
                {"id": "a", "start": [0, 0, 0], "goal": [10, 0, 0]},
                {"id": "b", "start": [10, 0, np.pi], "goal": [0, 0, np.pi]},
            ],
        }
    )
    a, b = initial_encodings(sc.vehicles, sc.separation_matrix(), _field(sc))
    np.testing.assert_allclose(a.via[0, :2], [5.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(b.via[0, :2], [5.0, 1.0], atol=1e-12)


# -- routes around obstacles ---------------------------------------------------------------------
def test_shelf_aisle_routes_pass_the_shelves_through_grown_corners() -> None:
    """Each forklift's straight line crosses the middle shelf: its initial route turns at
    corners of the shelves grown by its radius, and every leg of it keeps clear of them."""
    sc = Scenario.from_file(SCENARIOS / "shelf-aisle.yaml")
    field = _field(sc)
    encodings = initial_encodings(sc.vehicles, sc.separation_matrix(), field)
    for v, enc in zip(sc.vehicles, encodings):
        assert enc.n_via >= 1 and enc.directions == (1,) * (enc.n_via + 1)
        points = enc.poses()[:, :2]
        legs = shapely.LineString(points)
        for poly in field.polygons:
            assert legs.distance(poly) >= v.radius - 1e-9
        # Each via-point is at a grown corner: at least radius + MARGIN_M from every shelf.
        for p in enc.via[:, :2]:
            assert min(shapely.Point(p).distance(q) for q in field.polygons) >= v.radius + MARGIN_M


def test_segments_clear_of_circles_closed_form() -> None:
    """A segment from (-1, d) to (1, d) passes the origin at distance |d|."""
    d = np.array([0.5, 1.0, 1.5, -0.99])
    a = np.column_stack([np.full(4, -1.0), d])
    b = np.column_stack([np.full(4, 1.0), d])
    centers = np.zeros((1, 2))
    free = segments_clear_of_circles(a, b, centers, np.array([1.0]))
    np.testing.assert_array_equal(free, [False, True, True, False])
    np.testing.assert_array_equal(segments_clear_of_circles.reference(a, b, centers, [1.0]), free)
    np.testing.assert_allclose(segment_point_distance(a, b, centers[0]), np.abs(d))


def test_router_goes_around_a_circle_by_its_octagon() -> None:
    field = ObstacleField(np.array([[5.0, 0.0]]), np.array([1.0]))
    router = router_for(field, 0.0)
    assert router.route(np.array([0.0, 3.0]), np.array([10.0, 3.0])) == []  # clear line
    via = router.route(np.array([0.0, 0.0]), np.array([10.0, 0.0]))
    assert via is not None and len(via) >= 1
    pts = np.array([[0.0, 0.0], *via, [10.0, 0.0]])
    assert router.segments_free(pts[:-1], pts[1:]).all()


# -- route shapes --------------------------------------------------------------------------------
def test_candidate_encodings_forward_only_and_with_reverse_gear() -> None:
    base = {
        "name": "shapes",
        "workspace": [0, 0, 30, 20],
        "vehicles": [{"id": "v", "start": [5, 10, 0], "goal": [25, 10, 0], "radius": 0.5}],
    }
    forward = Scenario.from_dict({**base, "limits": {"v_max": 2, "a_t_max": 1, "a_r_max": 1}})
    shapes = candidate_encodings(forward.vehicles[0], forward.vehicle_limits(0), _field(forward))
    assert [s.directions for s in shapes] == [(1,)]
    lim = {"v_max": 2, "a_t_max": 1, "a_r_max": 1, "allow_reverse": True}
    rev = Scenario.from_dict({**base, "limits": lim})
    shapes = candidate_encodings(rev.vehicles[0], rev.vehicle_limits(0), _field(rev))
    # Forward; all reverse; backing out (3 ways), backing in (3), both (2 x 2).
    assert len(shapes) == 1 + 1 + 3 + 3 + 4
    assert set(shapes[1].directions) == {-1}  # (a turn-around via-point: two pieces)
    for s in shapes:
        np.testing.assert_array_equal(s.start, [5, 10, 0])
        np.testing.assert_array_equal(s.goal, [25, 10, 0])
    assert all(s.directions[0] == -1 for s in shapes[2:5])
    assert all(s.directions[-1] == -1 for s in shapes[5:8])


# -- boxed in ------------------------------------------------------------------------------------
def test_boxed_in_only_for_cars_in_a_pocket() -> None:
    """A car nose-up 0.2 m from the top wall with a circle behind its flank is boxed in at its
    start; the same pose for a vehicle without a turning radius is not reported, nor is a car
    in the open."""
    doc = {
        "name": "pocket",
        "limits": CAR_LIMITS,
        "obstacles": [{"circle": {"center": [25.8, 25.36], "radius": 0.8}}],
        "workspace": [0, 0, 30, 30],
        "vehicles": [
            {"id": "car", "start": [27.0, 28.0, 1.57], "goal": [20.0, 20.0, -1.57], "radius": 1.8},
            {
                "id": "free",
                "start": [10.0, 10.0, 0.0],
                "goal": [15.0, 10.0, 0.0],
                "radius": 1.8,
            },
        ],
    }
    sc = Scenario.from_dict(doc)
    out = boxed_in(sc.vehicles, _limits(sc), _field(sc))
    assert set(out) == {"car"} and set(out["car"]) == {"start"}
    assert out["car"]["start"] == pytest.approx(0.325, abs=0.03)
    no_turn = {k: v for k, v in CAR_LIMITS.items() if k != "curvature_max"}
    sc = Scenario.from_dict({**doc, "limits": no_turn})
    assert boxed_in(sc.vehicles, _limits(sc), _field(sc)) == {}


#: Issue 19, defect 11: a straight drive across a 20 m yard, its goal 0.6 m short of the wall
#: ahead (19 + 0.4 from the wall at 20).
YARD = {
    "name": "yard",
    "workspace": [0, 0, 20, 20],
    "limits": {"v_max": 2, "a_t_max": 2, "a_r_max": 2, "curvature_max": 0.5},
    "vehicles": [{"id": "a", "start": [1, 10, 0], "goal": [19, 10, 0], "radius": 0.4}],
}


def test_a_goal_is_measured_the_way_it_is_entered(caplog: pytest.LogCaptureFixture) -> None:
    """A goal reached forwards needs room behind it, not ahead: the wall 0.6 m in front of the
    yard's goal (20 - 19 - 0.4) is what the old measure saw, and is no pocket; the arcs into
    the goal, traced back, run clear for the whole reach. The plan (straight, 18 m from rest
    to rest at 2 m/s and 2 m/s^2: 18 / 2 + 2 / 2 = 10 s) comes without a warning."""
    sc = Scenario.from_dict(YARD)
    field, goal = _field(sc), np.array(sc.vehicles[0].goal, dtype=float)
    ahead = free_travel(goal, 0.4, 0.5, field, allow_reverse=False)
    assert ahead == pytest.approx(0.6, abs=0.026)  # straight ahead is the shortest way out
    assert free_travel(goal, 0.4, 0.5, field, allow_reverse=False, arriving=True) == 2.0
    assert boxed_in(sc.vehicles, _limits(sc), field) == {}
    with caplog.at_level("WARNING", logger="fleetplan"):
        p = fleetplan.plan(sc, seed=0)
    assert p.feasible and fleetplan.verify(sc, p).ok
    assert p.makespan == pytest.approx(10.0, abs=1e-3)
    assert not [r for r in caplog.records if "boxed in" in r.getMessage()]


def test_a_goal_backed_against_a_wall_is_boxed_in() -> None:
    """The same vehicle entering a goal 1 m from the wall behind it (forwards only): every
    arc into it, traced back, meets the wall after about 0.6 m (straight back 1 - 0.4; along
    the tightest arc of radius 2, 2 asin(0.6 / 2) = 0.609 m); with reverse gear it may back out
    of it the other way (and back in), so it is free."""
    doc = {**YARD, "vehicles": [{**YARD["vehicles"][0], "start": [10, 10, 0], "goal": [1, 10, 0]}]}
    sc = Scenario.from_dict(doc)
    out = boxed_in(sc.vehicles, _limits(sc), _field(sc))
    assert set(out) == {"a"} and set(out["a"]) == {"goal"}
    assert out["a"]["goal"] == pytest.approx(2 * np.arcsin(0.3), abs=0.026)
    assert out["a"]["goal"] < BOXED_TRAVEL_M
    rev = Scenario.from_dict({**doc, "limits": {**YARD["limits"], "allow_reverse": True}})
    assert boxed_in(rev.vehicles, _limits(rev), _field(rev)) == {}


# -- straight lines need no car route -------------------------------------------------------------
def test_a_straight_line_within_the_tolerance_keeps_the_curvature_limit() -> None:
    """Headings up to the tolerance min(0.05, curvature_max * chord / 8) off the chord: the
    cubic with (d1, d2) a third of the chord bends by at most (4 a + 2 b) / chord, 3/4 of
    curvature_max; beyond the tolerance the line is not taken for a car route."""
    field = ObstacleField()
    for chord, kappa in ((1.0, 1 / 3), (3.0, 0.5), (12.0, 0.5)):
        tol = min(0.05, kappa * chord / 8)
        start, goal = np.array([0.0, 0.0, 0.0]), np.array([chord, 0.0, 0.0])
        u = np.linspace(0.0, 1.0, 401)
        for a, b in ((tol, tol), (tol, -tol), (-tol, tol)):
            s, g = start + [0, 0, a], goal + [0, 0, b]
            assert straight_line(s, g, 0.3, kappa, field)
            bend = np.abs(CubicBezier.from_poses(s, g, chord / 3, chord / 3).curvature(u)).max()
            assert bend <= 0.76 * kappa
        assert not straight_line(start + [0, 0, 1.01 * tol], goal, 0.3, kappa, field)


def test_a_straight_line_keeps_the_car_clearance() -> None:
    """A circle beside the line: the line is a car's route while it keeps the car routes'
    clearance (radius + CAR_CLEARANCE from the circle's edge), not closer."""
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0])
    for gap, ok in ((0.5 + CAR_CLEARANCE + 1e-6, True), (0.5 + CAR_CLEARANCE - 1e-3, False)):
        field = ObstacleField(np.array([[5.0, 1.0 + gap]]), np.array([1.0]))
        assert straight_line(start, goal, 0.5, 0.5, field) is ok


def test_head_on_cars_keep_right_as_without_a_turning_radius() -> None:
    """Issue 19, defect 10: two cars head-on on lanes 0.5 m apart (separation 1 m). The car
    route of a straight drive is that straight line, which cannot pass the other car; it is not
    offered, so each car's only forward route shape is its keep-right route, as it is without
    curvature_max. A car that must turn still gets its car route."""
    lim = {"v_max": 2, "a_t_max": 2, "a_r_max": 2, "curvature_max": 0.5}
    sc = Scenario.from_dict(
        {
            "name": "passing",
            "limits": lim,
            "min_separation": 1.0,
            "vehicles": [
                {"id": "a", "start": [0, 0, 0], "goal": [12, 0, 0], "radius": 0.4},
                {"id": "b", "start": [12, 0.5, np.pi], "goal": [0, 0.5, np.pi], "radius": 0.4},
            ],
        }
    )
    field = _field(sc)
    initial = initial_encodings(sc.vehicles, sc.separation_matrix(), field)
    for i, enc in enumerate(initial):
        assert enc.n_via == 1  # keep right
        shapes = candidate_encodings(sc.vehicles[i], sc.vehicle_limits(i), field)
        assert len(shapes) == 1 and shapes[0].n_via == 0  # the straight line, replaced by it
    turn = Scenario.from_dict(
        {
            "name": "turn",
            "limits": lim,
            "vehicles": [{"id": "a", "start": [0, 0, 0], "goal": [12, 6, 1.5], "radius": 0.4}],
        }
    )
    shapes = candidate_encodings(turn.vehicles[0], turn.vehicle_limits(0), _field(turn))
    assert len(shapes) == 2


def test_a_plan_around_the_round_obstacle_is_verified() -> None:
    sc = Scenario.from_file(SCENARIOS / "round-obstacle.yaml")
    enc = initial_encodings(sc.vehicles, sc.separation_matrix(), _field(sc))[0]
    assert enc.n_via == 1
    p = fleetplan.plan(sc, seed=0)
    assert p.feasible and fleetplan.verify(sc, p).ok
