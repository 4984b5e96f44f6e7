"""Minimum-time velocity profiles along a path (replaces the paper's Section III-C).

The paper builds the speed from two candidates (radial-limited and tangential-limited speed,
eqs. 20-24), which is feasible but not time-optimal. Here the profile is the exact minimum-time
solution on an arc-length grid s_0 < ... < s_M-1, by forward-backward integration:

* a speed ceiling at every node, v^2 <= min(v_max^2, a_r_max / |K|, (yaw_rate_max / |K|)^2),
  with K the curvature of eq. (21) and a_r = v^2 |K| (eq. 22 with the misprint corrected),
  and v = 0 where the vehicle must be at rest (both ends, every cusp);
* constant tangential acceleration inside every grid interval, so v^2 is linear in s there:
  v_{i+1}^2 = v_i^2 + 2 a_i (s_{i+1} - s_i);
* the forward pass accelerates as hard as allowed, the backward pass brakes as late as allowed;
  the profile is their pointwise minimum.

With box limits (eqs. 2-3) the tangential bound is a constant, and the forward pass unrolls to
a closed form, v_f^2(s_i) = min_{j<=i} (ceil_j^2 + 2 a_t_max (s_i - s_j)): one cumulative minimum,
vectorised over any batch. With the friction ellipse (eq. 24) the bound depends on the speed and
curvature at both ends of an interval and the passes run node by node (vectorised over the batch).

Sampling is exact for that profile: within interval i, s(t) = s_i + v_i t + a_i t^2 / 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fleetplan import kernels
from fleetplan.geometry.bezier import BezierPath, CubicBezier, FloatArray, PathGrid

#: Default grid spacing for a single final profile (m). Fine enough that the curvature varies
#: little inside an interval; the planner uses a much coarser grid while it searches.
DEFAULT_DS = 0.002


class LimitsLike(Protocol):
    v_max: float
    a_t_max: float
    a_r_max: float
    friction_ellipse: bool
    yaw_rate_max: float | None
    curvature_max: float | None


@dataclass(frozen=True)
class GridProfile:
    """Minimum-time profiles on a batch of grids; batch shape ``B``, ``M`` nodes.

    ``s``, ``v``, ``t`` ``(*B, M)``: arc length (m), speed (m/s) and time (s) at each node;
    ``a`` ``(*B, M-1)`` the constant tangential acceleration of each interval (m/s^2);
    ``duration`` ``(*B,)`` (inf when the path cannot be driven, e.g. a stop inside an interval);
    ``curvature_ok`` ``(*B,)`` False where the path is tighter than curvature_max.
    """

    s: FloatArray
    v: FloatArray
    t: FloatArray
    a: FloatArray
    duration: FloatArray
    curvature_ok: NDArray[np.bool_]


def speed_ceiling_squared(
    kappa: FloatArray,
    v_max: ArrayLike,
    a_r_max: ArrayLike,
    yaw_rate_max: ArrayLike,
) -> FloatArray:
    """v^2 ceiling at each node: ``kappa`` ``(*B, M)``, limits ``(*B,)`` -> ``(*B, M)``.

    ``yaw_rate_max`` may be ``inf`` (no yaw-rate limit).
    """
    k = np.abs(kappa)
    vmax = np.asarray(v_max, dtype=float)[..., None]
    ar = np.asarray(a_r_max, dtype=float)[..., None]
    yaw = np.asarray(yaw_rate_max, dtype=float)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        radial = np.where(k > 0, ar / k, np.inf)  # eq. (22): v^2 |K| <= a_r_max
        turning = np.where(k > 0, (yaw / k) ** 2, np.inf)  # |v K| <= yaw_rate_max
    return np.minimum(np.minimum(vmax**2, radial), turning)


def _forward_box(s: FloatArray, ceil2: FloatArray, a_max: FloatArray) -> FloatArray:
    """Closed-form forward pass, v^2_i = 2 a s_i + min_{j<=i}(ceil2_j - 2 a s_j)."""
    two_a = 2.0 * a_max[..., None]
    return two_a * s + np.minimum.accumulate(ceil2 - two_a * s, axis=-1)


def _ellipse_step(
    v2: FloatArray, ds: FloatArray, k0: FloatArray, k1: FloatArray, at: FloatArray, ar: FloatArray
) -> FloatArray:
    """Largest constant acceleration >= 0 over one interval inside the friction ellipse (eq. 24).

    It must hold at both ends: (a/at)^2 + (v0^2 k0/ar)^2 <= 1 and, with v1^2 = v0^2 + 2 a ds,
    (a/at)^2 + ((v0^2 + 2 a ds) k1/ar)^2 <= 1, a quadratic in a whose larger root is the bound.
    """
    q0 = k0 / ar
    a_start = at * np.sqrt(np.clip(1.0 - (v2 * q0) ** 2, 0.0, None))
    q1 = k1 / ar
    qa = 1.0 / at**2 + 4.0 * ds**2 * q1**2
    qb = 4.0 * ds * q1**2 * v2
    qc = (q1 * v2) ** 2 - 1.0
    disc = np.clip(qb * qb - 4.0 * qa * qc, 0.0, None)
    a_end = (-qb + np.sqrt(disc)) / (2.0 * qa)
    return np.clip(np.minimum(a_start, a_end), 0.0, None)


def _pass_ellipse(
    s: FloatArray, ceil2: FloatArray, kappa: FloatArray, at: FloatArray, ar: FloatArray
) -> FloatArray:
    """Forward pass under the friction ellipse, node by node, vectorised over the batch."""
    v2 = np.array(ceil2, copy=True)
    ds = np.diff(s, axis=-1)
    for i in range(s.shape[-1] - 1):
        a = _ellipse_step(v2[..., i], ds[..., i], kappa[..., i], kappa[..., i + 1], at, ar)
        v2[..., i + 1] = np.minimum(ceil2[..., i + 1], v2[..., i] + 2.0 * a * ds[..., i])
    return v2


def forward_backward(
    s: FloatArray,
    ceil2: FloatArray,
    kappa: FloatArray,
    a_t_max: ArrayLike,
    a_r_max: ArrayLike,
    friction_ellipse: ArrayLike,
) -> FloatArray:
    """Time-optimal v^2 at the nodes: every input ``(*B, M)`` or ``(*B,)`` -> ``(*B, M)``.

    ``ceil2`` already holds the rest conditions (0 at stops). ``friction_ellipse`` is a bool per
    batch row; rows with the ellipse take the node-by-node passes.
    """
    batch = s.shape[:-1]
    m = s.shape[-1]
    # Work on 2-D (rows, nodes) so that a single path and a batch take the same code.
    s2, c2, k2 = (np.broadcast_to(x, (*batch, m)).reshape(-1, m) for x in (s, ceil2, kappa))
    at, ar = (
        np.broadcast_to(np.asarray(x, dtype=float), batch).reshape(-1) for x in (a_t_max, a_r_max)
    )
    ell = np.broadcast_to(np.asarray(friction_ellipse, dtype=bool), batch).reshape(-1)
    length = s2[:, -1:]
    # Box limits: forward, then the backward pass is the forward pass on the reversed path.
    fwd = _forward_box(s2, c2, at)
    bwd = _forward_box((length - s2)[:, ::-1], fwd[:, ::-1], at)[:, ::-1]
    v2 = np.minimum(fwd, bwd)
    if np.any(ell):
        s_e, c_e, k_e, at_e, ar_e = s2[ell], c2[ell], k2[ell], at[ell], ar[ell]
        f = _pass_ellipse(s_e, c_e, k_e, at_e, ar_e)
        rev = (s_e[:, -1:] - s_e)[:, ::-1]
        b = _pass_ellipse(rev, f[:, ::-1], k_e[:, ::-1], at_e, ar_e)[:, ::-1]
        v2[ell] = b  # sequential: the backward pass ran on the forward result
    v2 = v2.reshape(*batch, m)
    return np.clip(v2, 0.0, None)


def _grid_profile_compiled(
    fast: Any,
    grid: PathGrid,
    v_max: ArrayLike,
    a_t_max: ArrayLike,
    a_r_max: ArrayLike,
    *,
    friction_ellipse: ArrayLike = False,
    yaw_rate_max: ArrayLike = np.inf,
    curvature_max: ArrayLike = np.inf,
) -> GridProfile | object:
    """:func:`grid_profile` by :func:`fleetplan.kernels.profile.profile_box`; the friction
    ellipse is numpy's alone."""
    if np.any(friction_ellipse):
        return kernels.FALLBACK
    batch, m = grid.s.shape[:-1], grid.s.shape[-1]
    rows = int(np.prod(batch))
    lim = [
        np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), batch).reshape(rows))
        for x in (v_max, a_t_max, a_r_max, yaw_rate_max)
    ]
    v, t, a = np.empty((rows, m)), np.empty((rows, m)), np.empty((rows, m - 1))
    fast.profile_box(
        np.ascontiguousarray(grid.s, dtype=float).reshape(rows, m),
        np.ascontiguousarray(grid.kappa, dtype=float).reshape(rows, m),
        np.ascontiguousarray(grid.stop),
        *lim,
        v,
        t,
        a,
    )
    curvature_ok = grid.kappa_max <= np.asarray(curvature_max, dtype=float)
    t = t.reshape(*batch, m)
    return GridProfile(
        grid.s, v.reshape(*batch, m), t, a.reshape(*batch, m - 1), t[..., -1], curvature_ok
    )


@kernels.dispatch(_grid_profile_compiled)
def grid_profile(
    grid: PathGrid,
    v_max: ArrayLike,
    a_t_max: ArrayLike,
    a_r_max: ArrayLike,
    *,
    friction_ellipse: ArrayLike = False,
    yaw_rate_max: ArrayLike = np.inf,
    curvature_max: ArrayLike = np.inf,
) -> GridProfile:
    """Minimum-time profiles for a batch of path grids (batch ``B``); limits broadcast to ``B``."""
    ceil2 = speed_ceiling_squared(grid.kappa, v_max, a_r_max, yaw_rate_max)
    ceil2 = np.where(grid.stop, 0.0, ceil2)
    v2 = forward_backward(grid.s, ceil2, grid.kappa, a_t_max, a_r_max, friction_ellipse)
    v = np.sqrt(v2)
    ds = np.diff(grid.s, axis=-1)
    vsum = v[..., :-1] + v[..., 1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        # Constant acceleration in the interval: its time is 2 ds / (v_i + v_{i+1}).
        dt = np.where(ds > 0, 2.0 * ds / vsum, 0.0)
        a = np.where(ds > 0, (v2[..., 1:] - v2[..., :-1]) / (2.0 * ds), 0.0)
    t = np.zeros_like(v)
    t[..., 1:] = np.cumsum(dt, axis=-1)
    curvature_ok = grid.kappa_max <= np.asarray(curvature_max, dtype=float)
    return GridProfile(grid.s, v, t, a, t[..., -1], curvature_ok)


@dataclass(frozen=True)
class TrajectorySample:
    """A profile sampled at times ``(K,)``; every field ``(K,)`` except ``points`` ``(K, 2)``.

    ``v`` is signed along the body heading (negative in reverse), ``a_t`` likewise, ``a_r`` the
    signed centripetal acceleration v^2 K.
    """

    t: FloatArray
    s: FloatArray
    points: FloatArray
    heading: FloatArray
    v: FloatArray
    a_t: FloatArray
    a_r: FloatArray


def hermite_parameter(
    s: FloatArray,
    s0: FloatArray,
    h: FloatArray,
    u0: FloatArray,
    u1: FloatArray,
    d0: FloatArray,
    d1: FloatArray,
) -> FloatArray:
    """The curve parameter u at arc lengths ``s`` inside grid intervals ``[s0, s0 + h]`` whose
    ends sit at ``u0``, ``u1`` with derivatives ``d0``, ``d1`` ``(..., 2)``: the cubic Hermite
    u(s) with du/ds = 1/|B'(u)| at both ends, clipped to [0, 1]. Shapes broadcast."""
    m0 = 1.0 / np.maximum(np.hypot(d0[..., 0], d0[..., 1]), 1e-300)
    m1 = 1.0 / np.maximum(np.hypot(d1[..., 0], d1[..., 1]), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(h > 0, np.clip((s - s0) / h, 0.0, 1.0), 0.0)
    x2, x3 = x * x, x * x * x
    u = (
        (2 * x3 - 3 * x2 + 1) * u0
        + (x3 - 2 * x2 + x) * h * m0
        + (-2 * x3 + 3 * x2) * u1
        + (x3 - x2) * h * m1
    )
    return np.clip(u, 0.0, 1.0)


@dataclass(frozen=True)
class VelocityProfile:
    """The minimum-time profile of one path; what :func:`time_optimal_profile` returns."""

    path: BezierPath
    grid: PathGrid
    v: FloatArray  # (M,) node speeds, m/s
    t: FloatArray  # (M,) node times, s
    a: FloatArray  # (M-1,) tangential acceleration per interval, m/s^2
    curvature_ok: bool
    #: A finer grid of the same path for mapping arc length to the curve parameter, when the
    #: timing grid is coarse (the planner's search grid): the cubic Hermite u(s) of
    #: :meth:`locate` is only accurate on short intervals.
    geometry: PathGrid | None = None

    @property
    def duration(self) -> float:
        """Time from rest at the start to rest at the goal (s)."""
        return float(self.t[-1])

    @property
    def length(self) -> float:
        return float(self.grid.s[-1])

    @property
    def feasible(self) -> bool:
        return bool(self.curvature_ok and np.isfinite(self.duration))

    def arc_length_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Exact s(t), v(t) >= 0, a_t(t) from the piecewise-quadratic profile; ``(K,)`` each.

        Before 0 the vehicle is at the start, after :attr:`duration` at the goal, both at rest.
        """
        t = np.asarray(t, dtype=float)
        idx = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        tau = np.clip(t - self.t[idx], 0.0, self.t[idx + 1] - self.t[idx])
        a = self.a[idx]
        s = self.grid.s[idx] + self.v[idx] * tau + 0.5 * a * tau**2
        v = self.v[idx] + a * tau
        moving = (t > 0.0) & (t < self.duration)
        s = np.where(t >= self.duration, self.length, np.where(t <= 0.0, 0.0, s))
        return s, np.where(moving, np.clip(v, 0.0, None), 0.0), np.where(moving, a, 0.0)

    def locate(self, s: ArrayLike) -> tuple[NDArray[np.intp], FloatArray]:
        """Piece index and curve parameter u at arc lengths ``s`` ``(K,)``.

        Within a grid interval u(s) is the cubic Hermite interpolant with du/ds = 1/|B'(u)| at
        both ends, so the sampled speed is continuous across nodes (a linear u(s) would put a
        small speed jump, hence an acceleration spike, at every node).
        """
        s = np.asarray(s, dtype=float)
        geo = self.grid if self.geometry is None else self.geometry
        gs = geo.s
        idx = np.clip(np.searchsorted(gs, s, side="right") - 1, 0, gs.size - 2)
        piece = geo.piece[idx]
        u0, u1 = geo.u0[idx], geo.u1[idx]
        h = gs[idx + 1] - gs[idx]
        _, d0, _ = self.path.evaluate(piece, u0)
        _, d1, _ = self.path.evaluate(piece, u1)
        return piece, hermite_parameter(s, gs[idx], h, u0, u1, d0, d1)

    def sample(self, t: ArrayLike, *, delay: float = 0.0, scale: float = 1.0) -> TrajectorySample:
        """The trajectory at times ``t`` ``(K,)``.

        ``delay`` (s) holds the vehicle at its start first; ``scale`` in (0, 1] drives the same
        profile uniformly slower, s'(t) = s(scale t): speeds scale by ``scale`` and
        accelerations by ``scale^2``, so no limit can break.
        """
        t = np.asarray(t, dtype=float)
        local = scale * (t - delay)
        s, v, a = self.arc_length_at(local)
        v = v * scale
        a = a * scale**2
        piece, u = self.locate(s)
        p, d1, d2 = self.path.evaluate(piece, u)
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        sp2 = np.einsum("kd,kd->k", d1, d1)
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = np.where(sp2 > 1e-24, cross / sp2**1.5, 0.0)
        direction = np.asarray(self.path.directions, dtype=float)[piece]
        heading = np.arctan2(d1[:, 1], d1[:, 0]) + np.where(direction < 0, np.pi, 0.0)
        heading = np.mod(heading + np.pi, 2.0 * np.pi) - np.pi
        return TrajectorySample(t, s, p, heading, direction * v, direction * a, v * v * kappa)


def time_optimal_profile(
    path: BezierPath | CubicBezier,
    limits: LimitsLike,
    *,
    ds: float = DEFAULT_DS,
    nodes_per_piece: int | None = None,
) -> VelocityProfile:
    """The minimum-time velocity profile along ``path`` under ``limits``, at rest at both ends.

    ``path``: a single :class:`CubicBezier` (control points ``(4, 2)``) or a :class:`BezierPath`.
    The grid has ``nodes_per_piece`` nodes per piece, or by default as many as give a spacing of
    about ``ds`` metres (at least 64). A path tighter than ``limits.curvature_max`` gives a profile
    with ``feasible == False``.
    """
    if isinstance(path, CubicBezier):
        if path.control_points.shape != (4, 2):
            raise ValueError("path: time_optimal_profile takes one curve, control points (4, 2)")
        path = BezierPath.single(path)
    if nodes_per_piece is None:
        nodes_per_piece = fine_nodes_per_piece(path, limits, ds)
    grid = path.grid(nodes_per_piece, yaw=limits.yaw_rate_max is not None)
    return profile_on_grid(path, grid, limits)


def profile_on_grid(
    path: BezierPath, grid: PathGrid, limits: LimitsLike, geometry: PathGrid | None = None
) -> VelocityProfile:
    """The minimum-time profile of ``path`` on its ``grid`` (batch shape ``()``) under ``limits``.

    ``geometry`` (a finer grid of the same path, see :attr:`VelocityProfile.geometry`) maps arc
    length onto the curve and decides curvature_max, when given.
    """
    yaw = np.inf if limits.yaw_rate_max is None else limits.yaw_rate_max
    kmax = np.inf if limits.curvature_max is None else limits.curvature_max
    prof = grid_profile(
        grid,
        limits.v_max,
        limits.a_t_max,
        limits.a_r_max,
        friction_ellipse=bool(limits.friction_ellipse),
        yaw_rate_max=yaw,
        curvature_max=kmax,
    )
    geo = grid if geometry is None else geometry
    curvature_ok = bool(geo.kappa_max <= kmax)
    return VelocityProfile(path, grid, prof.v, prof.t, prof.a, curvature_ok, geometry=geometry)


def fine_nodes_per_piece(path: BezierPath, limits: LimitsLike, ds: float = DEFAULT_DS) -> int:
    """Nodes per piece for a spacing of about ``ds`` (m) on the longest piece (at least 65)."""
    # The grid must resolve the shortest acceleration phase, v_max^2 / (2 a_t_max), too:
    # with tiny limits that is shorter than the default spacing.
    ds = min(ds, limits.v_max**2 / (2.0 * limits.a_t_max) / 20.0)
    per_piece = CubicBezier(path.segments).arc_length(64)
    return int(np.clip(np.ceil(per_piece.max() / ds), 64, 20000)) + 1


def sample_grid_points(
    profile: GridProfile,
    points: FloatArray,
    times: FloatArray,
    delay: ArrayLike = 0.0,
    scale: ArrayLike = 1.0,
) -> FloatArray:
    """Positions ``(R, K, 2)`` of a batch of profiled paths at common ``times``, for the search.

    See :func:`sample_grid_track`, which also bounds the distance to the true curve.
    """
    return sample_grid_track(profile, points, None, times, delay, scale)[0]


def _local_times(
    profile: GridProfile, times: FloatArray, delay: ArrayLike, scale: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Each row's own profile time at the common ``times`` ``(K,)``, ``(R, K)``, and its node
    times ``(R, M)`` with an infinite duration's made finite (such a row stays at its start)."""
    r = profile.s.shape[0]
    delay = np.broadcast_to(np.asarray(delay, dtype=float), (r,))
    scale = np.broadcast_to(np.asarray(scale, dtype=float), (r,))
    local = scale[:, None] * (np.asarray(times, dtype=float)[None, :] - delay[:, None])
    return local, np.where(np.isfinite(profile.t), profile.t, 1e12)


def _sample_grid_track_compiled(
    fast: Any,
    profile: GridProfile,
    points: FloatArray,
    sagitta: FloatArray | None,
    times: FloatArray,
    delay: ArrayLike = 0.0,
    scale: ArrayLike = 1.0,
) -> tuple[FloatArray, FloatArray | None]:
    """:func:`sample_grid_track` by :func:`fleetplan.kernels.profile.sample_track`."""
    r, m = profile.s.shape
    local, node_t = _local_times(profile, times, delay, scale)
    pos = np.empty((r, local.shape[1], 2))
    dev = np.empty(local.shape)
    sag = np.zeros((r, m - 1)) if sagitta is None else np.asarray(sagitta, dtype=float)
    fast.sample_track(
        node_t,
        *(np.ascontiguousarray(x, dtype=float) for x in (profile.s, profile.v, profile.a)),
        np.ascontiguousarray(points, dtype=float),
        np.ascontiguousarray(sag.reshape(r, m - 1)),
        local,
        pos,
        dev,
    )
    return pos, (None if sagitta is None else dev)


@kernels.dispatch(_sample_grid_track_compiled)
def sample_grid_track(
    profile: GridProfile,
    points: FloatArray,
    sagitta: FloatArray | None,
    times: FloatArray,
    delay: ArrayLike = 0.0,
    scale: ArrayLike = 1.0,
) -> tuple[FloatArray, FloatArray | None]:
    """Positions of a batch of profiled paths at common ``times``, and how far off they may be.

    ``profile`` with batch ``(R,)`` and M nodes, ``points`` ``(R, M, 2)`` the node positions,
    ``sagitta`` ``(R, M-1)`` each interval's chord deviation bound (``PathGrid.sagitta``) or
    None, ``times`` ``(K,)``, ``delay`` and ``scale`` ``(R,)``. Returns positions ``(R, K, 2)``
    and, with ``sagitta``, a bound ``(R, K)`` on the distance of each from the true position on
    the curve (4 f (1 - f) x the interval's sagitta at the fraction f along it; 0 at the nodes).
    Arc length follows the exact piecewise-quadratic s(t); the position between two nodes is
    interpolated along the chord. Infinite-duration rows stay at their start.
    """
    r, m = profile.s.shape
    local, node_t = _local_times(profile, times, delay, scale)
    # One searchsorted for all rows: shift row r by r * span so the rows stay sorted end to end.
    span = float(node_t[:, -1].max(initial=0.0) + np.abs(local).max(initial=0.0) + 1.0)
    offset = span * np.arange(r)[:, None]
    flat = np.searchsorted((node_t + offset).ravel(), (local + offset).ravel(), side="right")
    # Flat indices of each sample's interval: its start node in the (R, M) arrays and the same
    # interval in the (R, M-1) ones. One flat gather per field is twice as fast as 2-D indexing.
    base = m * np.arange(r)[:, None]
    fi = np.clip(flat.reshape(local.shape) - 1 - base, 0, m - 2) + base  # (R, K)
    fa = fi - np.arange(r)[:, None]
    t_flat = node_t.ravel()
    t0 = t_flat.take(fi)
    tau = np.clip(local - t0, 0.0, None)
    np.minimum(tau, t_flat.take(fi + 1) - t0, out=tau)
    s_flat = profile.s.ravel()
    s0 = s_flat.take(fi)
    ds_int = s_flat.take(fi + 1) - s0
    step = profile.v.ravel().take(fi) * tau + 0.5 * profile.a.ravel().take(fa) * tau**2
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(ds_int > 0, np.clip(step / ds_int, 0.0, 1.0), 0.0)
    frac = np.where(local <= 0.0, 0.0, frac)
    pts = np.asarray(points).reshape(-1, 2)
    p0 = pts.take(fi, axis=0)
    pos = p0 + frac[..., None] * (pts.take(fi + 1, axis=0) - p0)
    if sagitta is None:
        return pos, None
    with np.errstate(invalid="ignore"):  # 0 x inf at a piece that stops (rejected elsewhere)
        return pos, 4.0 * frac * (1.0 - frac) * np.asarray(sagitta).reshape(-1).take(fa)
