"""Cubic Bezier geometry (paper eqs. 5-15, 21): checked against the mathematics, not the code.

Reference values come from independent formulas written here: the Bernstein form of eq. (5),
finite differences, closed forms of lines and circular arcs, and fine composite Simpson
quadrature for arc length.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fleetplan.geometry.bezier import (
    BezierPath,
    CubicBezier,
    bezier_derivatives,
    control_points_from_poses,
    discretise,
    interval_demands,
    peak_curvature,
    power_coefficients,
    signed_curvature,
)

#: Control polygon of the classic cubic approximation of a quarter circle, k = 4/3 (sqrt(2) - 1).
KAPPA_QUARTER = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)

coords = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
angles = st.floats(-math.pi, math.pi, allow_nan=False, allow_infinity=False)
distances = st.floats(0.05, 5.0, allow_nan=False, allow_infinity=False)
poses = st.tuples(coords, coords, angles)
control_polygons = arrays(np.float64, (4, 2), elements=st.floats(-5.0, 5.0, allow_nan=False))


# -- independent references --------------------------------------------------------------------
def bernstein_point(cp: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Eq. (5): B(u) = sum_i C(3, i) (1 - u)^(3 - i) u^i X_i. ``(4, 2)``, ``(N,)`` -> ``(N, 2)``."""
    u = np.asarray(u, dtype=float)[:, None]
    w = np.hstack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3])
    return w @ cp


def bernstein_derivative(cp: np.ndarray, u: np.ndarray) -> np.ndarray:
    """B'(u) = 3 sum_i C(2, i) (1 - u)^(2 - i) u^i (X_{i+1} - X_i), the hodograph."""
    u = np.asarray(u, dtype=float)[:, None]
    w = np.hstack([(1 - u) ** 2, 2 * u * (1 - u), u**2])
    return 3.0 * w @ np.diff(cp, axis=0)


def simpson_length(cp: np.ndarray, n: int = 20000) -> float:
    """Arc length by composite Simpson on ``n`` (even) intervals of |B'(u)|."""
    u = np.linspace(0.0, 1.0, n + 1)
    speed = np.linalg.norm(bernstein_derivative(cp, u), axis=1)
    return float(
        (speed[0] + speed[-1] + 4 * speed[1:-1:2].sum() + 2 * speed[2:-1:2].sum()) / (3 * n)
    )


def arc_piece(radius: float, theta0: float, theta1: float) -> np.ndarray:
    """Cubic approximation of the counter-clockwise circular arc theta0 -> theta1 about the origin.

    Inner control points at distance 4/3 tan(dtheta/4) R along the end tangents.
    """
    k = 4.0 / 3.0 * math.tan((theta1 - theta0) / 4.0) * radius
    p0 = radius * np.array([math.cos(theta0), math.sin(theta0)])
    p3 = radius * np.array([math.cos(theta1), math.sin(theta1)])
    t0 = np.array([-math.sin(theta0), math.cos(theta0)])
    t3 = np.array([-math.sin(theta1), math.cos(theta1)])
    return np.array([p0, p0 + k * t0, p3 - k * t3, p3])


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


# -- end poses (eqs. 6-7) ----------------------------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(start=poses, goal=poses, d1=distances, d2=distances)
def test_from_poses_hits_both_poses(start, goal, d1, d2):
    curve = CubicBezier.from_poses(start, goal, d1, d2)
    cp = curve.control_points
    # The control polygon's ends are the poses themselves, bit for bit.
    np.testing.assert_array_equal(cp[0], start[:2])
    np.testing.assert_array_equal(cp[3], goal[:2])
    # Inner points at distances d1, d2 along the headings.
    np.testing.assert_allclose(np.linalg.norm(cp[1] - cp[0]), d1, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(cp[3] - cp[2]), d2, rtol=1e-12)
    ends = curve.point([0.0, 1.0])
    # u = 0 is exact; u = 1 sums the four power coefficients a0 + a1 + a2 + a3 (eqs. 8-13), which
    # rounds: a few ulps of the coordinates' size.
    np.testing.assert_array_equal(ends[0], start[:2])
    scale = 1.0 + np.abs(cp).max()
    np.testing.assert_allclose(ends[1], goal[:2], rtol=0, atol=16 * np.finfo(float).eps * scale)
    headings = curve.heading([0.0, 1.0])
    assert angle_diff(headings[0], start[2]) < 1e-12 * scale / d1
    assert angle_diff(headings[1], goal[2]) < 1e-12 * scale / d2
    # The end tangents are |B'| = 3 d (eq. 14).
    d = curve.derivative([0.0, 1.0], 1)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), [3 * d1, 3 * d2], rtol=1e-12)


def test_control_points_broadcast_over_a_batch():
    rng = np.random.default_rng(3)
    start = rng.uniform(-1, 1, (5, 3))
    goal = rng.uniform(-1, 1, (5, 3))
    d1 = rng.uniform(0.1, 1, (7, 5))
    d2 = rng.uniform(0.1, 1, (7, 5))
    cp = control_points_from_poses(start, goal, d1, d2)
    assert cp.shape == (7, 5, 4, 2)
    for i in range(7):
        for j in range(5):
            one = control_points_from_poses(start[j], goal[j], d1[i, j], d2[i, j])
            np.testing.assert_array_equal(cp[i, j], one)


# -- power form and derivatives (eqs. 5, 8-15) -------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(cp=control_polygons)
def test_power_form_equals_bernstein_form(cp):
    u = np.linspace(0.0, 1.0, 41)
    scale = 1.0 + np.abs(cp).max()
    curve = CubicBezier(cp)
    np.testing.assert_allclose(curve.point(u), bernstein_point(cp, u), rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(
        curve.derivative(u, 1), bernstein_derivative(cp, u), rtol=0, atol=1e-12 * scale
    )
    # Eqs. (10)-(13) written out: a0 = X0, a1 = 3(X1 - X0), a2 = 3(X0 - 2 X1 + X2),
    # a3 = X3 - 3 X2 + 3 X1 - X0.
    x0, x1, x2, x3 = cp
    expected = np.array([x0, 3 * (x1 - x0), 3 * (x0 - 2 * x1 + x2), x3 - 3 * x2 + 3 * x1 - x0])
    np.testing.assert_allclose(power_coefficients(cp), expected, rtol=0, atol=1e-13 * scale)


def test_bernstein_basis_is_a_partition_of_unity():
    # The reference itself: the weights sum to one, so a curve with all control points equal is
    # that point (and the power form agrees).
    u = np.linspace(0.0, 1.0, 101)
    cp = np.tile([[2.5, -1.25]], (4, 1))
    np.testing.assert_allclose(bernstein_point(cp, u), np.tile(cp[0], (101, 1)), atol=1e-14)
    np.testing.assert_allclose(CubicBezier(cp).point(u), np.tile(cp[0], (101, 1)), atol=1e-14)
    np.testing.assert_allclose(CubicBezier(cp).derivative(u, 1), 0.0, atol=1e-13)


@settings(max_examples=200, deadline=None)
@given(cp=control_polygons, u=st.floats(0.01, 0.99))
def test_derivatives_match_central_differences(cp, u):
    curve = CubicBezier(cp)
    scale = 1.0 + np.abs(cp).max()
    h = 1e-4
    p = curve.point([u - h, u, u + h])
    d1 = curve.derivative([u - h, u, u + h], 1)
    d2 = curve.derivative([u - h, u, u + h], 2)
    d3 = curve.derivative([u], 3)[0]
    # A cubic's central difference of B has error exactly h^2/6 B''' (bounded by 8 * 6 * scale);
    # those of B' and the second difference of B are exact up to rounding (B'''' = 0).
    np.testing.assert_allclose((p[2] - p[0]) / (2 * h), d1[1], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose((d1[2] - d1[0]) / (2 * h), d2[1], rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose((p[2] - 2 * p[1] + p[0]) / h**2, d2[1], rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose((d2[2] - d2[0]) / (2 * h), d3, rtol=0, atol=1e-8 * scale)
    np.testing.assert_array_equal(curve.derivative([u], 4), 0.0)


def test_derivatives_of_a_batch_have_samples_first_shapes():
    rng = np.random.default_rng(0)
    cp = rng.normal(size=(3, 5, 4, 2))
    u = np.linspace(0, 1, 11)
    p, d1, d2 = bezier_derivatives(cp, u)
    assert p.shape == d1.shape == d2.shape == (3, 5, 11, 2)
    assert CubicBezier(cp).derivative(u, 3).shape == (3, 5, 11, 2)
    assert CubicBezier(cp).curvature(u).shape == (3, 5, 11)
    np.testing.assert_allclose(p[1, 2], bernstein_point(cp[1, 2], u), atol=1e-12)
    with pytest.raises(ValueError):
        CubicBezier(cp).derivative(u, -1)
    with pytest.raises(ValueError):
        CubicBezier(np.zeros((3, 2)))
    with pytest.raises(ValueError):
        CubicBezier(np.full((4, 2), np.nan))


# -- curvature (eq. 21) ------------------------------------------------------------------------
@pytest.mark.parametrize("d1, d2", [(1.0, 1.0), (0.3, 2.5), (2.0, 0.1)])
def test_straight_line_has_zero_curvature(d1, d2):
    u = np.linspace(0, 1, 101)
    along_x = CubicBezier.from_poses([0, 0, 0], [3, 0, 0], d1, d2)
    np.testing.assert_array_equal(along_x.curvature(u), 0.0)
    heading = math.atan2(2.0, 3.0)
    diagonal = CubicBezier(np.outer([0.0, d1 / 3.6, 1 - d2 / 3.6, 1.0], [3.0, 2.0]))
    np.testing.assert_allclose(diagonal.curvature(u), 0.0, atol=1e-12)
    np.testing.assert_allclose(diagonal.heading(u), heading, atol=1e-12)


@pytest.mark.parametrize("radius", [0.4, 1.0, 7.5])
def test_quarter_arc_single_cubic_curvature_closed_form(radius):
    # One cubic with k = 4/3 (sqrt 2 - 1) R stays within 0.03 % of the circle in radius, but its
    # curvature is not that close: at the ends K = 2 (R - kR) / (3 (kR)^2) (the end-curvature
    # formula K(0) = 2/3 |X1-X0 x X2-X1| / |X1-X0|^3), 2.1 % below 1/R, and up to 0.8 % above
    # in the middle.
    k = KAPPA_QUARTER * radius
    cp = np.array([[radius, 0.0], [radius, k], [k, radius], [0.0, radius]])
    curve = CubicBezier(cp)
    u = np.linspace(0.0, 1.0, 2001)
    r = np.linalg.norm(curve.point(u), axis=-1)
    assert np.all(r >= radius * (1 - 1e-12)) and np.all(r <= radius * (1 + 3e-4))
    kappa = curve.curvature(u)
    k_end = 2.0 * (radius - k) / (3.0 * k * k)
    np.testing.assert_allclose(kappa[[0, -1]], k_end, rtol=1e-12)
    assert k_end * radius == pytest.approx(0.978553, abs=1e-6)
    assert np.all(np.abs(kappa * radius - 1) < 0.022)
    # Independent: K from the Bernstein hodograph and a finite difference of it.
    h = 1e-6
    d = bernstein_derivative(cp, u[1:-1])
    dd = (bernstein_derivative(cp, u[1:-1] + h) - bernstein_derivative(cp, u[1:-1] - h)) / (2 * h)
    ref = (d[:, 0] * dd[:, 1] - d[:, 1] * dd[:, 0]) / np.linalg.norm(d, axis=1) ** 3
    np.testing.assert_allclose(kappa[1:-1], ref, rtol=1e-7)


@pytest.mark.parametrize("radius", [0.4, 1.0, 7.5])
def test_quarter_arc_in_four_cubics_has_curvature_one_over_r(radius):
    # Split into 22.5-degree pieces, the approximation's curvature error (~ angle^4) is < 0.01 %.
    edges = np.linspace(0.0, math.pi / 2, 5)
    pieces = np.stack([arc_piece(radius, a, b) for a, b in itertools.pairwise(edges)])
    u = np.linspace(0.0, 1.0, 501)
    kappa = CubicBezier(pieces).curvature(u)
    assert kappa.shape == (4, 501)
    np.testing.assert_allclose(kappa * radius, 1.0, rtol=3e-4)
    # Clockwise (mirror y): the same magnitude, negative (left turn positive).
    mirrored = CubicBezier(pieces * [1.0, -1.0]).curvature(u)
    np.testing.assert_allclose(mirrored, -kappa, rtol=1e-12)
    np.testing.assert_allclose(
        CubicBezier(pieces).arc_length().sum(), math.pi * radius / 2, rtol=1e-4
    )


def test_curvature_sign_follows_the_turn():
    left = CubicBezier.from_poses([0, 0, 0], [1, 1, math.pi / 2], 0.5, 0.5)
    right = CubicBezier.from_poses([0, 0, 0], [1, -1, -math.pi / 2], 0.5, 0.5)
    u = np.linspace(0, 1, 51)
    assert np.all(left.curvature(u) > 0)
    assert np.all(right.curvature(u) < 0)
    # Reversing the parameter (same curve, driven the other way) flips the sign.
    back = CubicBezier(left.control_points[::-1])
    np.testing.assert_allclose(back.curvature(u[::-1]), -left.curvature(u), rtol=1e-12)


def test_curvature_of_a_cusp_is_infinite():
    # X0 = X1 and X2 = X3: B'(0) = B'(1) = 0.
    cp = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    kappa = CubicBezier(cp).curvature([0.0, 0.5, 1.0])
    assert np.isinf(kappa[0]) and np.isinf(kappa[2]) and np.isfinite(kappa[1])
    assert signed_curvature(np.zeros((1, 2)), np.ones((1, 2)))[0] == np.inf


# -- arc length --------------------------------------------------------------------------------
@pytest.mark.parametrize("d1, d2", [(1.0, 1.0), (0.3, 2.0), (2.9, 0.05), (0.5, 0.5)])
def test_straight_cubic_length_is_the_chord(d1, d2):
    # Along a line |B'| is the derivative of a monotone cubic, a quadratic: 3-point
    # Gauss-Legendre integrates it exactly, on any number of intervals.
    chord = 3.0
    curve = CubicBezier.from_poses(
        [1.0, -2.0, 0.7], [1 + chord * math.cos(0.7), -2 + chord * math.sin(0.7), 0.7], d1, d2
    )
    for intervals in (1, 7, 64):
        assert curve.arc_length(intervals) == pytest.approx(chord, rel=1e-14)


@pytest.mark.parametrize("radius", [0.5, 2.0])
def test_quarter_arc_length(radius):
    k = KAPPA_QUARTER * radius
    cp = np.array([[radius, 0.0], [radius, k], [k, radius], [0.0, radius]])
    length = float(CubicBezier(cp).arc_length())
    # Against independent quadrature of the same curve: the Gauss-Legendre rule is converged.
    assert length == pytest.approx(simpson_length(cp), rel=1e-12)
    # The one-cubic approximation is 0.0140 % longer than the arc (pi R / 2); a 1e-4 bound holds
    # only when the arc is split (test_quarter_arc_in_four_cubics_has_curvature_one_over_r).
    assert length / (math.pi * radius / 2) - 1 == pytest.approx(1.4029e-4, abs=1e-8)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(cp=control_polygons)
def test_arc_length_matches_simpson(cp):
    speed = np.linalg.norm(bernstein_derivative(cp, np.linspace(0, 1, 2001)), axis=1)
    # Gauss-Legendre assumes a smooth |B'|: stay away from (near-)cusps and hairpins.
    assume(speed.min() > 0.25 * speed.max())
    reference = simpson_length(cp)
    # 64 intervals (the default) resolve a sharp bend to ~1e-7; refining converges to the
    # reference (the rule is O(h^6)).
    assert float(CubicBezier(cp).arc_length(64)) == pytest.approx(reference, rel=1e-6)
    assert float(CubicBezier(cp).arc_length(1024)) == pytest.approx(reference, rel=1e-11)


# -- discretise --------------------------------------------------------------------------------
def two_piece_path() -> tuple[np.ndarray, float]:
    """A left bend then a right bend joined G1 at (1, 1) with heading pi/4."""
    a = control_points_from_poses([0, 0, 0], [1, 1, math.pi / 4], 0.6, 0.4)
    b = control_points_from_poses([1, 1, math.pi / 4], [2.5, 1.2, -0.3], 0.5, 0.7)
    return np.stack([a, b]), float(CubicBezier(a).arc_length(256))


def test_discretise_shapes_and_monotone_s():
    rng = np.random.default_rng(1)
    cps, _ = two_piece_path()
    batch = cps[None, None] + rng.normal(scale=0.05, size=(3, 2, 1, 4, 2))
    batch[..., 1, 0, :] = batch[..., 0, 3, :]  # keep the pieces joined
    n = 17
    grid = discretise(batch, n)
    m = 2 * (n - 1) + 1
    assert grid.s.shape == (3, 2, m)
    assert grid.points.shape == (3, 2, m, 2)
    assert grid.kappa.shape == (3, 2, m)
    assert grid.kappa_max.shape == (3, 2)
    assert grid.stop.shape == (m,)
    assert grid.piece.shape == grid.u0.shape == grid.u1.shape == (m - 1,)
    assert grid.length.shape == (3, 2)
    assert np.all(np.diff(grid.s, axis=-1) > 0)
    assert np.all(grid.s[..., 0] == 0)
    np.testing.assert_allclose(grid.length, CubicBezier(batch).arc_length(256).sum(-1), rtol=1e-9)
    with pytest.raises(ValueError):
        discretise(batch, 1)


def test_discretise_nodes_lie_on_the_curve():
    cps, _ = two_piece_path()
    grid = discretise(cps, 33)
    path = BezierPath(cps, (1, 1))
    p, _, _ = path.evaluate(grid.piece, grid.u0)
    np.testing.assert_allclose(grid.points[:-1], p, atol=1e-13)
    p_end, _, _ = path.evaluate(grid.piece[-1:], grid.u1[-1:])
    np.testing.assert_allclose(grid.points[-1], p_end[0], atol=1e-13)
    np.testing.assert_allclose(np.diff(grid.u0[:32]), 1 / 32, atol=1e-15)
    # Node curvature is at least |K| at the node itself; the largest is kappa_max.
    k_nodes = np.abs(
        np.concatenate(
            [
                CubicBezier(cps[0]).curvature(grid.u0[:32]),
                CubicBezier(cps[1]).curvature(grid.u0[32:]),
                CubicBezier(cps[1]).curvature([1.0]),
            ]
        )
    )
    assert np.all(grid.kappa >= k_nodes * (1 - 1e-12))
    assert grid.kappa_max == pytest.approx(grid.kappa.max(), rel=1e-12)
    plain = discretise(cps, 33, conservative=False)
    assert np.all(plain.kappa <= grid.kappa)
    # Without the conservative option a node carries its own |K| (the join: the larger side).
    np.testing.assert_allclose(plain.kappa[:32], k_nodes[:32], rtol=1e-12)
    np.testing.assert_allclose(plain.kappa[33:], k_nodes[33:], rtol=1e-12)
    assert plain.kappa[32] == pytest.approx(
        max(k_nodes[32], abs(CubicBezier(cps[0]).curvature([1.0])[0]))
    )


def test_discretise_join_node_is_shared():
    cps, first_length = two_piece_path()
    n = 25
    grid = discretise(cps, n)
    join = n - 1
    assert grid.s.size == 2 * n - 1
    np.testing.assert_array_equal(grid.points[join], cps[1, 0])
    np.testing.assert_allclose(grid.points[join], cps[0, 3], atol=1e-14)
    assert grid.s[join] == pytest.approx(first_length, rel=1e-10)
    assert grid.piece[join - 1] == 0 and grid.piece[join] == 1
    assert grid.u1[join - 1] == 1.0 and grid.u0[join] == 0.0
    # The curvature jumps at the join (G1 only): the node carries the larger side.
    k_in = abs(float(CubicBezier(cps[0]).curvature([1.0])[0]))
    k_out = abs(float(CubicBezier(cps[1]).curvature([0.0])[0]))
    assert abs(k_in - k_out) > 0.1
    assert grid.kappa[join] >= max(k_in, k_out)


def test_discretise_stops_at_ends_and_direction_flips():
    cps = np.stack([two_piece_path()[0][0]] * 4)
    n = 5
    for dirs, stops in [
        ((1, 1, 1, 1), [0, 16]),
        ((1, -1, -1, 1), [0, 4, 12, 16]),
        ((-1, -1, -1, -1), [0, 16]),
        ((1, -1, 1, -1), [0, 4, 8, 12, 16]),
    ]:
        grid = discretise(cps, n, dirs)
        assert np.flatnonzero(grid.stop).tolist() == stops, dirs
    assert np.flatnonzero(discretise(cps, n).stop).tolist() == [0, 16]


def test_discretise_batch_equals_one_by_one():
    rng = np.random.default_rng(7)
    batch = rng.uniform(-2, 2, size=(4, 3, 2, 4, 2))
    grid = discretise(batch, 12, (1, -1))
    for i in range(4):
        for j in range(3):
            one = discretise(batch[i, j], 12, (1, -1))
            np.testing.assert_allclose(grid.s[i, j], one.s, rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(grid.points[i, j], one.points, rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(grid.kappa[i, j], one.kappa, rtol=1e-12)
            np.testing.assert_allclose(grid.kappa_max[i, j], one.kappa_max, rtol=1e-12)
            np.testing.assert_array_equal(grid.stop, one.stop)
            np.testing.assert_array_equal(grid.piece, one.piece)


def test_bezier_path_validates_and_measures():
    cps, first = two_piece_path()
    path = BezierPath(cps, (1, 1))
    assert path.pieces == 2
    assert path.arc_length() == pytest.approx(first + float(CubicBezier(cps[1]).arc_length(256)))
    single = BezierPath.single(CubicBezier(cps[0]))
    assert single.segments.shape == (1, 4, 2) and single.directions == (1,)
    with pytest.raises(ValueError):
        BezierPath(cps, (1,))
    with pytest.raises(ValueError):
        BezierPath(cps, (1, 2))
    with pytest.raises(ValueError):
        BezierPath(np.zeros((2, 3, 2)), (1, 1))


@pytest.mark.filterwarnings("error")
def test_peak_curvature_closed_form_and_stationary_points() -> None:
    """|K| = 1 - 4 (u - c)^2 on one interval, sampled at u = 0, 1/4, 1/2, 3/4, 1: the parabola
    through three samples is exact, so the peak 1 is found also between samples (c = 0.4). A
    stationary point of the curve (|K| = inf) makes its intervals' peaks inf, without a
    floating-point warning."""
    x_in = np.array([0.25, 0.5, 0.75])
    for c in (0.5, 0.4, 0.6):
        u = np.array([0.0, 1.0])
        k_node = (1.0 - 4.0 * (u - c) ** 2)[None]  # (1, 2)
        k_in = (1.0 - 4.0 * (x_in - c) ** 2)[None, None]  # (1, 1, 3)
        np.testing.assert_allclose(peak_curvature(k_node, x_in, k_in), [[1.0]], rtol=1e-12)
    k_node = np.array([[1.0, np.inf, 1.0]])
    k_in = np.array([[[1.0, 2.0, np.inf], [np.inf, 2.0, 1.0]]])
    assert np.all(np.isposinf(peak_curvature(k_node, x_in, k_in)))


def test_interval_demands_closed_forms() -> None:
    """Constant |K| = 1/R at the nodes and samples (a circle): nothing to raise, each end keeps
    1/R, with or without the yaw-rate part. A sample tighter than both ends (a peak inside the
    interval): both ends take the peak's curvature, the interval's limits then hold inside."""
    x_in = np.array([0.25, 0.5, 0.75])
    sp_node, sp_in = np.ones((1, 2)), np.ones((1, 1, 3))
    for yaw in (False, True):
        k = 0.4
        left, right = interval_demands(
            np.full((1, 2), k), x_in, np.full((1, 1, 3), k), sp_node, sp_in, np.full((1, 1), k), yaw
        )
        np.testing.assert_allclose(left, [[k]], rtol=1e-12)
        np.testing.assert_allclose(right, [[k]], rtol=1e-12)
        k_in = np.array([[[0.5, 2.0, 0.5]]])
        left, right = interval_demands(
            np.full((1, 2), 0.5), x_in, k_in, sp_node, sp_in, np.full((1, 1), 2.0), yaw
        )
        np.testing.assert_allclose(left, [[2.0]], rtol=1e-12)
        np.testing.assert_allclose(right, [[2.0]], rtol=1e-12)


@pytest.mark.parametrize("radius", [0.5, 3.0])
@pytest.mark.parametrize("nodes", [3, 9, 33])
def test_sagitta_bounds_the_curve_off_each_chord(radius: float, nodes: int) -> None:
    """Between two nodes the curve strays from their chord by at most the interval's sagitta
    (the quarter-arc cubic, measured at 201 points of every interval)."""
    cp = arc_piece(radius, 0.0, math.pi / 2)
    grid = discretise(cp[None], nodes)
    curve = CubicBezier(cp)
    for i in range(nodes - 1):
        u = np.linspace(grid.u0[i], grid.u1[i], 201)
        pts = curve.point(u)
        a, b = grid.points[i], grid.points[i + 1]
        t = np.clip(((pts - a) @ (b - a)) / ((b - a) @ (b - a)), 0.0, 1.0)
        off = np.linalg.norm(pts - (a + t[:, None] * (b - a)), axis=-1)
        assert off.max() <= grid.sagitta[i] * (1 + 1e-9)
        # ... and the bound is tight to leading order (a circle's sagitta is K h^2 / 8).
        assert off.max() >= grid.sagitta[i] / 1.1 * 0.98


def test_extra_samples_keep_the_arc_length_and_the_nodes() -> None:
    """More curvature samples change what the nodes must carry, not where they are."""
    cps, _ = two_piece_path()
    base = discretise(cps, 9)
    more = discretise(cps, 9, extra_samples=5)
    np.testing.assert_array_equal(more.s, base.s)
    np.testing.assert_array_equal(more.points, base.points)
    own = discretise(cps, 9, conservative=False).kappa  # each node's own |K|
    assert np.all(more.kappa >= own * (1 - 1e-12))


def test_regularity_of_a_straight_piece_and_of_a_cusp() -> None:
    """|B'(u)| / control-polygon length: 1 for a straight piece with its control points at the
    thirds (|B'| = 3 L / 3 everywhere); 0 where the tangent reverses inside the piece."""
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert discretise(line[None], 11).regularity == pytest.approx(1.0, rel=1e-12)
    cusp = np.array([[0.0, 0.0], [2.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    assert discretise(cusp[None], 11).regularity == 0.0
