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
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance
from fleetplan.model.scenario import Scenario
from fleetplan.routing.via import (
    MARGIN_M,
    boxed_in,
    candidate_encodings,
    head_on_vehicles,
    initial_encodings,
    keep_right_encoding,
    router_for,
    segments_clear_of_circles,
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


def test_a_plan_around_the_round_obstacle_is_verified() -> None:
    sc = Scenario.from_file(SCENARIOS / "round-obstacle.yaml")
    enc = initial_encodings(sc.vehicles, sc.separation_matrix(), _field(sc))[0]
    assert enc.n_via == 1
    p = fleetplan.plan(sc, seed=0)
    assert p.feasible and fleetplan.verify(sc, p).ok
