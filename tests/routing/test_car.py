"""Car routes with reverse gear (:mod:`fleetplan.routing.car.carpath`): the path words against closed forms,
and routes checked by an independent reading of their poses.

The route checker here shares nothing with the planner: from each pair of consecutive poses and
the piece's direction it reconstructs the one arc (or straight) that leaves the first pose
tangentially and arrives with the second pose's heading, checks that its chord points where such
an arc's chord must, takes its radius from the chord, and samples it densely for clearance.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fleetplan.geometry.bezier import CubicBezier
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car import carpath
from fleetplan.routing.car.carpath import (
    CarRoute,
    car_route,
    dubins_length,
    dubins_path,
    reeds_shepp_length,
    reeds_shepp_path,
)

CLCBS = Path("/work/shared/benchmarks/cl-cbs/map50by50/agents10/obstacle")


# -- an independent integrator and route checker ----------------------------------------------


def wrap(a: float | np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def drive(pose, segments, r: float) -> np.ndarray:
    """End pose after ``segments`` (steer, signed length): rotation about the turning centre."""
    x, y, h = (float(v) for v in pose)
    for steer, length in segments:
        if steer == 0:
            x, y = x + length * math.cos(h), y + length * math.sin(h)
            continue
        # The centre lies on the side the wheels point to, whichever way the car drives.
        cx, cy = x - steer * r * math.sin(h), y + steer * r * math.cos(h)
        a = steer * length / r
        dx, dy = x - cx, y - cy
        x = cx + dx * math.cos(a) - dy * math.sin(a)
        y = cy + dx * math.sin(a) + dy * math.cos(a)
        h += a
    return np.array([x, y, h])


def pose_error(a, b) -> float:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]), abs(float(wrap(a[2] - b[2]))))


def free_distance(points: np.ndarray, obstacles: ObstacleField) -> np.ndarray:
    """Distance (m) from points ``(M, 2)`` to the nearest obstacle or workspace edge."""
    d = np.full(len(points), np.inf)
    if len(obstacles.radii):
        dc = np.linalg.norm(points[:, None, :] - obstacles.centers[None], axis=-1) - obstacles.radii
        d = np.minimum(d, dc.min(axis=1))
    for poly in obstacles.polygons:
        d = np.minimum(d, shapely.distance(poly, shapely.points(points)))
    if obstacles.workspace is not None:
        x0, y0, x1, y1 = obstacles.workspace
        x, y = points[:, 0], points[:, 1]
        d = np.minimum(d, np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]))
    return d


def check_route(
    route: CarRoute, start, goal, r: float, obstacles: ObstacleField, reach: float
) -> dict[str, int]:
    """Every piece is one arc of radius >= r turning <= 90 deg, or a straight, driven one way,
    clear of the obstacles by ``reach``; ``d`` and ``length`` agree with it. Returns counts."""
    poses = route.poses
    k = len(poses)
    assert poses.shape == (k, 3) and route.d.shape == (k - 1, 2) and len(route.directions) == k - 1
    np.testing.assert_array_equal(poses[0], np.asarray(start, dtype=float))
    if k > 1:
        np.testing.assert_array_equal(poses[-1], np.asarray(goal, dtype=float))
    else:  # start and goal coincide (to 1e-9): an empty route
        assert pose_error(poses[0], goal) <= 1e-9 and route.length == 0.0
    total, arcs, reverse = 0.0, 0, 0
    for i in range(k - 1):
        p0, p1, s = poses[i], poses[i + 1], route.directions[i]
        assert s in (1, -1)
        tau0 = p0[2] + (0.0 if s > 0 else np.pi)  # travel direction at the piece's start
        delta = float(wrap(p1[2] - p0[2]))
        chord = p1[:2] - p0[:2]
        c = float(np.hypot(*chord))
        assert abs(delta) <= np.pi / 2 + 1e-9
        mid = np.array([math.cos(tau0 + delta / 2), math.sin(tau0 + delta / 2)])
        # A single primitive's chord points along the mean travel direction (a merged run
        # shorter than SHORT_PIECE_M may put it off by MERGE_TOLERANCE_M).
        tol = 1e-7 * max(1.0, c) + carpath.MERGE_TOLERANCE_M
        assert abs(mid[0] * chord[1] - mid[1] * chord[0]) <= tol, (i, poses)
        assert mid @ chord > 0, "piece driven against its direction"
        u = np.linspace(0.0, 1.0, max(2, int(c / 0.05) + 2))
        if abs(delta) < 1e-9:
            length, d_expected = c, c / 3
            pts = p0[:2] + u[:, None] * chord
        else:
            radius = c / (2 * math.sin(abs(delta) / 2))
            assert radius >= r * (1 - 1e-9), (radius, r)
            length = radius * abs(delta)
            d_expected = 4 / 3 * math.tan(abs(delta) / 4) * radius
            centre = p0[:2] + math.copysign(radius, delta) * np.array(
                [-math.sin(tau0), math.cos(tau0)]
            )
            a = u * delta
            rel = p0[:2] - centre
            pts = centre + np.stack(
                [
                    rel[0] * np.cos(a) - rel[1] * np.sin(a),
                    rel[0] * np.sin(a) + rel[1] * np.cos(a),
                ],
                -1,
            )
            arcs += 1
        np.testing.assert_allclose(route.d[i], [d_expected, d_expected], rtol=1e-6, atol=tol)
        assert free_distance(pts, obstacles).min() >= reach - tol - 1e-9, i
        total += length
        reverse += s < 0
    assert route.length == pytest.approx(total, rel=1e-6, abs=1e-3)
    return {"pieces": k - 1, "arcs": arcs, "reverse": reverse}


def controls(route: CarRoute) -> np.ndarray:
    """The cubics ``(K-1, 4, 2)`` (p0, p0 + d1 t0, p1 - d2 t1, p1) of the route's pieces."""
    p = route.poses
    flip = np.where(np.asarray(route.directions) > 0, 0.0, np.pi)
    t0 = p[:-1, 2] + flip
    t1 = p[1:, 2] + flip
    return np.stack(
        [
            p[:-1, :2],
            p[:-1, :2] + route.d[:, :1] * np.stack([np.cos(t0), np.sin(t0)], -1),
            p[1:, :2] - route.d[:, 1:] * np.stack([np.cos(t1), np.sin(t1)], -1),
            p[1:, :2],
        ],
        axis=-2,
    )


def max_bezier_curvature(route: CarRoute) -> float:
    """Largest |curvature| (1/m) of the route's cubics."""
    return float(np.abs(CubicBezier(controls(route)).curvature(np.linspace(0.0, 1.0, 801))).max())


def box(w: float = 30.0, h: float = 30.0, **kw) -> ObstacleField:
    return ObstacleField(workspace=(0.0, 0.0, w, h), **kw)


# -- path words -----------------------------------------------------------------------------------


def random_goals(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-12, 12, n), rng.uniform(-12, 12, n), rng.uniform(-np.pi, np.pi, n)]
    )


@pytest.mark.parametrize("reverse", [True, False])
def test_every_valid_word_ends_at_its_goal(reverse: bool) -> None:
    # All 44 Reeds-Shepp words (or all six Dubins words), not only the shortest: each formula
    # and each of its symmetry variants is checked wherever it claims a solution.
    r = 1.7
    goals = random_goals(300, seed=1)
    x, y, phi = goals[:, 0] / r, goals[:, 1] / r, goals[:, 2]
    if reverse:
        lengths, ok = carpath._rs_words(x, y, phi)
        steer = carpath.RS_STEER
    else:
        lengths, ok = carpath._dubins_words(x, y, phi)
        steer = carpath.DUBINS_STEER
        assert np.all(lengths[ok] >= 0)
    assert ok.any(axis=1).all(), "some goal has no word at all"
    assert ok.sum() > 2 * len(goals)
    for n, w in zip(*np.nonzero(ok)):
        end = drive((0, 0, 0), zip(steer[w], lengths[n, w] * r), r)
        assert pose_error(end, goals[n]) < 1e-6, (w, goals[n])


def test_shortest_paths_end_at_goal_from_any_start() -> None:
    rng = np.random.default_rng(2)
    for _ in range(60):
        start = np.r_[rng.uniform(-20, 20, 2), rng.uniform(-4, 4)]
        goal = np.r_[rng.uniform(-20, 20, 2), rng.uniform(-4, 4)]
        for path, length in (
            (reeds_shepp_path, reeds_shepp_length),
            (dubins_path, dubins_length),
        ):
            segs = path(start, goal, 2.5)
            assert segs.shape[1] == 2 and len(segs) <= 5
            assert set(segs[:, 0]) <= {-1.0, 0.0, 1.0}
            assert pose_error(drive(start, segs, 2.5), goal) < 1e-6
            assert np.abs(segs[:, 1]).sum() == pytest.approx(float(length(start, goal, 2.5)))
        assert np.all(dubins_path(start, goal, 2.5)[:, 1] > 0)


def test_closed_form_lengths() -> None:
    r = 3.0
    o = np.zeros(3)
    # Straight ahead and straight back.
    assert reeds_shepp_length(o, [10, 0, 0], r) == pytest.approx(10)
    assert dubins_length(o, [10, 0, 0], r) == pytest.approx(10)
    assert reeds_shepp_length(o, [-10, 0, 0], r) == pytest.approx(10)
    np.testing.assert_allclose(reeds_shepp_path(o, [-10, 0, 0], r), [[0, -10]], atol=1e-9)
    assert dubins_length(o, [-10, 0, 0], r) > 10 + 2 * np.pi * r - 1e-9  # must loop round
    # A quarter and a half circle: turning by theta takes at least r * theta, and the arc does it.
    for goal, expected in (([r, r, np.pi / 2], np.pi * r / 2), ([0, 2 * r, np.pi], np.pi * r)):
        assert reeds_shepp_length(o, goal, r) == pytest.approx(expected)
        assert dubins_length(o, goal, r) == pytest.approx(expected)
    np.testing.assert_allclose(reeds_shepp_path(o, [r, -r, -np.pi / 2], r), [[-1, np.pi * r / 2]])
    # Backing round a quarter circle to the right (heading turns left).
    assert reeds_shepp_length(o, [-r, r, -np.pi / 2], r) == pytest.approx(np.pi * r / 2)


def test_length_symmetries_and_bounds() -> None:
    r = 2.0
    g = random_goals(400, seed=3)
    o = np.zeros_like(g)
    rs = reeds_shepp_length(o, g, r)
    db = dubins_length(o, g, r)
    euclid = np.hypot(g[:, 0], g[:, 1])
    # Reversible, and symmetric under reflection and time flip.
    np.testing.assert_allclose(rs, reeds_shepp_length(g, o, r), atol=1e-9)
    np.testing.assert_allclose(rs, reeds_shepp_length(o, g * [1, -1, -1], r), atol=1e-9)
    np.testing.assert_allclose(rs, reeds_shepp_length(o, g * [-1, 1, -1], r), atol=1e-9)
    np.testing.assert_allclose(db, dubins_length(o, g * [1, -1, -1], r), atol=1e-9)
    assert np.all(rs <= db + 1e-9)
    assert np.mean(rs < db - 1e-3) > 0.5  # reverse gear usually helps
    assert np.all(db >= euclid - 1e-9) and np.all(rs >= euclid - 1e-9)
    # Turning by theta takes at least r * theta.
    assert np.all(rs >= r * np.abs(wrap(g[:, 2])) - 1e-9)


# -- routes ---------------------------------------------------------------------------------------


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


def test_pieces_split_long_turns_and_merge_short_runs() -> None:
    r = 2.0
    # A left turn of 270 degrees becomes three quarter arcs.
    pieces = carpath._pieces(np.array([[1, 1.5 * np.pi * r]]), r)
    assert len(pieces) == 3
    for p in pieces:
        assert len(p) == 1 and p[0][1] == pytest.approx(0.5 * np.pi * r)
    # Straight runs of the same direction are joined; 3 mm of straight after an arc joins it,
    # but a 3 cm arc after 5 m of straight would bend the piece by more than the tolerance.
    pieces = carpath._pieces(np.array([[0, 2.0], [0, 3.0], [1, 1.0], [0, 0.003]]), r)
    assert pieces == [[(0.0, 5.0)], [(1.0, 1.0), (0.0, 0.003)]]
    pieces = carpath._pieces(np.array([[0, 5.0], [1, 0.03], [0, 4.0]]), r)
    assert [len(p) for p in pieces] == [1, 1, 1]
    # A short run in reverse between forward runs cannot be merged: it is a manoeuvre of its own.
    pieces = carpath._pieces(np.array([[0, 2.0], [0, -0.03], [0, 4.0]]), r)
    assert [len(p) for p in pieces] == [1, 1, 1]
    # A 120 degree arc with 2 mm of opposite arc after it: merged, then split in two turns.
    segs = np.array([[1, 2 * np.pi / 3 * r], [-1, 0.002]])
    pieces = carpath._pieces(segs, r)
    assert len(pieces) == 2
    for p in pieces:
        assert sum(abs(s * ln) for s, ln in p) / r <= np.pi / 2 + 1e-9
    joined = [seg for p in pieces for seg in p]
    assert pose_error(drive((0, 0, 0), joined, r), drive((0, 0, 0), segs, r)) < 1e-12


@pytest.mark.skipif(not CLCBS.is_dir(), reason="CL-CBS benchmarks not available")
def test_clcbs_instance_routes() -> None:
    from fleetplan.model.scenario import Scenario

    sc = Scenario.from_file(CLCBS / "map_50by50_obst25_agents10_ex0.yaml")
    field = ObstacleField.from_scenario(sc)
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
    shuffle test's pocket, tests/test_obstacles.py): searched from the goal (``from_goal``), the
    route shuffles out and is driven back in. It is a valid route from start to goal; its
    cubics are the reversed route's, in reverse order; reversing twice gives it back."""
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


#: CL-CBS map100by100 agents50 ex1's agent27, moved to a small map: the goal faces a circle
#: 0.16 m clear of the 1.8 m disc and has the top wall 0.2 m behind it; every arc from it is
#: blocked within 0.2 m.
POCKET = {
    "field": ObstacleField(np.array([[9.82, 5.25]]), np.array([0.8]), workspace=(0, 0, 20, 10)),
    "start": np.array([4.0, 3.0, 0.0]),
    "goal": np.array([10.0, 8.0, -math.pi / 2]),
}


def test_a_pocket_too_tight_for_the_search_is_left_by_shuffling() -> None:
    """From the pocket every primitive is blocked within 0.2 m, so the search (its shortest
    move 0.15 m, on cells of 0.3 m and 5 degrees) cannot leave it; the shuffles do: forward and
    reverse in turn, every move turning the heading the same way, until a primitive is clear for
    1.5 m. The route built on them is valid (checked independently) and ends exactly at the
    goal, whichever end the search starts from."""
    field, start, goal = POCKET["field"], POCKET["start"], POCKET["goal"]
    collider = carpath._Collider(field, 1.8 + 0.03, 0.0)
    assert carpath.free_room(goal, 3.12, collider, True, 1.5) < 0.25
    moves = carpath.shuffle_out(goal, 3.12, collider)
    assert moves is not None and 4 <= len(moves) <= carpath.SHUFFLE_MOVES
    assert np.all(np.sign(moves[1:, 1]) == -np.sign(moves[:-1, 1]))  # forward and reverse in turn
    turns = moves[:, 0] * moves[:, 1]
    assert np.all(np.sign(turns) == np.sign(turns[0]))  # every move turns the same way
    end = drive(goal, moves, 3.12)
    assert carpath.free_room(end, 3.12, collider, True, 1.5) >= 1.5
    kw = {"clearance": 0.03, "resolution": 0.3, "max_expansions": 20000}
    for from_goal in (False, True):
        route = car_route(start, goal, 3.12, field, 1.8, from_goal=from_goal, **kw)
        assert route is not None and route.cusps >= len(moves) - 1
        check_route(route, start, goal, 3.12, field, 1.8)
        assert pose_error(route.poses[-1], goal) == 0.0
