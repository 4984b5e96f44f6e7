"""Minimum-time velocity profiles: closed forms, limits from the sampled trajectory, and toppra.

Every expected value here is computed independently of :mod:`fleetplan.motion.profile`: closed forms
(trapezoid, triangle, a circle driven at its radial limit, with or without the friction
ellipse), finite differences of the sampled positions, and toppra (Pham & Pham's reachability
TOPP) on an arc-length parametrisation built here with numpy.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math

import numpy as np
import pytest
import toppra
import toppra.algorithm
import toppra.constraint
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import fleetplan
from fleetplan.geometry.bezier import BezierPath, CubicBezier, control_points_from_poses, discretise
from fleetplan.motion.profile import grid_profile, sample_grid_track

logging.getLogger("toppra").setLevel(logging.ERROR)


def limits(**kw) -> fleetplan.Limits:
    return fleetplan.Limits(**kw)


def straight(length: float, d1: float, d2: float) -> CubicBezier:
    """A straight cubic along x; d1 = d2 = L/3 is the uniform-speed parametrisation."""
    return CubicBezier.from_poses([0.0, 0.0, 0.0], [length, 0.0, 0.0], d1, d2)


def arc_piece(radius: float, theta0: float, theta1: float) -> np.ndarray:
    """Cubic approximation of the counter-clockwise arc theta0 -> theta1 about the origin."""
    k = 4.0 / 3.0 * math.tan((theta1 - theta0) / 4.0) * radius
    p0 = radius * np.array([math.cos(theta0), math.sin(theta0)])
    p3 = radius * np.array([math.cos(theta1), math.sin(theta1)])
    t0 = np.array([-math.sin(theta0), math.cos(theta0)])
    t3 = np.array([-math.sin(theta1), math.cos(theta1)])
    return np.array([p0, p0 + k * t0, p3 - k * t3, p3])


def semicircle(radius: float, pieces: int = 8) -> BezierPath:
    """Half a circle in 22.5-degree cubics: |K R - 1| < 1e-4 everywhere."""
    edges = np.linspace(0.0, math.pi, pieces + 1)
    segs = np.stack([arc_piece(radius, a, b) for a, b in itertools.pairwise(edges)])
    return BezierPath(segs, (1,) * pieces)


def s_curve() -> BezierPath:
    return BezierPath.single(CubicBezier.from_poses([0, 0, 0], [3, 1, 0], 1.5, 1.5))


def u_turn() -> BezierPath:
    return BezierPath.single(CubicBezier.from_poses([0, 0, 0], [0, 1, math.pi], 1.2, 1.2))


def two_bends() -> BezierPath:
    a = control_points_from_poses([0, 0, 0], [1, 1, math.pi / 4], 0.6, 0.4)
    b = control_points_from_poses([1, 1, math.pi / 4], [2.5, 1.2, -0.3], 0.5, 0.7)
    return BezierPath(np.stack([a, b]), (1, 1))


PATHS = {"s-curve": s_curve, "u-turn": u_turn, "two-bends": two_bends}


def finite_differences(points: np.ndarray, dt: float):
    """Speed, tangential and signed radial acceleration by central differences of positions."""
    vel = (points[2:] - points[:-2]) / (2 * dt)
    acc = (points[2:] - 2 * points[1:-1] + points[:-2]) / dt**2
    speed = np.linalg.norm(vel, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tangent = vel / speed[:, None]
    a_t = np.einsum("kd,kd->k", acc, tangent)
    a_r = tangent[:, 0] * acc[:, 1] - tangent[:, 1] * acc[:, 0]
    return speed, a_t, a_r, vel


# -- closed forms on a straight line -----------------------------------------------------------
def straight_line_speed(s: np.ndarray, length: float, v_max: float, a: float) -> np.ndarray:
    """sqrt(min(2 a s, v_max^2, 2 a (L - s))); pass the grid's own L (it rounds at 1e-15)."""
    return np.sqrt(np.minimum(np.minimum(2 * a * s, v_max**2), 2 * a * (length - s)))


@pytest.mark.parametrize(
    "length, v_max, a, nodes",
    [(4.0, 2.0, 2.0, 401), (5.0, 1.0, 0.5, 501), (2.5, 1.2, 1.8, 501), (10.0, 3.0, 1.0, 1801)],
)
def test_trapezoid_closed_form(length, v_max, a, nodes):
    assert length > v_max**2 / a
    # Uniform parametrisation: nodes are evenly spaced in s, and the two switch points
    # s = v^2 / 2a and L - v^2 / 2a are nodes, where the closed form is exact.
    switch = v_max**2 / (2 * a) / length * (nodes - 1)
    assert switch == pytest.approx(round(switch), abs=1e-9)
    curve = straight(length, length / 3, length / 3)
    prof = fleetplan.time_optimal_profile(
        curve, limits(v_max=v_max, a_t_max=a, a_r_max=1.0), nodes_per_piece=nodes
    )
    assert prof.duration == pytest.approx(length / v_max + v_max / a, rel=1e-9)
    assert prof.length == pytest.approx(length, rel=1e-14)
    np.testing.assert_allclose(
        prof.v, straight_line_speed(prof.grid.s, prof.length, v_max, a), rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize("length, v_max, a", [(1.0, 3.0, 1.0), (2.0, 2.0, 0.5), (0.3, 5.0, 4.0)])
def test_triangle_closed_form(length, v_max, a):
    assert length < v_max**2 / a
    curve = straight(length, length / 3, length / 3)
    prof = fleetplan.time_optimal_profile(
        curve, limits(v_max=v_max, a_t_max=a, a_r_max=1.0), nodes_per_piece=1001
    )
    assert prof.duration == pytest.approx(2 * math.sqrt(length / a), rel=1e-9)
    assert prof.v.max() == pytest.approx(math.sqrt(a * length), rel=1e-9)


@pytest.mark.parametrize("d1, d2", [(0.1, 0.6), (0.7, 0.05), (0.25, 0.25)])
@pytest.mark.parametrize("v_max, a", [(2.0, 2.0), (3.0, 1.0)])
def test_straight_line_parametrisation_does_not_matter(d1, d2, v_max, a):
    length = 4.0
    curve = straight(length, d1 * length, d2 * length)
    lim = limits(v_max=v_max, a_t_max=a, a_r_max=1.0)
    expected = length / v_max + v_max / a if length > v_max**2 / a else 2 * math.sqrt(length / a)
    # At every node the speed is the closed form, whatever the parametrisation ...
    prof = fleetplan.time_optimal_profile(curve, lim)
    np.testing.assert_allclose(
        prof.v, straight_line_speed(prof.grid.s, prof.length, v_max, a), rtol=1e-9, atol=1e-12
    )
    # ... and the duration too, up to the interval holding a switch point, where v^2 is taken
    # linear in s: an O(ds^2) error, 1e-7 at the default 2 mm grid, < 1e-9 at 0.1 mm.
    assert prof.duration == pytest.approx(expected, rel=1e-6)
    fine = fleetplan.time_optimal_profile(curve, lim, nodes_per_piece=40001)
    assert fine.duration == pytest.approx(expected, rel=1e-9)


# -- a circle driven at its radial limit -------------------------------------------------------
@pytest.mark.parametrize("radius, a_r", [(1.5, 0.6), (0.5, 2.0)])
def test_circle_is_driven_at_sqrt_ar_r(radius, a_r):
    path = semicircle(radius)
    v_c = math.sqrt(a_r * radius)
    a_t = 1.0
    assert v_c < 2.0
    prof = fleetplan.time_optimal_profile(path, limits(v_max=2.0, a_t_max=a_t, a_r_max=a_r))
    length = math.pi * radius
    assert prof.length == pytest.approx(length, rel=1e-6)
    ramp = v_c**2 / (2 * a_t)
    cruise = (prof.grid.s > ramp + 0.01) & (prof.grid.s < length - ramp - 0.01)
    assert cruise.sum() > 100
    # |K R - 1| < 1e-4 for the 22.5-degree cubics: v = sqrt(a_r / K) within 5e-5.
    np.testing.assert_allclose(prof.v[cruise], v_c, rtol=1e-4)
    assert prof.v.max() <= v_c * (1 + 1e-4)
    # A trapezoid with cruise speed sqrt(a_r R).
    assert prof.duration == pytest.approx(length / v_c + v_c / a_t, rel=1e-5)


@pytest.mark.parametrize("radius, a_r", [(1.5, 0.6), (0.5, 2.0)])
def test_circle_under_the_friction_ellipse_closed_form(radius, a_r):
    # On a circle, (dv^2/ds / 2 a_t)^2 + (v^2 / (R a_r))^2 = 1 while accelerating. With
    # w = v^2 / v_c^2: s = v_c^2 / (2 a_t) asin(w), reached at w = 1 after pi v_c^2 / (4 a_t),
    # in t = v_c / (4 a_t) B(1/4, 1/2) (substitute x = w^2 in the time integral).
    path = semicircle(radius)
    a_t = 1.0
    v_c = math.sqrt(a_r * radius)
    beta = math.gamma(0.25) * math.gamma(0.5) / math.gamma(0.75)
    s_ramp = math.pi * v_c**2 / (4 * a_t)
    t_ramp = v_c / (4 * a_t) * beta
    length = math.pi * radius
    expected = 2 * t_ramp + (length - 2 * s_ramp) / v_c
    lim = limits(v_max=2.0, a_t_max=a_t, a_r_max=a_r, friction_ellipse=True)
    prof = fleetplan.time_optimal_profile(path, lim)
    # The ramp ends where the ellipse is tangent to the radial ceiling (a sqrt singularity in
    # dv/ds): the error is first order in the grid spacing, ~1e-4 at 2 mm.
    assert prof.duration == pytest.approx(expected, rel=2e-4)
    assert prof.duration >= expected * (1 - 1e-6)


# -- the sampled trajectory obeys the limits ---------------------------------------------------
DT = 1e-3


@pytest.mark.parametrize("name", sorted(PATHS))
@pytest.mark.parametrize("ellipse", [False, True])
def test_sampled_trajectory_respects_limits(name, ellipse):
    v_max, a_t_max, a_r_max = 2.0, 1.5, 1.0
    lim = limits(v_max=v_max, a_t_max=a_t_max, a_r_max=a_r_max, friction_ellipse=ellipse)
    prof = fleetplan.time_optimal_profile(PATHS[name](), lim)
    t = np.arange(-0.02, prof.duration + 0.02, DT)
    smp = prof.sample(t)
    speed, a_t, a_r, _ = finite_differences(smp.points, DT)
    moving = speed > 0.05  # the tangent is defined
    assert np.all(speed <= v_max * 1.01)
    assert np.all(np.abs(a_t[moving]) <= a_t_max * 1.01)
    assert np.all(np.abs(a_r[moving]) <= a_r_max * 1.01)
    # The limits are actually used (a minimum-time profile saturates them).
    assert np.abs(a_t[moving]).max() > 0.95 * a_t_max
    assert np.abs(a_r[moving]).max() > 0.95 * a_r_max
    if ellipse:
        budget = (a_t[moving] / a_t_max) ** 2 + (a_r[moving] / a_r_max) ** 2
        assert budget.max() <= 1.02
    # The reported speed is the speed of the positions: the central difference differs by at
    # most a_max dt / 2 where the acceleration jumps, and by O(dt^2) elsewhere.
    np.testing.assert_allclose(speed, np.abs(smp.v[1:-1]), rtol=0, atol=a_t_max * DT)
    # Reported accelerations match the limits too.
    assert np.all(np.abs(smp.v) <= v_max * (1 + 1e-12))
    assert np.all(np.abs(smp.a_t) <= a_t_max * (1 + 1e-9))
    assert np.all(np.abs(smp.a_r) <= a_r_max * (1 + 1e-3))


@pytest.mark.parametrize("name", sorted(PATHS))
def test_starts_and_ends_at_rest(name):
    path = PATHS[name]()
    prof = fleetplan.time_optimal_profile(path, limits(v_max=1.0, a_t_max=1.0, a_r_max=1.0))
    assert prof.feasible
    assert prof.v[0] == 0.0 and prof.v[-1] == 0.0
    assert prof.t[0] == 0.0
    assert prof.duration == prof.t[-1]
    assert np.all(np.diff(prof.t) > 0)
    start = path.segments[0, 0]
    goal = path.segments[-1, 3]
    smp = prof.sample(np.array([-1.0, 0.0, prof.duration, prof.duration + 5.0]))
    np.testing.assert_allclose(smp.points[:2], [start, start], atol=1e-12)
    np.testing.assert_allclose(smp.points[2:], [goal, goal], atol=1e-9)
    np.testing.assert_array_equal(smp.v, 0.0)
    np.testing.assert_array_equal(smp.a_t, 0.0)
    # Constant acceleration per interval: node times are 2 ds / (v_i + v_i+1).
    dt = 2 * np.diff(prof.grid.s) / (prof.v[:-1] + prof.v[1:])
    np.testing.assert_allclose(np.diff(prof.t), dt, rtol=1e-12)


@pytest.mark.parametrize("name", sorted(PATHS))
def test_friction_ellipse_at_nodes_and_by_finite_differences(name):
    a_t_max, a_r_max = 1.2, 0.8
    path = PATHS[name]()
    ell = fleetplan.time_optimal_profile(
        path, limits(v_max=3.0, a_t_max=a_t_max, a_r_max=a_r_max, friction_ellipse=True)
    )
    box = fleetplan.time_optimal_profile(path, limits(v_max=3.0, a_t_max=a_t_max, a_r_max=a_r_max))
    k = ell.grid.kappa
    a = ell.a
    # Each interval's constant acceleration must fit the ellipse at both of its ends.
    for end in (slice(None, -1), slice(1, None)):
        a_r = ell.v[end] ** 2 * k[end]
        assert np.all((a / a_t_max) ** 2 + (a_r / a_r_max) ** 2 <= 1 + 1e-6)
    t = np.arange(0.0, ell.duration, DT)
    speed, fa_t, fa_r, _ = finite_differences(ell.sample(t).points, DT)
    moving = speed > 0.05
    assert np.max((fa_t[moving] / a_t_max) ** 2 + (fa_r[moving] / a_r_max) ** 2) <= 1.02
    # The ellipse is inside the box: it can only be slower.
    assert ell.duration >= box.duration
    assert ell.duration > box.duration * 1.001


def test_yaw_rate_limit():
    path = u_turn()
    free = fleetplan.time_optimal_profile(path, limits(v_max=2.0, a_t_max=2.0, a_r_max=2.0))
    k = free.grid.kappa
    yaw = 0.5 * float(np.max(free.v * k))  # binds on half the peak yaw rate
    prof = fleetplan.time_optimal_profile(
        path, limits(v_max=2.0, a_t_max=2.0, a_r_max=2.0, yaw_rate_max=yaw)
    )
    assert np.all(prof.v * k <= yaw * (1 + 1e-9))
    assert prof.duration > free.duration
    t = np.arange(0.0, prof.duration, DT)
    heading = np.unwrap(prof.sample(t).heading)
    rate = (heading[2:] - heading[:-2]) / (2 * DT)
    assert np.abs(rate).max() <= yaw * 1.01
    assert np.abs(rate).max() >= yaw * 0.99


def test_curvature_max_marks_the_path_infeasible():
    path = u_turn()
    lim = {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0}
    u = np.linspace(0, 1, 4001)
    k_peak = float(np.abs(CubicBezier(path.segments[0]).curvature(u)).max())
    loose = fleetplan.time_optimal_profile(path, limits(**lim, curvature_max=1.05 * k_peak))
    tight = fleetplan.time_optimal_profile(path, limits(**lim, curvature_max=0.95 * k_peak))
    plain = fleetplan.time_optimal_profile(path, limits(**lim))
    assert loose.feasible and loose.curvature_ok
    assert not tight.feasible and not tight.curvature_ok
    assert plain.feasible
    # curvature_max is a check on the path, not a speed limit.
    assert tight.duration == plain.duration == loose.duration


@pytest.mark.parametrize("delay, scale", [(0.0, 0.5), (1.25, 1.0), (0.4, 0.7)])
def test_delay_and_scale(delay, scale):
    path = two_bends()
    lim = limits(v_max=2.0, a_t_max=1.5, a_r_max=1.0)
    prof = fleetplan.time_optimal_profile(path, lim)
    finish = delay + prof.duration / scale
    t = np.arange(0.0, finish + 0.3, DT)
    slow = prof.sample(t, delay=delay, scale=scale)
    ref = prof.sample(scale * (t - delay))
    np.testing.assert_allclose(slow.points, ref.points, atol=1e-12)
    np.testing.assert_allclose(slow.v, scale * ref.v, atol=1e-12)
    np.testing.assert_allclose(slow.a_t, scale**2 * ref.a_t, atol=1e-12)
    np.testing.assert_allclose(slow.a_r, scale**2 * ref.a_r, atol=1e-12)
    before, after = slow.points[t <= delay], slow.points[t >= finish]
    np.testing.assert_allclose(
        before, np.broadcast_to(path.segments[0, 0], before.shape), atol=1e-12
    )
    np.testing.assert_allclose(after, np.broadcast_to(path.segments[-1, 3], after.shape), atol=1e-9)
    assert np.all(slow.v[(t <= delay) | (t >= finish)] == 0)
    # Finite differences: speeds scale by `scale`, accelerations by its square.
    speed, a_t, a_r, _ = finite_differences(slow.points, DT)
    moving = speed > 0.05 * scale
    assert speed.max() <= 2.0 * scale * 1.01
    assert np.abs(a_t[moving]).max() <= 1.5 * scale**2 * 1.01
    assert np.abs(a_r[moving]).max() <= 1.0 * scale**2 * 1.01
    assert np.abs(a_r[moving]).max() >= 1.0 * scale**2 * 0.95
    # The last moving instant is the finish time.
    assert t[np.flatnonzero(slow.v > 0)[-1]] == pytest.approx(finish, abs=2 * DT)


# -- monotonicity ------------------------------------------------------------------------------
MONO_NODES = 200
limit_value = st.floats(0.3, 3.0)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.filter_too_much],
)
@given(
    goal=st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi)),
    heading=st.floats(-math.pi, math.pi),
    d=st.tuples(st.floats(0.2, 2.0), st.floats(0.2, 2.0)),
    base=st.tuples(limit_value, limit_value, limit_value),
    factor=st.floats(0.3, 1.0),
    which=st.sampled_from(["v_max", "a_t_max", "a_r_max", "yaw_rate_max", "friction_ellipse"]),
    ellipse=st.booleans(),
)
def test_tightening_a_limit_never_shortens_the_duration(
    goal, heading, d, base, factor, which, ellipse
):
    curve = CubicBezier.from_poses([0.0, 0.0, heading], goal, *d)
    speed = np.linalg.norm(curve.derivative(np.linspace(0, 1, 1001), 1), axis=-1)
    assume(speed.min() > 0.3 * speed.max())  # no near-cusp (see the xfail below)
    loose = {"v_max": base[0], "a_t_max": base[1], "a_r_max": base[2], "friction_ellipse": ellipse}
    tight = dict(loose)
    if which == "friction_ellipse":
        tight["friction_ellipse"] = True
    elif which == "yaw_rate_max":
        tight["yaw_rate_max"] = 3.0 * factor
    else:
        tight[which] = loose[which] * factor
    t_loose = fleetplan.time_optimal_profile(curve, limits(**loose), nodes_per_piece=MONO_NODES)
    t_tight = fleetplan.time_optimal_profile(curve, limits(**tight), nodes_per_piece=MONO_NODES)
    assert t_tight.duration >= t_loose.duration * (1 - 1e-12)


# A tight hairpin on the search's coarse grid (the planner's cost uses 48 nodes per piece).
HAIRPIN = np.array([[0.0, 0.0], [-0.13, 0.27], [1.67, -0.94], [1.96, -0.43]])


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason=(
        "profile.py friction-ellipse forward pass is greedy: a node reached exactly on the "
        "radial ceiling (v^2 K = a_r_max) leaves no tangential budget, so the next intervals "
        "get a = 0 and the vehicle crawls; a lower ceiling there (here from yaw_rate_max) lets "
        "it accelerate, so adding a limit shortens the time (4.478 s -> 4.333 s)"
    ),
)
def test_ellipse_yaw_limit_never_shortens_the_duration_on_a_coarse_grid():
    base = {"v_max": 1.6, "a_t_max": 1.3, "a_r_max": 0.38, "friction_ellipse": True}
    curve = CubicBezier(HAIRPIN)
    free = fleetplan.time_optimal_profile(curve, limits(**base), nodes_per_piece=48)
    # Every node of `limited` meets the ellipse on the same grid, so it is feasible for the free
    # problem too: the free minimum time cannot be longer.
    limited = fleetplan.time_optimal_profile(
        curve, limits(**base, yaw_rate_max=5.0), nodes_per_piece=48
    )
    np.testing.assert_array_equal(limited.grid.kappa, free.grid.kappa)
    for end in (slice(None, -1), slice(1, None)):
        budget = (limited.a / 1.3) ** 2 + (
            limited.v[end] ** 2 * limited.grid.kappa[end] / 0.38
        ) ** 2
        assert np.all(budget <= 1 + 1e-9)
    assert np.all(limited.v <= 1.6)
    assert free.duration <= limited.duration * (1 + 1e-12)


# -- toppra: an independent time-optimal parametrisation ---------------------------------------
def bernstein(cp: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Point and hodograph of eq. (5) in Bernstein form (not fleetplan's power form)."""
    u = u[:, None]
    w = np.hstack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3])
    dw = np.hstack([(1 - u) ** 2, 2 * u * (1 - u), u**2])
    return w @ cp, 3.0 * dw @ np.diff(cp, axis=0)


def toppra_duration(
    cp: np.ndarray,
    v_max: float,
    a_t_max: float,
    a_r_max: float,
    *,
    grid_points: int = 1001,
    ellipse_sides: int = 0,
    ellipse_inner: bool = False,
) -> float:
    """Rest-to-rest minimum time along a cubic, by toppra.

    The curve is reparametrised by arc length here (dense trapezoid integration of |B'(u)|,
    then a toppra SplineInterpolator of x(s), y(s)); toppra's own path is the 1-DOF q(s) = s, so
    q_dot = s_dot is the speed and q_ddot the tangential acceleration. The second-order
    constraint w = [q_ddot, |K(q)| q_dot^2] (K from the spline's derivatives) is bounded by
    a box, or by a polygon around the friction ellipse (the ellipse itself is not linear in
    (s_ddot, s_dot^2); a regular polygon with ``ellipse_sides`` facets on [0, pi] is, and
    ``ellipse_inner`` shrinks it inside the ellipse, so the two bracket the ellipse's time).
    """
    u = np.linspace(0.0, 1.0, 40001)
    _, hodo = bernstein(cp, u)
    speed = np.hypot(hodo[:, 0], hodo[:, 1])
    s_of_u = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    length = float(s_of_u[-1])
    knots = np.linspace(0.0, length, 4001)
    xy, _ = bernstein(cp, np.interp(knots, s_of_u, u))
    geometry = toppra.SplineInterpolator(knots, xy)

    def curvature(q: float) -> float:
        d1, d2 = geometry(q, 1), geometry(q, 2)
        return abs(d1[0] * d2[1] - d1[1] * d2[0]) / math.hypot(d1[0], d1[1]) ** 3

    if ellipse_sides:
        theta = np.linspace(0.0, math.pi, ellipse_sides + 1)
        F = np.stack([np.cos(theta) / a_t_max, np.sin(theta) / a_r_max], axis=-1)
        g = np.full(theta.size, math.cos(math.pi / ellipse_sides) if ellipse_inner else 1.0)
    else:
        F = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
        g = np.array([a_t_max, a_t_max, a_r_max])
    accel = toppra.constraint.SecondOrderConstraint(
        lambda q, qd, qdd: np.array([qdd[0], curvature(q[0]) * qd[0] ** 2]),
        lambda q: F,
        lambda q: g,
        dof=1,
    )
    speed_limit = toppra.constraint.JointVelocityConstraint(np.array([[-v_max, v_max]]))
    path = toppra.SplineInterpolator(knots, knots[:, None])
    grid = np.linspace(0.0, length, grid_points)
    algo = toppra.algorithm.TOPPRA(
        [speed_limit, accel], path, gridpoints=grid, solver_wrapper="seidel"
    )
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    assert algo.problem_data.return_code == toppra.algorithm.ParameterizationReturnCode.Ok
    # Constant s_ddot per stage (toppra's model): each stage takes 2 ds / (sd_i + sd_i+1).
    return float(np.sum(2.0 * np.diff(grid) / (sd[1:] + sd[:-1])))


def oracle_cases(n: int = 20, seed: int = 2011) -> list[tuple[np.ndarray, dict]]:
    """Random cubics (bends, S-curves, U-turns) from a seeded generator, no near-cusps."""
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < n:
        th0 = rng.uniform(-math.pi, math.pi)
        chord = rng.uniform(1.0, 4.0)
        phi = rng.uniform(-math.pi, math.pi)
        goal = [chord * math.cos(phi), chord * math.sin(phi), th0 + rng.uniform(-math.pi, math.pi)]
        d1, d2 = rng.uniform(0.15, 1.2, 2) * chord
        cp = control_points_from_poses([0.0, 0.0, th0], goal, d1, d2)
        _, hodo = bernstein(cp, np.linspace(0.0, 1.0, 2001))
        speed = np.hypot(hodo[:, 0], hodo[:, 1])
        if speed.min() < 0.25 * speed.max():
            continue
        lim = {
            "v_max": rng.uniform(0.5, 3.0),
            "a_t_max": rng.uniform(0.5, 3.0),
            "a_r_max": rng.uniform(0.3, 3.0),
        }
        cases.append((cp, lim))
    return cases


ORACLE = oracle_cases()


@pytest.mark.parametrize("case", range(len(ORACLE)))
def test_duration_agrees_with_toppra(case):
    cp, lim = ORACLE[case]
    expected = toppra_duration(cp, lim["v_max"], lim["a_t_max"], lim["a_r_max"])
    prof = fleetplan.time_optimal_profile(CubicBezier(cp), limits(**lim))
    assert prof.duration == pytest.approx(expected, rel=5e-3)
    # The final profile raises a node's curvature where an interval next to it needs that for its
    # limits to hold inside it, so it can only be slower than the optimum (by O(ds^2)); on node
    # curvature alone it is the optimum.
    assert prof.duration >= expected * (1 - 1e-4)
    plain = grid_profile(discretise(cp[None], 1001, conservative=False), **lim)
    assert float(plain.duration) == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("case", range(0, len(ORACLE), 2))
def test_friction_ellipse_duration_agrees_with_toppra(case):
    cp, lim = ORACLE[case]
    args = (cp, lim["v_max"], lim["a_t_max"], lim["a_r_max"])
    outer = toppra_duration(*args, ellipse_sides=128)  # polygon around the ellipse: a lower bound
    inner = toppra_duration(*args, ellipse_sides=128, ellipse_inner=True)  # inside: upper bound
    assert outer <= inner <= outer * 1.001
    lim_e = limits(**lim, friction_ellipse=True)
    prof = fleetplan.time_optimal_profile(CubicBezier(cp), lim_e)
    assert prof.duration == pytest.approx(outer, rel=5e-3)
    # toppra imposes its polygon at its 1001 grid points only, so "outer" bounds the continuous
    # optimum only to within its discretisation: fleetplan may be a few 1e-4 faster. That it is
    # not faster by breaking the ellipse is checked on dense samples of the profile itself.
    assert prof.duration >= outer * (1 - 5e-4)
    smp = prof.sample(np.linspace(0.0, prof.duration, 20001))
    use = (smp.a_t / lim_e.a_t_max) ** 2 + (smp.a_r / lim_e.a_r_max) ** 2
    assert use.max() <= 1.0 + 1e-5


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    x=st.floats(1.0, 6.0),
    y=st.floats(-3.0, 3.0),
    h0=st.floats(-2.5, 2.5),
    h1=st.floats(-2.5, 2.5),
    d1=st.floats(0.2, 3.0),
    d2=st.floats(0.2, 3.0),
    yaw=st.booleans(),
)
def test_search_grid_profile_keeps_the_limits_between_nodes(x, y, h0, h1, d1, d2, yaw):
    """The planner's search-grid profile (48 nodes per piece, curvature raised where an interval
    needs it, 32 samples per interval) keeps a_r and the yaw rate within their limits between
    its nodes: sampled densely in time on the curve itself."""
    from fleetplan.search.build import search_grid_profile

    cp = control_points_from_poses(np.array([0.0, 0.0, h0]), np.array([x, y, h1]), d1, d2)
    assume(float(discretise(cp[None, None], 200, conservative=False).regularity[0]) > 0.05)
    lim = limits(v_max=2.0, a_t_max=1.5, a_r_max=1.0, yaw_rate_max=1.2 if yaw else None)
    prof = search_grid_profile(BezierPath.single(cp), lim, 48)
    assume(prof.feasible)
    smp = prof.sample(np.linspace(0.0, prof.duration, 40001))
    assert np.max(np.abs(smp.a_r)) <= lim.a_r_max * (1 + 1e-3)
    assert np.max(np.abs(smp.v)) <= lim.v_max * (1 + 1e-9)
    assert np.max(np.abs(smp.a_t)) <= lim.a_t_max * (1 + 1e-9)
    if yaw:
        kappa = np.where(np.abs(smp.v) > 1e-9, np.abs(smp.a_r) / np.maximum(smp.v**2, 1e-300), 0.0)
        assert np.max(np.abs(smp.v) * kappa) <= lim.yaw_rate_max * (1 + 1e-3)
    # The fine profile is the faster one: the search grid only raises ceilings.
    assert prof.duration >= fleetplan.time_optimal_profile(BezierPath.single(cp), lim).duration * (
        1 - 1e-3
    )


# -- sampling a batch of grid profiles at common times -------------------------------------------
def trapezoid_position(t: np.ndarray) -> np.ndarray:
    """x(t) of a 4 m straight run at v_max = 1 m/s, a = 1 m/s^2 from rest to rest: 1 s up to
    speed (0.5 m), 3 s at speed, 1 s down; before 0 at the start, after 5 s at the goal."""
    t = np.clip(t, 0.0, 5.0)
    up = 0.5 * t**2
    cruise = 0.5 + (t - 1.0)
    down = 4.0 - 0.5 * (5.0 - t) ** 2
    return np.where(t < 1.0, up, np.where(t < 4.0, cruise, down))


@pytest.mark.parametrize("sample", [sample_grid_track, sample_grid_track.reference])
def test_sample_grid_track_closed_form_with_delay_and_scale(sample) -> None:
    """Three rows of the same straight line, at full speed, delayed by 0.5 s, and at 0.8 of
    the speed (s'(t) = s(0.8 t)); nodes every 0.1 m, so the switches at 0.5 m and 3.5 m are
    nodes and the piecewise-quadratic s(t) is exact. A straight line has no sagitta: the
    deviation bound is 0."""
    grid = discretise(np.broadcast_to(straight(4.0, 4 / 3, 4 / 3).control_points, (3, 1, 4, 2)), 41)
    prof = grid_profile(grid, 1.0, 1.0, 1.0)
    np.testing.assert_allclose(prof.duration, 5.0, rtol=1e-12)
    times = np.linspace(-1.0, 8.0, 181)
    delay, scale = np.array([0.0, 0.5, 0.0]), np.array([1.0, 1.0, 0.8])
    pos, dev = sample(prof, grid.points, grid.sagitta, times, delay, scale)
    assert pos.shape == (3, 181, 2) and dev.shape == (3, 181)
    for r in range(3):
        x = trapezoid_position(scale[r] * (times - delay[r]))
        np.testing.assert_allclose(pos[r, :, 0], x, atol=1e-12)
    np.testing.assert_allclose(pos[..., 1], 0.0, atol=1e-15)
    np.testing.assert_array_equal(dev, 0.0)
    only, none = sample(prof, grid.points, None, times, delay, scale)
    np.testing.assert_array_equal(only, pos)
    assert none is None


@pytest.mark.parametrize("sample", [sample_grid_track, sample_grid_track.reference])
def test_sample_grid_track_keeps_an_undrivable_row_at_its_start(sample) -> None:
    """A row whose profile cannot get going (at rest at the first node, the next one never
    reached: infinite times) stays at its first node, while the row beside it drives."""
    grid = discretise(np.broadcast_to(straight(2.0, 2 / 3, 2 / 3).control_points, (2, 1, 4, 2)), 9)
    prof = grid_profile(grid, 1.0, 1.0, 1.0)
    stuck = np.arange(2)[:, None] == 1
    broken = dataclasses.replace(
        prof,
        t=np.where(stuck & (np.arange(9) > 0), np.inf, prof.t),
        v=np.where(stuck, 0.0, prof.v),
        a=np.where(stuck, 0.0, prof.a),
    )
    pos, _ = sample(broken, grid.points, None, np.linspace(0.0, 5.0, 11))
    np.testing.assert_array_equal(pos[1], np.broadcast_to(grid.points[1, 0], (11, 2)))
    np.testing.assert_allclose(pos[0, -1], grid.points[0, -1], atol=1e-12)
