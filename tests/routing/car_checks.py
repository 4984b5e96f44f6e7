"""Independent checks of car paths for the tests of :mod:`fleetplan.routing.car`.

The route checker here shares nothing with the planner: from each pair of consecutive poses and
the piece's direction it reconstructs the one arc (or straight) that leaves the first pose
tangentially and arrives with the second pose's heading, checks that its chord points where such
an arc's chord must, takes its radius from the chord, and samples it densely for clearance.
:func:`drive` integrates segments by rotation about the turning centre, not by the chord formula
of :mod:`fleetplan.routing.car.segments`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from fleetplan.geometry.bezier import CubicBezier
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.pieces import MERGE_TOLERANCE_M, CarRoute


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
        tol = 1e-7 * max(1.0, c) + MERGE_TOLERANCE_M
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


def random_goals(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-12, 12, n), rng.uniform(-12, 12, n), rng.uniform(-np.pi, np.pi, n)]
    )
