"""geometry.footprint: rectangle bodies and the continuous-time bound between samples.

Distances are checked against shapely (apart: equal; overlapping: the penetration depth is the
least translation that separates, probed by moving the shapes with shapely), the step bound
against constant-curvature motions sampled densely: it is conservative (never above the true
least distance over the step) and tight to within twice the motion bounds (the signed distance
of convex sets is 1-Lipschitz in the Hausdorff distance, and each true body lies within its
bound of the rigid mid-heading body on the chord, and back), so it converges as h -> 0. The
broad phases (pairs and obstacles) give the same values as testing everything.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan.geometry.footprint import (
    SweptBodies,
    body_corners,
    body_reach,
    disc_rectangle_distance,
    motion_bound,
    obstacle_clearances,
    pair_clearances,
    point_rectangle_distance,
    rectangle_distance,
    swept_point_distance,
    translating_distance,
)
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.obstacles import Circle, Polygon

CAR = (2.0, 1.0, 2.0)  # CL-CBS's car: front, rear, width (m)


def num(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in [lo, hi] without subnormals (GEOS divides by them with a warning)."""
    return st.floats(lo, hi, allow_subnormal=False)


coord = num(-4.0, 4.0)
angle = num(-np.pi, np.pi)
dims = st.tuples(num(0.0, 3.0), num(0.0, 3.0), num(0.2, 2.5)).filter(lambda d: d[0] + d[1] > 0.2)
pose = st.tuples(coord, coord, angle)


def polygon(corners: np.ndarray) -> shapely.Polygon:
    return shapely.Polygon(np.asarray(corners))


def shapely_body(p: tuple[float, float, float], d: tuple[float, float, float]) -> shapely.Polygon:
    """The body by shapely alone: the body-frame box turned about the pose, then moved."""
    front, rear, width = d
    box = shapely.box(-rear, -width / 2, front, width / 2)
    turned = shapely.affinity.rotate(box, p[2], origin=(0.0, 0.0), use_radians=True)
    return shapely.affinity.translate(turned, p[0], p[1])


# -- corners and static distances -----------------------------------------------------------------
@settings(max_examples=100, deadline=None)
@given(pose, dims)
def test_corners_are_shapelys_turned_box(p, d) -> None:
    corners = body_corners(np.array(p[:2]), np.array(p[2]), *d)
    ref = shapely_body(p, d)
    assert polygon(corners).symmetric_difference(ref).area < 1e-9
    assert polygon(corners).exterior.is_ccw  # counter-clockwise, as documented
    assert body_reach(*d) == pytest.approx(
        np.max(np.linalg.norm(corners - np.array(p[:2]), axis=-1)), abs=1e-12
    )


def test_corners_order_and_shapes() -> None:
    """Front right first, counter-clockwise, samples first: (2, 3) poses -> (2, 3, 4, 2)."""
    c = body_corners(np.zeros(2), np.array(0.0), *CAR)
    assert np.allclose(c, [[2, -1], [2, 1], [-1, 1], [-1, -1]])
    c = body_corners(np.array([1.0, 2.0]), np.array(np.pi / 2), *CAR)
    assert np.allclose(c, [[2, 4], [0, 4], [0, 1], [2, 1]])
    assert body_corners(np.zeros((2, 3, 2)), np.zeros((2, 3)), *CAR).shape == (2, 3, 4, 2)


@settings(max_examples=300, deadline=None)
@given(pose, dims, pose, dims)
def test_rectangle_distance_is_shapelys_or_the_penetration_depth(pa, da, pb, db) -> None:
    a = body_corners(np.array(pa[:2]), np.array(pa[2]), *da)
    b = body_corners(np.array(pb[:2]), np.array(pb[2]), *db)
    d = float(rectangle_distance(a, b))
    assert d == pytest.approx(float(rectangle_distance(b, a)), abs=1e-12)  # symmetric
    ref = shapely.distance(polygon(a), polygon(b))
    if ref > 1e-9:
        assert d == pytest.approx(ref, abs=1e-9)
        return
    overlap = polygon(a).intersection(polygon(b)).area
    assert d <= 1e-9 and (overlap < 1e-9 or d < 0.0)
    if d > -1e-3:
        return
    # Minus the penetration depth: moving b by a little less than -d in any direction leaves an
    # overlap; along one edge normal, a little more separates them.
    depth = -d
    directions = np.linspace(0.0, 2 * np.pi, 73)
    for phi in directions:
        moved = shapely.affinity.translate(
            polygon(b), *(0.999 * depth * np.array([np.cos(phi), np.sin(phi)]))
        )
        assert polygon(a).intersection(moved).area > 0.0
    normals = []
    for c in (a, b):
        e = np.diff(c[:3], axis=0)
        normals += [n / np.linalg.norm(n) for n in e[:, ::-1] * [1, -1]]
    separating = [
        shapely.distance(
            polygon(a), shapely.affinity.translate(polygon(b), *(s * 1.001 * depth * n))
        )
        for n in normals
        for s in (-1.0, 1.0)
    ]
    assert max(separating) > 0.0


@settings(max_examples=300, deadline=None)
@given(pose, dims, st.tuples(num(-6.0, 6.0), num(-6.0, 6.0)), num(0.05, 1.0))
def test_point_and_disc_distance_to_a_rectangle(p, d, c, r) -> None:
    corners = body_corners(np.array(p[:2]), np.array(p[2]), *d)
    poly, point = polygon(corners), shapely.Point(c)
    signed = float(point_rectangle_distance(np.array(c), corners))
    if poly.contains(point):
        assert signed == pytest.approx(-poly.exterior.distance(point), abs=1e-9)
    else:
        assert signed == pytest.approx(poly.distance(point), abs=1e-9)
    disc = float(disc_rectangle_distance(np.array(c), r, corners))
    assert disc == pytest.approx(signed - r, abs=1e-12)
    if disc > 1e-9:
        assert disc == pytest.approx(poly.distance(point.buffer(r, 256)), abs=2e-4)


# -- translating shapes -------------------------------------------------------------------------
def _rigid_offsets(d: tuple[float, float, float], heading: float) -> tuple[np.ndarray, np.ndarray]:
    u = np.array([np.cos(heading), np.sin(heading)])
    return body_corners(np.zeros(2), np.array(heading), *d), u


@settings(max_examples=200, deadline=None)
@given(pose, dims, dims, st.tuples(num(-6, 6), num(-6, 6), angle), coord, coord)
def test_translating_distance_is_the_least_over_the_motion(pb, da, db, pa, dx, dy) -> None:
    """Against the exact static distance on a dense grid of the motion (convex in tau, so the
    dense least is within the grid's step of it) and never above it."""
    offa, ua = _rigid_offsets(da, pa[2])
    offb, ub = _rigid_offsets(db, pb[2])
    q0 = np.array(pa[:2]) - np.array(pb[:2])
    q1 = q0 + np.array([dx, dy])
    got = float(
        translating_distance(q0[None], q1[None], offa[None], offb[None], ua[None], ub[None])[0]
    )
    tau = np.linspace(0.0, 1.0, 2001)
    q = q0 + tau[:, None] * (q1 - q0)
    dense = rectangle_distance(offa + q[:, None], offb).min()
    step = np.hypot(dx, dy) / 2000
    assert got <= dense + 1e-12
    assert got >= dense - step - 1e-12


@settings(max_examples=200, deadline=None)
@given(
    dims,
    st.tuples(coord, coord, angle),
    coord,
    coord,
    st.tuples(num(-6, 6), num(-6, 6)),
)
def test_swept_point_distance_is_the_hull_distance(d, p, dx, dy, c) -> None:
    """Outside: shapely's distance from the point to the hull of the two end bodies; inside:
    the deepest the point is inside the moving body (dense motion), negative."""
    off, u = _rigid_offsets(d, p[2])
    p0 = np.array(p[:2])
    p1 = p0 + np.array([dx, dy])
    got = float(swept_point_distance(np.array([c]), p0[None], p1[None], off[None], u[None])[0])
    zero = np.zeros((1, 4, 2))
    same = translating_distance((p0 - c)[None], (p1 - c)[None], off[None], zero, u[None], u[None])
    assert got == pytest.approx(float(same[0]), abs=1e-12)
    hull = shapely.MultiPoint(np.concatenate([p0 + off, p1 + off])).convex_hull
    if not hull.contains(shapely.Point(c)):
        assert got == pytest.approx(hull.distance(shapely.Point(c)), abs=1e-9)
    else:
        tau = np.linspace(0.0, 1.0, 2001)
        pts = p0 + tau[:, None] * (p1 - p0)
        dense = point_rectangle_distance(
            np.broadcast_to(np.array(c), pts.shape), pts[:, None] + off
        )
        assert dense.min() - np.hypot(dx, dy) / 2000 - 1e-12 <= got <= dense.min() + 1e-12


# -- the step bound on constant-curvature motions ---------------------------------------------
def arc_track(start, kappa: float, speed: float, reverse: bool, t: np.ndarray):
    """Poses (K, 2) and body headings (K,) of a drive at constant ``speed`` and curvature
    ``kappa`` from ``start`` (x, y, direction of motion); the body faces backwards in
    reverse. The acceleration is speed^2 |kappa|."""
    x0, y0, phi0 = start
    arc = speed * t
    phi = phi0 + kappa * arc
    # The chord of an arc: length arc sinc(kappa arc / 2), at the mean direction (stable as
    # kappa -> 0, unlike (sin phi - sin phi0) / kappa).
    chord = arc * np.sinc(kappa * arc / (2 * np.pi))
    mean = phi0 + kappa * arc / 2
    pos = np.stack([x0 + chord * np.cos(mean), y0 + chord * np.sin(mean)], -1)
    return pos, phi + (np.pi if reverse else 0.0)


motion = st.tuples(
    st.tuples(num(-3, 3), num(-3, 3), angle),
    num(-0.5, 0.5),  # curvature 1/m
    st.one_of(st.just(0.0), num(1e-3, 3.0)),  # speed m/s
    st.booleans(),  # reverse
)


def _dense_pair(ma, mb, da, db, h: float, n: int = 400):
    """The true least signed distance of two bodies over [0, h], dense, and the step bound."""
    t = np.array([0.0, h])
    dense_t = np.linspace(0.0, h, n + 1)
    tracks = [arc_track(m[0], m[1], m[2], m[3], dense_t) for m in (ma, mb)]
    bodies = [body_corners(p, th, *d) for (p, th), d in zip(tracks, (da, db))]
    true = rectangle_distance(bodies[0], bodies[1])
    ends = [arc_track(m[0], m[1], m[2], m[3], t) for m in (ma, mb)]
    sb = SweptBodies.of(
        np.stack([e[0] for e in ends]),
        np.stack([e[1] for e in ends]),
        t,
        np.array([m[2] ** 2 * abs(m[1]) for m in (ma, mb)]),
        [da, db],
        np.zeros(2),
    )
    found = pair_clearances(sb, np.ones((2, 2), bool), 1e9)
    return true, bodies, float(found.distance[0]), sb


@settings(max_examples=150, deadline=None)
@given(motion, motion, dims, dims, num(0.01, 0.5))
def test_the_pair_bound_is_conservative_and_within_twice_the_deltas(ma, mb, da, db, h) -> None:
    if max(abs(ma[1] * ma[2]), abs(mb[1] * mb[2])) * h > 0.5:
        h = 0.5 / max(abs(ma[1] * ma[2]), abs(mb[1] * mb[2]))  # |dth| <= 0.5 rad
    true, bodies, bound, sb = _dense_pair(ma, mb, da, db, h)
    apart = true > 1e-9
    if apart.any():  # shapely agrees where the bodies are apart
        ref = shapely.distance(
            shapely.polygons(bodies[0][apart]), shapely.polygons(bodies[1][apart])
        )
        assert np.allclose(true[apart], ref, atol=1e-9)
    grow = sb.grow[:, 0]
    # The dense grid misses the true least by at most the fastest body point's travel over half
    # a grid step.
    speed = max(m[2] * (1 + abs(m[1]) * body_reach(*d)) for m, d in ((ma, da), (mb, db)))
    grid = speed * h / 400
    assert bound <= true.min() + 1e-9
    assert true.min() <= bound + 2 * grow.sum() + grid + 1e-9


@settings(max_examples=100, deadline=None)
@given(motion, motion, dims, num(0.0, 1.5), num(0.01, 0.5))
def test_the_bound_against_a_disc_vehicle(ma, mb, da, r, h) -> None:
    """A rectangle and a disc vehicle of radius r (its bound a h^2 / 8, no heading term)."""
    if max(abs(ma[1] * ma[2]), abs(mb[1] * mb[2])) * h > 0.5:
        h = 0.5 / max(abs(ma[1] * ma[2]), abs(mb[1] * mb[2]))
    t = np.array([0.0, h])
    dense_t = np.linspace(0.0, h, 401)
    pa, tha = arc_track(*ma, dense_t)
    pb, _ = arc_track(*mb, dense_t)
    true = point_rectangle_distance(pb, body_corners(pa, tha, *da)) - r
    ends = [arc_track(*m, t) for m in (ma, mb)]
    sb = SweptBodies.of(
        np.stack([e[0] for e in ends]),
        np.stack([e[1] for e in ends]),
        t,
        np.array([m[2] ** 2 * abs(m[1]) for m in (ma, mb)]),
        [da, None],
        np.array([0.0, r]),
    )
    assert sb.grow[1, 0] == pytest.approx(r + mb[2] ** 2 * abs(mb[1]) * h * h / 8)
    bound = float(pair_clearances(sb, np.ones((2, 2), bool), 1e9).distance[0])
    speed = ma[2] * (1 + abs(ma[1]) * body_reach(*da)) + mb[2]
    assert bound <= true.min() + 1e-9
    assert true.min() <= bound + 2 * (sb.grow[0, 0] + sb.grow[1, 0] - r) + speed * h / 400 + 1e-9


def test_the_bound_converges_to_the_true_distance() -> None:
    """Two cars turning towards each other: true - bound <= 2 (delta_a + delta_b) = O(h), and
    halving h halves the gap (first order: the heading term reach |dth| / 2)."""
    ma = ((0.0, 0.0, 0.3), 0.4, 2.0, False)
    mb = ((6.0, 1.0, 2.8), -0.3, 1.5, True)
    gaps = []
    for h in (0.2, 0.1, 0.05, 0.025, 0.0125):
        true, _, bound, sb = _dense_pair(ma, mb, CAR, (1.0, 1.5, 1.2), h, n=2000)
        gaps.append(true.min() - bound)
        assert 0.0 <= gaps[-1] <= 2 * sb.grow[:, 0].sum() + 1e-6
    ratios = np.array(gaps[1:]) / np.array(gaps[:-1])
    assert np.all((ratios > 0.4) & (ratios < 0.6)), ratios
    assert gaps[-1] < 0.02


def test_motion_bound_and_mid_heading() -> None:
    """Eq. B1 by hand, and the mid heading across the +-pi seam."""
    assert motion_bound(2.0, 0.1, 0.4, 2.0) == pytest.approx(2.0 * 0.01 / 8 + 2.0 * 2 * np.sin(0.1))
    pos = np.array([[[0.0, 0.0], [0.1, 0.0]]])
    sb = SweptBodies.of(
        pos, np.array([[3.1, -3.1]]), np.array([0.0, 0.1]), np.array([1.0]), [CAR], np.zeros(1)
    )
    dth = 2 * np.pi - 6.2
    assert np.allclose(sb.direction[0, 0], [np.cos(3.1 + dth / 2), np.sin(3.1 + dth / 2)])
    assert sb.grow[0, 0] == pytest.approx(0.01 / 8 + np.hypot(2.0, 1.0) * 2 * np.sin(dth / 4))
    # A disc vehicle: its radius plus a h^2 / 8, no heading term.
    disc = SweptBodies.of(
        pos, np.array([[0.0, 1.0]]), np.array([0.0, 0.1]), np.array([2.0]), [None], np.array([0.5])
    )
    assert disc.reach[0] == 0.0 and disc.grow[0, 0] == pytest.approx(0.5 + 2.0 * 0.01 / 8)


def test_one_sample_is_one_still_step() -> None:
    pos = np.array([[[0.0, 0.0]], [[3.6, 0.0]]])
    sb = SweptBodies.of(
        pos, np.array([[0.0], [np.pi]]), np.array([0.0]), np.ones(2), [CAR, CAR], np.zeros(2)
    )
    assert sb.steps == 1
    found = pair_clearances(sb, np.ones((2, 2), bool), 0.0)
    assert found.distance == pytest.approx([-0.4])


# -- obstacles and the workspace ---------------------------------------------------------------
def _dense_bodies(m, d, h: float, n: int = 400) -> np.ndarray:
    p, th = arc_track(m[0], m[1], m[2], m[3], np.linspace(0.0, h, n + 1))
    return body_corners(p, th, *d)


def _one_step(m, d, h: float) -> SweptBodies:
    t = np.array([0.0, h])
    p, th = arc_track(m[0], m[1], m[2], m[3], t)
    return SweptBodies.of(p[None], th[None], t, np.array([m[2] ** 2 * abs(m[1])]), [d], np.zeros(1))


obstacle_poly = st.lists(st.tuples(num(-5, 5), num(-5, 5)), min_size=3, max_size=7)


@settings(max_examples=150, deadline=None)
@given(
    motion,
    dims,
    num(0.01, 0.5),
    st.tuples(num(-6, 6), num(-6, 6)),
    num(0.05, 1.5),
    obstacle_poly,
)
def test_swept_obstacle_clearance_bounds_the_dense_bodies(m, d, h, center, radius, verts) -> None:
    """Circle and (possibly non-convex) polygon: the step's clearance is never above the dense
    bodies' (shapely) and at most 2 delta below it; a body that enters is flagged."""
    if abs(m[1] * m[2]) * h > 0.5:
        h = 0.5 / abs(m[1] * m[2])
    poly = shapely.Polygon(verts)
    if not poly.is_valid or poly.area < 0.05:
        poly = shapely.Polygon(verts).convex_hull
        if poly.geom_type != "Polygon" or poly.area < 0.05:
            return
    ring = np.asarray(poly.exterior.coords)[:-1]
    obstacles = [Circle(center=center, radius=radius), Polygon(vertices=[tuple(v) for v in ring])]
    sb = _one_step(m, d, h)
    grow = float(sb.grow[0, 0])
    bodies = shapely.polygons(_dense_bodies(m, d, h))
    speed = m[2] * (1 + abs(m[1]) * body_reach(*d))
    grid = speed * h / 400
    for code, obs in enumerate([shapely.Point(center).buffer(radius, 512), poly]):
        field = ObstacleField.from_model([obstacles[code]], None)
        clr = obstacle_clearances(field, sb, np.array([0]))
        got = float(clr.obstacle[0, 0])
        dense = shapely.distance(bodies, obs)
        if not np.isfinite(got):  # skipped by the broad phase: far
            assert dense.min() > 0.0
            continue
        assert int(clr.which[0, 0]) == 0
        slack = 2e-4 if code == 0 else 1e-9  # the buffered circle's facets
        assert got <= dense.min() + slack
        if got > 0.0:
            assert dense.min() <= got + 2 * grow + grid + slack
        if dense.min() <= 0.0:
            assert got <= 0.0


@settings(max_examples=150, deadline=None)
@given(motion, dims, num(0.01, 0.5))
def test_workspace_margin_bounds_the_dense_corners(m, d, h) -> None:
    if abs(m[1] * m[2]) * h > 0.5:
        h = 0.5 / abs(m[1] * m[2])
    box = (-4.0, -3.0, 5.0, 4.0)
    field = ObstacleField.from_model([], box)
    sb = _one_step(m, d, h)
    got = float(obstacle_clearances(field, sb, np.array([0])).workspace[0, 0])
    c = _dense_bodies(m, d, h)
    x, y = c[..., 0], c[..., 1]
    dense = np.minimum.reduce([x - box[0], box[2] - x, y - box[1], box[3] - y]).min()
    speed = m[2] * (1 + abs(m[1]) * body_reach(*d))
    assert got <= dense + 1e-9
    assert dense <= got + 2 * float(sb.grow[0, 0]) + speed * h / 400 + 1e-9


# -- broad phases against testing everything ----------------------------------------------------
def _fleet(rng: np.random.Generator, v: int, k: int, dt: float):
    t = np.arange(k) * dt
    tracks = [
        arc_track(
            (rng.uniform(0, 30), rng.uniform(0, 30), rng.uniform(-np.pi, np.pi)),
            rng.uniform(-0.3, 0.3),
            rng.uniform(0.0, 3.0),
            bool(rng.integers(2)),
            t,
        )
        for _ in range(v)
    ]
    fps = [CAR if rng.random() < 0.7 else None for _ in range(v)]
    radii = np.array([0.0 if f else rng.uniform(0.0, 1.0) for f in fps])
    pos = np.stack([p for p, _ in tracks])
    heads = np.stack([h for _, h in tracks])
    return SweptBodies.of(pos, heads, t, np.full(v, 2.0), fps, radii), fps


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pair_broad_phase_finds_what_testing_everything_finds(seed: int) -> None:
    rng = np.random.default_rng(seed)
    sb, fps = _fleet(rng, 12, 300, 0.05)
    rect = np.array([f is not None for f in fps])
    allowed = rect[:, None] | rect[None, :]
    clearance = 0.5
    got = pair_clearances(sb, allowed, clearance)
    want = {}
    s = np.arange(sb.steps)
    for i in range(12):
        for j in range(i + 1, 12):
            if not allowed[i, j]:
                continue
            d = (
                translating_distance(
                    sb.positions[i, :-1] - sb.positions[j, :-1],
                    sb.positions[i, 1:] - sb.positions[j, 1:],
                    sb.offsets(np.full_like(s, i), s),
                    sb.offsets(np.full_like(s, j), s),
                    sb.direction[i],
                    sb.direction[j],
                )
                - sb.grow[i]
                - sb.grow[j]
            )
            if d.min() < clearance - 1e-9:
                want[(i, j)] = (int(np.argmin(d)), float(d.min()))
    assert len(want) >= 3  # the scene has close pairs
    found = {(int(i), int(j)): (int(k), float(x)) for i, j, k, x in zip(*vars(got).values())}
    assert found.keys() == want.keys()
    for pair, (k, x) in want.items():
        assert found[pair][0] == k and found[pair][1] == pytest.approx(x, abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_obstacle_broad_phase_agrees_with_testing_everything(seed: int) -> None:
    rng = np.random.default_rng(seed)
    sb, fps = _fleet(rng, 6, 200, 0.05)
    rect = np.flatnonzero([f is not None for f in fps])
    centers = rng.uniform(0, 30, (25, 2))
    radii = rng.uniform(0.1, 1.0, 25)
    square = [(12.0, 12.0), (18.0, 12.0), (18.0, 14.0), (14.0, 14.0), (14.0, 18.0), (12.0, 18.0)]
    obstacles = [Circle(center=tuple(c), radius=float(r)) for c, r in zip(centers, radii)]
    field = ObstacleField.from_model([*obstacles, Polygon(vertices=square)], (0.0, 0.0, 30.0, 30.0))
    got = obstacle_clearances(field, sb, rect)
    s = np.arange(sb.steps)
    hits = 0
    for row, v in enumerate(rect):
        vv = np.full_like(s, v)
        per = [
            swept_point_distance(
                np.broadcast_to(c, (s.size, 2)),
                sb.positions[v, :-1],
                sb.positions[v, 1:],
                sb.offsets(vv, s),
                sb.direction[v],
            )
            - r
            - sb.grow[v]
            for c, r in zip(centers, radii)
        ]
        hulls = shapely.convex_hull(shapely.multipoints(sb.hull_points(vv, s)))
        per.append(shapely.distance(hulls, field.polygons[0]) - sb.grow[v])
        brute = np.min(per, axis=0)
        value, which = got.obstacle[row], got.which[row]
        near = np.isfinite(value)
        assert np.all(brute[~near] > 0.0)  # skipped only where nothing comes near
        meet = brute <= 0.0
        assert np.all(near[meet]) and np.all(value[meet] <= brute[meet] + 1e-12)
        # Each value is its obstacle's own (the polygon's below 0: minus a depth), never
        # below the least over all obstacles where they are apart.
        own = np.array(per)[which[near], s[near]]
        clear = own > 0.0
        assert np.array_equal(value[near][clear], own[clear])
        assert np.all(value[near] >= brute[near] - 1e-12) or np.any(meet)
        hits += int(meet.sum())
    assert hits > 0
