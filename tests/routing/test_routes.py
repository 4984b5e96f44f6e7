"""Car routes with reverse gear (:func:`fleetplan.routing.car.routes.car_route`), checked by an
independent reading of their poses (:func:`routing.car_checks.check_route`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from routing.car_checks import box, check_route, controls, max_bezier_curvature, pose_error

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.routes import car_route
from fleetplan.routing.car.words import dubins_length, reeds_shepp_length

CLCBS = Path("/work/shared/benchmarks/cl-cbs/map50by50/agents10/obstacle")


def test_open_space_route_is_one_word_and_smooth() -> None:
    field = box()
    start, goal = np.array([5.0, 5.0, 0.0]), np.array([20.0, 14.0, np.pi / 2])
    route = car_route(start, goal, 3.0, field, 1.0)
    assert route is not None
    counts = check_route(route, start, goal, 3.0, field, 1.1)
    assert counts["reverse"] == 0 and route.cusps == 0
    # The cheapest forward word is the Dubins path here.
    assert route.length == pytest.approx(float(dubins_length(start, goal, 3.0)), rel=1e-9)
    assert max_bezier_curvature(route) <= 1.05 / 3.0


def test_u_turn_is_two_quarter_arcs() -> None:
    r = 3.0
    route = car_route([0, 0, 0], [0, 2 * r, np.pi], r, ObstacleField(), 1.0)
    assert route is not None
    check_route(route, [0, 0, 0], [0, 2 * r, np.pi], r, ObstacleField(), 1.1)
    assert len(route.poses) == 3 and route.directions == (1, 1)
    np.testing.assert_allclose(route.poses[1], [r, r, np.pi / 2], atol=1e-9)
    np.testing.assert_allclose(route.d, 4 / 3 * np.tan(np.pi / 8) * r)
    assert route.length == pytest.approx(np.pi * r)


def test_same_start_and_goal_is_an_empty_route() -> None:
    route = car_route([4, 4, 1.0], [4, 4, 1.0], 3.0, box(), 1.0)
    assert route is not None and len(route.poses) == 1 and route.length == 0.0
    assert route.d.shape == (0, 2) and route.directions == ()


def test_facing_a_wall_needs_reverse() -> None:
    # 2 m between the disc and the east wall: too little to turn in (that needs r = 3 m), so
    # turning round to the goal behind takes reverse gear.
    reach, r = 1.9, 3.0
    field = box(30.0, 30.0)
    start = np.array([30.0 - reach - 2.0, 15.0, 0.0])
    goal = np.array([12.0, 15.0, np.pi])
    route = car_route(start, goal, r, field, 1.8)
    assert route is not None
    counts = check_route(route, start, goal, r, field, reach)
    assert counts["reverse"] >= 1 and route.directions[0] == -1
    assert max_bezier_curvature(route) <= 1.05 / r
    forward = car_route(start, goal, r, field, 1.8, allow_reverse=False)
    assert forward is None or forward.length > 1.5 * route.length


def test_straight_back_is_one_reverse_piece() -> None:
    field = box(30.0, 30.0)
    start, goal = np.array([26.0, 15.0, 0.0]), np.array([10.0, 15.0, 0.0])
    route = car_route(start, goal, 3.0, field, 1.8)
    assert route is not None
    check_route(route, start, goal, 3.0, field, 1.9)
    assert route.directions == (-1,) and route.length == pytest.approx(16.0)
    np.testing.assert_allclose(route.d, [[16 / 3, 16 / 3]])


def test_route_through_gap_between_circles() -> None:
    # A wall of overlapping circles across the map with one gap 4.6 m wide between their edges;
    # the car (disc of 1.9 m with clearance) has 0.8 m to spare in it.
    ys = np.r_[np.arange(15 - 3.1, -1, -1.2), np.arange(15 + 3.1, 31, 1.2)]
    field = box(
        30.0,
        30.0,
        centers=np.column_stack([np.full(ys.size, 15.0), ys]),
        radii=np.full(ys.size, 0.8),
    )
    start, goal = np.array([4.0, 6.0, 0.0]), np.array([26.0, 24.0, 0.0])
    route = car_route(start, goal, 3.0, field, 1.8)
    assert route is not None
    # Clear of the wall everywhere, so through the gap: there is no other way.
    check_route(route, start, goal, 3.0, field, 1.9)
    assert max_bezier_curvature(route) <= 1.05 / 3.0


def test_route_around_a_polygon() -> None:
    block = shapely.Polygon([(12, 8), (18, 8), (18, 22), (12, 22)])
    field = box(30.0, 30.0, polygons=(block,))
    start, goal = np.array([5.0, 15.0, 0.0]), np.array([25.0, 15.0, 0.0])
    route = car_route(start, goal, 3.0, field, 1.0)
    assert route is not None
    check_route(route, start, goal, 3.0, field, 1.1)
    assert route.length > 20.0


def test_start_or_goal_not_free_gives_none() -> None:
    field = box(30.0, 30.0, centers=np.array([[10.0, 10.0]]), radii=np.array([1.0]))
    assert car_route([10.5, 10, 0], [20, 20, 0], 3.0, field, 1.0) is None
    assert car_route([20, 20, 0], [1.0, 15, 0], 3.0, field, 1.0) is None  # goal disc leaves box


def test_walled_in_goal_gives_none_quickly() -> None:
    ring = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    centers = np.column_stack([20 + 4 * np.cos(ring), 20 + 4 * np.sin(ring)])
    field = ObstacleField(centers=centers, radii=np.full(40, 0.8))
    assert car_route([5, 5, 0], [20, 20, 0], 3.0, field, 1.0, max_expansions=2000) is None


def test_deterministic() -> None:
    field = ObstacleField(
        centers=np.array([[12.0, 11.0], [16.0, 14.0]]), radii=np.array([1.0, 1.0])
    )
    a = car_route([3, 3, 0.3], [25, 20, -2.0], 3.0, field, 1.5)
    b = car_route([3, 3, 0.3], [25, 20, -2.0], 3.0, field, 1.5)
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.poses, b.poses)
    assert a.directions == b.directions and a.length == b.length


def test_bad_arguments_are_named() -> None:
    field = box()
    with pytest.raises(ValueError, match="start"):
        car_route([1, 2], [5, 5, 0], 3.0, field, 1.0)
    with pytest.raises(ValueError, match="goal"):
        car_route([5, 5, 0], [5, np.nan, 0], 3.0, field, 1.0)
    with pytest.raises(ValueError, match="turn_radius"):
        car_route([5, 5, 0], [9, 9, 0], 0.0, field, 1.0)
    with pytest.raises(ValueError, match="clearance"):
        car_route([5, 5, 0], [9, 9, 0], 3.0, field, 1.0, clearance=-0.1)
    with pytest.raises(TypeError, match="obstacles"):
        car_route([5, 5, 0], [9, 9, 0], 3.0, [], 1.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="max_expansions"):
        car_route([5, 5, 0], [9, 9, 0], 3.0, field, 1.0, max_expansions=10.5)  # type: ignore[arg-type]


@pytest.mark.skipif(not CLCBS.is_dir(), reason="CL-CBS benchmarks not available")
def test_clcbs_instance_routes() -> None:
    from fleetplan.model.scenario import Scenario

    sc = Scenario.from_file(CLCBS / "map_50by50_obst25_agents10_ex0.yaml")
    field = ObstacleField.from_model(sc.obstacles, sc.workspace)
    r = 3.3
    for v in sc.vehicles:
        route = car_route(v.start, v.goal, r, field, 1.8, clearance=0.1)
        assert route is not None, v.id
        check_route(route, v.start, v.goal, r, field, 1.9)
        assert max_bezier_curvature(route) <= 1.05 / r


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.tuples(st.floats(5, 25), st.floats(5, 25), st.floats(-np.pi, np.pi)),
    st.tuples(st.floats(5, 25), st.floats(5, 25), st.floats(-np.pi, np.pi)),
)
def test_any_pose_pair_in_an_empty_box_is_joined(start, goal) -> None:
    field = box(30.0, 30.0)
    route = car_route(start, goal, 3.0, field, 1.0)
    assert route is not None
    # A route of one pose: start and goal coincide up to the route's noise level (a turn of
    # 6e-8 rad on the spot was found by hypothesis; its piece is dropped as noise).
    assert pose_error(route.poses[-1], goal) <= (0.0 if len(route.poses) > 1 else 1e-6)
    check_route(route, start, goal, 3.0, field, 1.1)
    assert route.length >= float(reeds_shepp_length(start, goal, 3.0)) - 1e-9


def test_route_into_a_pocket_is_searched_from_it_and_reversed() -> None:
    """A goal nose-up 0.2 m under the top wall with a circle 0.3 m behind its flank (the
    shuffle test's pocket, tests/geometry/test_obstacles.py): searched from the goal
    (``from_goal``), the route shuffles out and is driven back in. It is a valid route from
    start to goal; its cubics are the reversed route's, in reverse order; reversing twice gives
    it back."""
    field = ObstacleField(
        np.array([[25.8, 25.36]]), np.array([0.8]), workspace=(0.0, 0.0, 30.0, 30.0)
    )
    start, goal = np.array([20.0, 20.0, 0.0]), np.array([27.0, 28.0, 1.57])
    kw = {"clearance": 0.03, "resolution": 0.3, "max_expansions": 20000}
    route = car_route(start, goal, 3.12, field, 1.8, from_goal=True, **kw)
    assert route is not None and route.cusps >= 3
    check_route(route, start, goal, 3.12, field, 1.8)
    back = car_route(goal, start, 3.12, field, 1.8, **kw)
    assert back is not None
    np.testing.assert_array_equal(route.poses, back.poses[::-1])
    assert route.directions == tuple(-k for k in back.directions[::-1])
    np.testing.assert_allclose(controls(route), controls(back)[::-1, ::-1], atol=1e-12)
    twice = route.reversed().reversed()
    np.testing.assert_array_equal(twice.poses, route.poses)
    assert twice.directions == route.directions and np.array_equal(twice.d, route.d)
    with pytest.raises(ValueError, match="from_goal"):
        car_route(start, goal, 3.12, field, 1.8, allow_reverse=False, from_goal=True)
