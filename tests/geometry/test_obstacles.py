"""Planning around static obstacles: example scenes, the paper's tangent via-points, the convex
hull property of Bezier curves, clearance whatever the seed, optimality against a grid search,
and an honest report when there is no way through.

Every plan made here goes through the independent verifier
(:func:`fleetplan.verification.judge.verify`).
"""

from __future__ import annotations

import re
from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fleetplan.geometry.bezier import CubicBezier
from fleetplan.geometry.obstacles import ObstacleField, hull_distance, segment_point_distance
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem, plan
from fleetplan.routing.via import (
    BOXED_TRAVEL_M,
    MARGIN_FRACTION,
    MARGIN_M,
    TIGHT_TRAVEL_M,
    boxed_in,
    candidate_encodings,
    free_travel,
    initial_encodings,
    tangent_via_points,
)
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import FleetCost, VehicleSpec
from fleetplan.search.solo import solo_optimum
from fleetplan.verification.judge import verify

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


def assert_verified(sc: Scenario, p) -> None:
    report = verify(sc, p)
    assert p.feasible, [v.message for v in p.violations]
    assert report.ok, report.summary()


def circle_clearance(points: np.ndarray, center, radius: float) -> float:
    """Smallest distance (m) from ``points`` ``(K, 2)`` to a circle's edge; negative = inside."""
    return float(np.min(np.linalg.norm(points - np.asarray(center, dtype=float), axis=-1)) - radius)


# -- example scenes -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "seed"),
    [
        ("round-obstacle", 0),
        ("round-obstacle", 1),
        ("round-obstacle", 2),
        ("shelf-aisle", 0),
        ("shelf-aisle", 1),
        ("mixed-yard", 0),
        ("mixed-yard", 1),
    ],
)
def test_example_scene_is_feasible_and_verified(name: str, seed: int) -> None:
    sc = Scenario.from_file(SCENARIOS / f"{name}.yaml")
    p = plan(sc, seed=seed)
    assert_verified(sc, p)
    if name == "mixed-yard":
        assert len(sc.vehicles) == 3 and len(sc.obstacles) == 5
    # Every circle is cleared by the vehicle's radius at every sample (checked here directly).
    for veh, traj in zip(sc.vehicles, p.vehicles):
        for obs in sc.obstacles:
            if hasattr(obs, "center"):
                assert (
                    circle_clearance(traj.samples.positions, obs.center, obs.radius + veh.radius)
                    >= -1e-9
                )
            else:
                poly = shapely.Polygon(obs.vertices)
                d = shapely.distance(poly, shapely.points(traj.samples.positions))
                assert float(d.min()) >= veh.radius - 1e-9
    if name == "round-obstacle":
        seg = p.vehicles[0].segments
        assert seg.shape == (2, 4, 2)  # one via-point
        # Consecutive pieces join with continuous position and heading (G1).
        assert np.allclose(seg[0, 3], seg[1, 0], atol=1e-12)
        t_in = seg[0, 3] - seg[0, 2]
        t_out = seg[1, 1] - seg[1, 0]
        cross = t_in[0] * t_out[1] - t_in[1] * t_out[0]
        assert abs(cross) <= 1e-9 * np.linalg.norm(t_in) * np.linalg.norm(t_out)
        assert np.dot(t_in, t_out) > 0
        # The path leaves and arrives along the pose headings (both 0 here).
        assert np.allclose(seg[0, 0], [0.0, 0.0]) and np.allclose(seg[-1, 3], [6.0, 0.0])
        assert abs(seg[0, 1, 1]) < 1e-12 and seg[0, 1, 0] > 0
        assert abs(seg[-1, 2, 1]) < 1e-12 and seg[-1, 2, 0] < 6.0


# -- the paper's tangent via-points (Fig. 2) ------------------------------------------------------
@pytest.mark.parametrize("r", [0.5, 1.0, 1.5, 2.5])
def test_tangent_via_points_closed_form(r: float) -> None:
    """Start (0, 0), goal (6, 0), circle of radius r at (3, 0).

    The tangent from (0, 0) to a circle of radius r whose centre is 3 away makes the angle
    asin(r / 3) with the centre line; by symmetry the goal's tangent meets it above the centre,
    at x = 3, y = 3 tan(asin(r / 3)) = r / sqrt(1 - r^2 / 9) (and mirrored below).
    """
    pts = tangent_via_points(np.array([0.0, 0.0]), np.array([6.0, 0.0]), np.array([3.0, 0.0]), r)
    assert len(pts) == 2
    y = 3.0 * np.tan(np.arcsin(r / 3.0))
    assert y == pytest.approx(r / np.sqrt(1.0 - r * r / 9.0), rel=1e-12)
    p_left, q_right = pts  # left of start -> centre first
    assert np.allclose(p_left, [3.0, y], atol=1e-12)
    assert np.allclose(q_right, [3.0, -y], atol=1e-12)
    # Each leg touches the circle: its distance to the centre is r.
    for v in pts:
        for end in ([0.0, 0.0], [6.0, 0.0]):
            line = shapely.LineString([end, v])
            assert line.distance(shapely.Point(3.0, 0.0)) == pytest.approx(r, abs=1e-9)


def test_tangent_via_points_off_axis_and_none_when_inside() -> None:
    # A general case: both legs are tangent to the circle and meet outside it.
    start, goal, c, r = np.array([0.5, -1.0]), np.array([7.0, 2.0]), np.array([3.5, 0.6]), 1.2
    pts = tangent_via_points(start, goal, c, r)
    assert len(pts) == 2
    for v in pts:
        assert np.hypot(*(v - c)) > r
        for end in (start, goal):
            assert shapely.LineString([end, v]).distance(shapely.Point(*c)) == pytest.approx(
                r, abs=1e-9
            )
    # The start inside the circle: no tangent, no candidate.
    assert tangent_via_points(np.array([3.2, 0.0]), goal, c, r) == []


def test_round_obstacle_route_uses_the_tangent_via_point() -> None:
    """The initial via-point of round-obstacle.yaml is the paper's P for the inflated circle."""
    sc = Scenario.from_file(SCENARIOS / "round-obstacle.yaml")
    field = ObstacleField.from_model(sc.obstacles, sc.workspace)
    enc = initial_encodings(sc.vehicles, sc.separation_matrix(), field)[0]
    assert enc.n_via == 1 and enc.directions == (1, 1)
    grown = (0.8 + 0.2) * (1 + MARGIN_FRACTION) + MARGIN_M
    y = 3.0 * np.tan(np.arcsin(grown / 3.0))
    assert enc.via[0, 0] == pytest.approx(3.0, abs=1e-12)
    assert abs(enc.via[0, 1]) == pytest.approx(y, rel=1e-12)
    assert enc.via[0, 2] == pytest.approx(0.0, abs=1e-12)  # bisector of the two legs


# -- convex hull property of Bezier curves -------------------------------------------------------
# Millimetre coordinates: GEOS misbehaves on subnormal floats (1e-192), which is no Bezier matter.
coord = st.integers(-5000, 5000).map(lambda k: k / 1000.0)


@settings(max_examples=200, deadline=None)
@given(
    cp=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    center=st.tuples(coord, coord),
    radius=st.floats(0.05, 2.0),
    vehicle_radius=st.floats(0.0, 0.5),
)
def test_convex_hull_clear_implies_curve_clear(cp, center, radius, vehicle_radius) -> None:
    """A cubic Bezier lies in the convex hull of its control polygon: if the hull is clear of the
    inflated circle, every point of the curve is."""
    cp = np.asarray(cp, dtype=float)
    hull = shapely.MultiPoint([tuple(p) for p in cp]).convex_hull
    grown = radius + vehicle_radius
    gap = hull.distance(shapely.Point(center))
    u = np.linspace(0.0, 1.0, 401)
    pts = CubicBezier(cp).point(u)  # (401, 2)
    # The library's curve is the Bernstein form (independent evaluation).
    b = np.stack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3], axis=-1)
    assert np.allclose(pts, b @ cp, atol=1e-12)
    # Every sample lies in the hull (up to rounding) ...
    assert float(shapely.distance(hull, shapely.points(pts)).max()) <= 1e-9
    if gap > grown:
        # ... so a clear hull means a clear curve.
        assert circle_clearance(pts, center, grown) >= gap - grown - 1e-9 > -1e-9


# -- a vehicle never cuts through an obstacle, whatever the seed ----------------------------------
@settings(
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    along=st.floats(0.3, 0.7),
    across=st.floats(-0.4, 0.4),
    radius=st.floats(0.3, 1.0),
    seed=st.integers(0, 2**16),
)
def test_blocked_vehicle_never_cuts_through(
    along: float, across: float, radius: float, seed: int
) -> None:
    """A circle on the straight line start -> goal; there is room around it inside the workspace.

    Whatever the plan, a feasible one clears the inflated circle at every sample, and any plan
    whose samples enter it says so (infeasible, naming ``obstacles[0]``).
    """
    length, vehicle_radius = 6.0, 0.2
    center = [along * length, across]
    doc = {
        "name": "blocked",
        "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
        "workspace": [-1.0, -3.0, length + 1.0, 3.0],
        "vehicles": [
            {
                "id": "v1",
                "start": [0.0, 0.0, 0.0],
                "goal": [length, 0.0, 0.0],
                "radius": vehicle_radius,
            }
        ],
        "obstacles": [{"circle": {"center": center, "radius": radius}}],
        "planner": {"seed": seed, "particles": 16, "iterations": 15},
    }
    sc = Scenario.from_dict(doc)
    # The straight line is blocked by construction (|across| < radius + vehicle radius).
    assert abs(across) < radius + vehicle_radius
    p = plan(sc)
    report = verify(sc, p)
    clearance = circle_clearance(p.vehicles[0].samples.positions, center, radius + vehicle_radius)
    if p.feasible:
        assert report.ok, report.summary()
        assert clearance >= -1e-9, f"feasible plan enters the obstacle by {-clearance:.4f} m"
    else:
        assert p.violations
        if clearance < 0:
            assert any(
                v.kind == "obstacle" and "obstacles[0]" in v.message for v in p.violations
            ), [v.message for v in p.violations]
            assert not report.ok


# -- near the best possible: swarm against a dense grid ------------------------------------------
def test_round_obstacle_swarm_within_3_percent_of_grid() -> None:
    """Single vehicle around one circle: the planner's variables, evaluated on the solo search's
    own cost, are within 3 % of the best of a ~100k point grid over (d1, d2, d1, d2, via)."""
    sc = Scenario.from_file(SCENARIOS / "round-obstacle.yaml")
    cfg = sc.planner
    obstacles = ObstacleField.from_model(sc.obstacles, sc.workspace)
    specs = [VehicleSpec.from_model(sc.vehicles[0], sc.vehicle_limits(0))]
    # The planner's context and solo stage, built and run as plan() does.
    ctx = SearchContext.start(compile_problem(sc), cfg.seed)
    solo = solo_optimum(ctx)
    solo_x = solo.best.xs
    encoding = solo.best.encodings[0]  # the route shape the solo stage chose
    # A cost on a grid twice as fine as the search's, the same for the grid and the swarm.
    fine = replace(ctx.cost, nodes_per_piece=2 * ctx.cost.nodes_per_piece)
    fc = FleetCost(specs, [encoding], np.zeros((1, 1)), obstacles, fine)
    assert fc.dim == 7  # d1, d2 of two pieces; x, y, heading of the via-point
    lo, hi = fc.lower, fc.upper
    solo = float(fc(solo_x[0][None])[0])

    chords = np.repeat(encoding.chords(), 2)
    d_axes = [np.linspace(0.1 * c, 0.8 * c, 4) for c in chords]
    via_axes = [
        np.linspace(lo[4], hi[4], 9),
        np.linspace(lo[5], hi[5], 9),
        np.linspace(lo[6], hi[6], 5),
    ]
    grid = np.stack(np.meshgrid(*d_axes, *via_axes, indexing="ij"), axis=-1).reshape(-1, 7)
    assert grid.shape[0] == 4**4 * 9 * 9 * 5
    costs = np.concatenate([fc(grid[k : k + 20_000]) for k in range(0, grid.shape[0], 20_000)])
    grid_best = float(costs.min())
    assert grid_best < 1e3  # the grid holds feasible paths

    # The final plan's variables, read back from its Bezier pieces.
    p = plan(sc)
    assert_verified(sc, p)
    seg = p.vehicles[0].segments
    tangent = seg[1, 1] - seg[1, 0]
    x = np.array(
        [
            np.linalg.norm(seg[0, 1] - seg[0, 0]),
            np.linalg.norm(seg[0, 3] - seg[0, 2]),
            np.linalg.norm(seg[1, 1] - seg[1, 0]),
            np.linalg.norm(seg[1, 3] - seg[1, 2]),
            *seg[0, 3],
            np.arctan2(tangent[1], tangent[0]),
        ]
    )
    assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)
    planned = float(fc(x[None])[0])
    ratios = {"solo": solo / grid_best, "plan": planned / grid_best}
    print(f"grid best {grid_best:.4f}, solo {solo:.4f}, plan {planned:.4f}, ratios {ratios}")
    assert solo <= 1.03 * grid_best, ratios
    assert planned <= 1.03 * grid_best, ratios


# -- no way through -------------------------------------------------------------------------------
def test_wall_across_the_workspace_is_reported() -> None:
    """A wall from the bottom to the top of the workspace between start and goal: infeasible,
    and the violation names the vehicle, the wall's index in the file, and a place in it."""
    doc = {
        "name": "wall",
        "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
        "workspace": [0.0, -2.0, 6.0, 2.0],
        "vehicles": [
            {"id": "truck", "start": [1.0, 0.0, 0.0], "goal": [4.2, 0.0, 0.0], "radius": 0.2}
        ],
        "obstacles": [
            {"circle": {"center": [5.5, 1.5], "radius": 0.2}},  # out of the way
            {"polygon": [[3.0, -2.0], [3.6, -2.0], [3.6, 2.0], [3.0, 2.0]]},  # the wall
            {"circle": {"center": [0.5, -1.5], "radius": 0.2}},  # out of the way
        ],
        "planner": {"particles": 12, "iterations": 10},
    }
    sc = Scenario.from_dict(doc)
    p = plan(sc)
    assert not p.feasible
    hits = [v for v in p.violations if v.kind == "obstacle"]
    assert hits, [v.message for v in p.violations]
    v = hits[0]
    assert v.vehicles == ("truck",)
    assert "truck" in v.message and "obstacles[1]" in v.message
    m = re.search(r"at \((-?\d+\.\d+), (-?\d+\.\d+)\) m", v.message)
    assert m, v.message
    assert (float(m.group(1)), float(m.group(2))) == pytest.approx(v.position, abs=0.006)
    wall = shapely.Polygon([[3.0, -2.0], [3.6, -2.0], [3.6, 2.0], [3.0, 2.0]])
    assert wall.distance(shapely.Point(v.position)) < 0.2  # the disc overlaps the wall there
    report = verify(sc, p)
    assert not report.ok
    assert report.failed("obstacle"), report.summary()


# -- boxed-in poses ------------------------------------------------------------------------------
#: CL-CBS's car under the default conversion: 2 m/s, 1 m/s^2, a 3 m turning radius, reverse gear.
CAR_LIMITS = {"v_max": 2, "a_t_max": 1, "a_r_max": 1, "curvature_max": 1 / 3, "allow_reverse": True}


def test_free_travel_closed_forms() -> None:
    """A disc of radius 1 at the origin heading +x, a circle of radius 0.5 at (2.5, 0): straight
    ahead it touches after 1 m. With (almost) no steering that is all it has forward; reverse
    gear adds the full reach behind it; steering away gets it past the circle."""
    field = ObstacleField(np.array([[2.5, 0.0]]), np.array([0.5]))
    pose = np.array([0.0, 0.0, 0.0])
    assert free_travel(pose, 1.0, 1e-9, field, allow_reverse=False) == pytest.approx(1.0, abs=0.025)
    assert free_travel(pose, 1.0, 1e-9, field, allow_reverse=True) == pytest.approx(2.0)
    # Curvature 1: the arc of radius 1 turns away; its far end at s = 2 is at
    # (sin 2, 1 - cos 2) = (0.91, 1.42), 2.18 m from the circle's centre (> 1.5).
    assert free_travel(pose, 1.0, 1.0, field, allow_reverse=False) == pytest.approx(2.0)
    # A wall 2.2 m ahead in a 4.4 m wide box: forward only, every arc hits it within 1.2 m.
    box = ObstacleField(workspace=(-2.2, -2.2, 2.2, 2.2))
    assert free_travel(pose, 1.0, 0.2, box, allow_reverse=False) <= 1.2 + 1e-9


def test_boxed_in_names_the_vehicle_and_pose() -> None:
    """A car parked nose-in between two circles it can only leave sideways is boxed in; the
    same car facing along the gap is not."""
    base = {
        "name": "boxed",
        "limits": CAR_LIMITS,
        "obstacles": [
            {"center": [10.0, 12.7], "radius": 0.8},
            {"center": [10.0, 7.3], "radius": 0.8},
        ],
        "workspace": [0, 0, 30, 20],
    }
    boxed = {
        **base,
        "vehicles": [
            {
                "id": "car",
                "start": [10.0, 10.0, np.pi / 2],
                "goal": [25.0, 10.0, 0.0],
                "radius": 1.8,
            }
        ],
    }
    sc = Scenario.from_dict(boxed)
    out = boxed_in(
        sc.vehicles,
        [sc.vehicle_limits(i) for i in range(len(sc.vehicles))],
        ObstacleField.from_model(sc.obstacles, sc.workspace),
    )
    assert set(out) == {"car"} and set(out["car"]) == {"start"}
    assert out["car"]["start"] < 0.5
    # The plan says so (and the planner logs a warning). Its pocket is 0.2 m wide, narrower
    # than the shuffle route's shortest step: nothing gets it out.
    p = plan(sc, time_limit=2.0)
    assert p.planner["boxed_in"] == out
    assert not p.feasible and not verify(sc, p).ok
    free = {**boxed, "vehicles": [{**boxed["vehicles"][0], "start": [10.0, 10.0, 0.0]}]}
    sc = Scenario.from_dict(free)
    assert (
        boxed_in(
            sc.vehicles,
            [sc.vehicle_limits(i) for i in range(len(sc.vehicles))],
            ObstacleField.from_model(sc.obstacles, sc.workspace),
        )
        == {}
    )


def test_shuffle_route_gets_a_boxed_in_car_out() -> None:
    """A car nose-up 0.2 m from the top wall with a circle 0.3 m behind its left flank (CL-CBS
    obstacle 15 ex3's agent2, moved) can drive 0.33 m at most along any arc: it is boxed in, and
    leaving needs more back-and-forth pieces than the fixed route shapes have. The shuffle route
    gets it out; the verifier checks the plan, heading continuity at every cusp included."""
    doc = {
        "name": "pocket",
        "limits": CAR_LIMITS,
        "obstacles": [{"center": [25.8, 25.36], "radius": 0.8}],
        "workspace": [0, 0, 30, 30],
        "vehicles": [
            {"id": "car", "start": [27.0, 28.0, 1.57], "goal": [20.0, 20.0, -1.57], "radius": 1.8}
        ],
    }
    sc = Scenario.from_dict(doc)
    field = ObstacleField.from_model(sc.obstacles, sc.workspace)
    assert boxed_in(
        sc.vehicles, [sc.vehicle_limits(i) for i in range(len(sc.vehicles))], field
    ) == {"car": {"start": pytest.approx(0.325, abs=0.03)}}
    shapes = candidate_encodings(sc.vehicles[0], sc.vehicle_limits(0), field)
    cusps = [sum(a != b for a, b in pairwise(e.directions)) for e in shapes]
    assert max(cusps) >= 4  # the shuffle route; the fixed shapes have at most 3
    p = plan(sc, seed=0)
    report = verify(sc, p)
    assert p.feasible and report.ok, report.summary()
    dirs = p.vehicles[0].directions
    assert sum(a != b for a, b in pairwise(dirs)) >= 4


def test_tight_goal_gets_the_tight_route() -> None:
    """A goal 0.2 m from the west wall, facing east, with a circle 3.4 m ahead-left (CL-CBS
    obstacle 20 ex9's agent8): not boxed in (1.1 m of free travel) but too tight for the car
    route's 10 % wider radius and 10 cm clearance, and for the fixed route shapes. The tight
    route (searched from the goal) reaches it; the plan passes the verifier."""
    doc = {
        "name": "tight",
        "limits": CAR_LIMITS,
        "obstacles": [{"center": [5.06, 7.49], "radius": 0.8}],
        "workspace": [0, 0, 30, 30],
        "vehicles": [
            {"id": "car", "start": [14.0, 21.0, 0.0], "goal": [2.0, 6.0, 0.0], "radius": 1.8}
        ],
    }
    sc = Scenario.from_dict(doc)
    field = ObstacleField.from_model(sc.obstacles, sc.workspace)
    assert (
        boxed_in(sc.vehicles, [sc.vehicle_limits(i) for i in range(len(sc.vehicles))], field) == {}
    )
    room = free_travel(np.array([2.0, 6.0, 0.0]), 1.8, 1 / 3, field, allow_reverse=True, reach=3.0)
    assert BOXED_TRAVEL_M < room < TIGHT_TRAVEL_M
    p = plan(sc, seed=0)
    report = verify(sc, p)
    assert p.feasible and report.ok, report.summary()


# -- the obstacle field itself: closed forms of the clearance ------------------------------------
def straight_path(y: float = 0.0, nodes: int = 21) -> np.ndarray:
    """One path ``(1, M, 2)`` along the line at height ``y`` from x = -5 to x = 5 m."""
    x = np.linspace(-5.0, 5.0, nodes)
    return np.stack([x, np.full(nodes, y)], axis=-1)[None]


def both_clearances(field: ObstacleField, *args, **kwargs) -> list:
    """The clearance as the planner computes it, and by the numpy reference."""
    return [
        field.clearance(*args, **kwargs),
        ObstacleField.clearance.reference(field, *args, **kwargs),
    ]


def test_from_model_keeps_circles_polygons_and_file_order() -> None:
    sc = Scenario.from_dict(
        {
            "name": "mixed",
            "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
            "workspace": [0, 0, 20, 10],
            "obstacles": [
                {"polygon": [[1, 1], [2, 1], [2, 2]]},
                {"circle": {"center": [5, 5], "radius": 1.0}},
                {"polygon": [[8, 1], [9, 1], [9, 2], [8, 2]]},
                {"circle": {"center": [12, 3], "radius": 0.5}},
            ],
            "vehicles": [{"id": "a", "start": [0.5, 5, 0], "goal": [19, 5, 0]}],
        }
    )
    field = ObstacleField.from_model(sc.obstacles, sc.workspace)
    np.testing.assert_array_equal(field.centers, [[5, 5], [12, 3]])
    np.testing.assert_array_equal(field.radii, [1.0, 0.5])
    assert len(field.polygons) == 2 and field.polygons[1].area == pytest.approx(1.0)
    assert field.workspace == (0, 0, 20, 10)
    # Internal codes: circles first, then polygons; negative codes are not obstacles.
    assert [field.scenario_index(c) for c in (0, 1, 2, 3, -1, -2)] == [1, 3, 0, 2, -1, -2]
    bare = ObstacleField.from_model((), None)
    assert bare.empty and bare.centers.shape == (0, 2) and bare.workspace is None


def test_segment_point_distance_closed_forms() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    points = np.array([[1.0, 3.0], [-3.0, 4.0], [7.0, -4.0], [2.0, 0.0]])
    np.testing.assert_allclose(segment_point_distance(a, b, points), [3.0, 5.0, 5.0, 0.0])
    # A segment of zero length is its point.
    np.testing.assert_allclose(
        segment_point_distance(a, a, points[:3]), [np.sqrt(10), 5.0, np.sqrt(65)]
    )


@settings(max_examples=100, deadline=None)
@given(
    cp=st.lists(st.tuples(coord, coord), min_size=4, max_size=4),
    center=st.tuples(coord, coord),
)
def test_hull_distance_is_the_distance_to_the_convex_hull(cp, center) -> None:
    """Against shapely's convex hull of the four points (0 inside). Never more than the true
    distance (the broad phase must not skip a circle that comes near); equal unless three of
    the points are collinear: a flat triangle reads as "inside" for points on its line, which
    only makes the broad phase measure a piece it could have skipped."""
    cp = np.asarray(cp, dtype=float)
    hull = shapely.MultiPoint([tuple(p) for p in cp]).convex_hull
    got = hull_distance(cp, np.asarray(center, dtype=float)[None])
    exact = hull.distance(shapely.Point(center))
    assert got.shape == (1,)
    assert got[0] <= exact + 1e-9
    u, v = cp[[1, 1, 2, 2]] - cp[[0, 0, 0, 1]], cp[[2, 3, 3, 3]] - cp[[0, 0, 0, 1]]
    areas = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])  # twice the 4 triangles' areas
    if areas.min() > 1e-9:
        assert got[0] == pytest.approx(exact, abs=1e-9)


@pytest.mark.parametrize("height, depth", [(2.0, 0.5), (1.2, -0.3), (0.0, -1.5)])
def test_clearance_of_a_straight_path_past_a_circle(height: float, depth: float) -> None:
    """A path along y = 0 and a circle of radius 1 m at (0.3, height), a vehicle of radius
    0.5 m: the least clearance is height - 1.5 m, at the node nearest the foot of the
    perpendicular, whether or not a node lies at the foot (x = 0.3 lies between two)."""
    field = ObstacleField(np.array([[0.3, height]]), np.array([1.0]))
    for c in both_clearances(field, straight_path(), 0.5):
        assert c.worst[0] == pytest.approx(depth, abs=1e-12)
        assert c.worst_obstacle[0] == 0
        assert c.worst_node[0] in (10, 11)  # the nodes at x = 0 and x = 0.5
        if depth >= 0:
            assert c.violation[0] == 0.0
        else:
            assert c.violation[0] >= -depth  # the deepest overlap plus the mean overlap


def test_clearance_bulge_lowers_the_segment_distances_by_itself() -> None:
    field = ObstacleField(np.array([[0.25, 2.0]]), np.array([1.0]))
    points = straight_path()
    bulge = np.full((1, points.shape[1] - 1), 0.2)
    for plain, bulged in zip(
        both_clearances(field, points, 0.5), both_clearances(field, points, 0.5, bulge=bulge)
    ):
        assert bulged.worst[0] == pytest.approx(plain.worst[0] - 0.2, abs=1e-12)


def test_clearance_to_the_workspace_edge_and_a_polygon() -> None:
    """Workspace: the margin to the nearest edge less the radius (code -1). Polygon: the signed
    distance to its boundary (negative inside) less the radius (code C + j)."""
    square = shapely.Polygon([(3, -1), (5, -1), (5, 1), (3, 1)])
    field = ObstacleField(np.array([[-3.0, 3.0]]), np.array([0.5]), (square,), (-5.2, -2, 20, 20))
    c = field.clearance(straight_path(), 0.1)  # polygons: the numpy path
    assert c.worst[0] == pytest.approx(-1.0 - 0.1)  # node (4, 0): 1 m inside the square
    assert c.worst_obstacle[0] == 1  # after the one circle
    wall = ObstacleField(workspace=(-5.2, -2, 20, 20))
    for c in both_clearances(wall, straight_path(), 0.5):
        assert c.worst[0] == pytest.approx(0.2 - 0.5) and c.worst_obstacle[0] == -1
        assert c.worst_node[0] == 0


def test_clearance_of_an_empty_field_is_infinite() -> None:
    for c in both_clearances(ObstacleField(), straight_path(), 0.5):
        assert c.worst[0] == np.inf and c.worst_obstacle[0] == -2 and c.violation[0] == 0.0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_hull_broad_phase_changes_nothing_near_a_circle(seed: int) -> None:
    """Skipping the pieces whose control hull keeps clear of a circle loses only distances
    larger than the circle's reach: the violation and every overlap found stay the same."""
    rng = np.random.default_rng(seed)
    cp = rng.normal(0.0, 3.0, (3, 2, 4, 2))
    cp[:, 1, 0] = cp[:, 0, 3]
    grid_points = CubicBezier(cp).point(np.linspace(0.0, 1.0, 9))  # (3, 2, 9, 2)
    points = np.concatenate([grid_points[:, 0, :-1], grid_points[:, 1]], axis=1)  # (3, 17, 2)
    field = ObstacleField(rng.normal(0.0, 3.0, (5, 2)), rng.uniform(0.2, 1.5, 5))
    for fn in (field.clearance, lambda *a: ObstacleField.clearance.reference(field, *a)):
        hull, plain = fn(points, 0.3, cp), fn(points, 0.3)
        np.testing.assert_allclose(hull.violation, plain.violation, rtol=1e-12, atol=1e-15)
        hit = plain.worst < 0
        np.testing.assert_array_equal(hull.worst[hit], plain.worst[hit])


def test_polygon_hits_catch_a_corner_between_nodes() -> None:
    """A thin wedge whose tip pokes between two nodes 1 m apart: the node test misses it, the
    polyline test does not."""
    wedge = shapely.Polygon([(0.5, 0.05), (0.3, 3.0), (0.7, 3.0)])
    field = ObstacleField(polygons=(wedge,))
    points = straight_path(nodes=11)  # nodes at whole metres
    assert field.polygon_hits(points, 0.1)[0]
    assert not field.polygon_hits(points, 0.04)[0]
    assert field.clearance(points, 0.1).worst[0] > 0.0  # the nodes alone look clear
