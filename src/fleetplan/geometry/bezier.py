"""Cubic Bezier paths (paper eqs. 5-15), batched.

Conventions: control points have shape ``(..., 4, 2)``; the curve parameter ``u`` in [0, 1] has
shape ``(N,)``; evaluated points have shape ``(..., N, 2)`` (samples first, then x/y). Every
function works on whole batches (particles x vehicles x pieces) in one numpy call.

A path is a chain of cubic pieces joined with a continuous heading (G1) at via-points; each piece
is driven forward (+1) or in reverse (-1). :func:`discretise` turns a batch of such chains into the
arc-length grid that the velocity profile (:mod:`fleetplan.motion.profile`) integrates over.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fleetplan import kernels

FloatArray = NDArray[np.float64]

# Power-basis matrix of eqs. (10)-(13): [a0 a1 a2 a3]^T = M @ [X0 X1 X2 X3]^T.
_POWER = np.array(
    [[1.0, 0.0, 0.0, 0.0], [-3.0, 3.0, 0.0, 0.0], [3.0, -6.0, 3.0, 0.0], [-1.0, 3.0, -3.0, 1.0]]
)

# 3-point Gauss-Legendre rule on [0, 1]: exact for polynomials of degree 5, so the arc length of
# each grid interval has an error of O(h^6).
_GL_X = 0.5 + 0.5 * np.array([-np.sqrt(3.0 / 5.0), 0.0, np.sqrt(3.0 / 5.0)])
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


def power_coefficients(control_points: ArrayLike) -> FloatArray:
    """Coefficients (a_k, b_k) of eqs. (8)-(13). ``(..., 4, 2)`` -> ``(..., 4, 2)``, row k = u^k."""
    cp = np.asarray(control_points, dtype=float)
    return _POWER @ cp


def bezier_derivatives(control_points: ArrayLike, u: ArrayLike) -> tuple[FloatArray, ...]:
    """Point, first and second derivative with respect to u (eqs. 8-9, 14-15).

    ``control_points`` ``(..., 4, 2)``, ``u`` ``(N,)`` -> three arrays of shape ``(..., N, 2)``.
    """
    c = power_coefficients(control_points)
    u = np.asarray(u, dtype=float)
    one = np.ones_like(u)
    zero = np.zeros_like(u)
    basis0 = np.stack([one, u, u * u, u * u * u], axis=-1)  # (N, 4)
    basis1 = np.stack([zero, one, 2.0 * u, 3.0 * u * u], axis=-1)
    basis2 = np.stack([zero, zero, 2.0 * one, 6.0 * u], axis=-1)
    # (N, 4) @ (..., 4, 2) -> (..., N, 2): matmul broadcasts over the batch (far faster than einsum)
    return basis0 @ c, basis1 @ c, basis2 @ c


def signed_curvature(first: ArrayLike, second: ArrayLike) -> FloatArray:
    """Signed curvature of eq. (21), K = (x'y'' - y'x'') / (x'^2 + y'^2)^(3/2).

    ``first``, ``second``: ``(..., N, 2)`` derivatives -> ``(..., N)`` in 1/m, positive for a
    left turn. A vanishing first derivative (a cusp of the parametrisation) gives an infinite
    curvature.
    """
    d1 = np.asarray(first, dtype=float)
    d2 = np.asarray(second, dtype=float)
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    speed2 = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = cross / speed2**1.5
    return np.where(speed2 > 1e-24, kappa, np.inf)


def control_points_from_poses(
    start: ArrayLike, goal: ArrayLike, d1: ArrayLike, d2: ArrayLike
) -> FloatArray:
    """Control points of eqs. (6)-(7): X1 = X0 + d1 (cos th0, sin th0),
    X2 = X3 - d2 (cos thf, sin thf).

    ``start``, ``goal``: poses ``(..., 3)`` as (x m, y m, heading rad); ``d1``, ``d2``: ``(...)``
    in m. Returns ``(..., 4, 2)``; all inputs broadcast.
    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    d1 = np.asarray(d1, dtype=float)[..., None]
    d2 = np.asarray(d2, dtype=float)[..., None]
    p0 = start[..., :2]
    p3 = goal[..., :2]
    h0 = np.stack([np.cos(start[..., 2]), np.sin(start[..., 2])], axis=-1)
    h3 = np.stack([np.cos(goal[..., 2]), np.sin(goal[..., 2])], axis=-1)
    p1 = p0 + d1 * h0
    p2 = p3 - d2 * h3
    p0, p1, p2, p3 = np.broadcast_arrays(p0, p1, p2, p3)
    return np.stack([p0, p1, p2, p3], axis=-2)


@dataclass(frozen=True)
class CubicBezier:
    """A batch of cubic Bezier curves; ``control_points`` has shape ``(..., 4, 2)``."""

    control_points: FloatArray

    def __post_init__(self) -> None:
        cp = np.asarray(self.control_points, dtype=float)
        if cp.shape[-2:] != (4, 2):
            raise ValueError(f"control_points: expected shape (..., 4, 2), got {cp.shape}")
        if not np.all(np.isfinite(cp)):
            raise ValueError("control_points: must be finite")
        object.__setattr__(self, "control_points", cp)

    @classmethod
    def from_poses(
        cls, start: ArrayLike, goal: ArrayLike, d1: ArrayLike, d2: ArrayLike
    ) -> CubicBezier:
        """The curve of eqs. (5)-(7) from a start pose to a goal pose (x, y, heading)."""
        return cls(control_points_from_poses(start, goal, d1, d2))

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.control_points.shape[:-2]

    def point(self, u: ArrayLike) -> FloatArray:
        """``(N,)`` -> ``(..., N, 2)``."""
        return bezier_derivatives(self.control_points, np.atleast_1d(u))[0]

    def derivative(self, u: ArrayLike, order: int = 1) -> FloatArray:
        """d^k/du^k of the curve for k = 0, 1, 2, 3: ``(N,)`` -> ``(..., N, 2)``."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if order in (0, 1, 2):
            return bezier_derivatives(self.control_points, u)[order]
        if order == 3:
            a3 = power_coefficients(self.control_points)[..., 3, :]
            return np.broadcast_to(6.0 * a3[..., None, :], (*self.batch_shape, u.size, 2)).copy()
        if order > 3:
            return np.zeros((*self.batch_shape, u.size, 2))
        raise ValueError(f"order: must be >= 0, got {order}")

    def heading(self, u: ArrayLike) -> FloatArray:
        """Tangent direction atan2(y', x') in rad: ``(N,)`` -> ``(..., N)``."""
        d = self.derivative(u, 1)
        return np.arctan2(d[..., 1], d[..., 0])

    def curvature(self, u: ArrayLike) -> FloatArray:
        """Signed curvature (eq. 21) in 1/m: ``(N,)`` -> ``(..., N)``."""
        _, d1, d2 = bezier_derivatives(self.control_points, np.atleast_1d(u))
        return signed_curvature(d1, d2)

    def arc_length(self, intervals: int = 64) -> FloatArray:
        """Length in m, composite 3-point Gauss-Legendre over ``intervals`` pieces: ``(...)``."""
        edges = np.linspace(0.0, 1.0, intervals + 1)
        return _interval_lengths(self.control_points, edges).sum(axis=-1)


def _interval_lengths(control_points: FloatArray, edges: FloatArray) -> FloatArray:
    """Arc length of each interval [edges[i], edges[i+1]]: ``(..., 4, 2)`` -> ``(..., n-1)``."""
    h = np.diff(edges)
    u = edges[:-1, None] + h[:, None] * _GL_X[None, :]  # (n-1, 3)
    _, d1, _ = bezier_derivatives(control_points, u.ravel())
    speed = np.hypot(d1[..., 0], d1[..., 1]).reshape(*d1.shape[:-2], *u.shape)
    return (speed * _GL_W).sum(axis=-1) * h


@dataclass(frozen=True)
class PathGrid:
    """A batch of paths discretised for the velocity profile; batch shape ``B``, M nodes.

    ``s`` ``(*B, M)`` arc length from the start (m), non-decreasing; ``points`` ``(*B, M, 2)``;
    ``kappa`` ``(*B, M)`` the curvature a speed limit at each node must use: its own |K|, raised
    where a neighbouring interval needs it (see :func:`discretise`; at a join, both pieces);
    ``stop`` ``(M,)`` True at nodes where the vehicle must be at rest (both ends and every cusp
    where the driving direction flips); ``piece`` ``(M-1,)`` and ``u0``, ``u1`` ``(M-1,)``: each
    grid interval's piece index and parameter range, to map arc length back onto the curve.
    ``kappa_max`` ``(*B,)`` is the largest |curvature| seen at any node or midpoint;
    ``regularity`` ``(*B,)`` the smallest |B'(u)| over the nodes of every piece divided by that
    piece's control-polygon length (a near-cusp of a piece has a regularity near 0);
    ``sagitta`` ``(*B, M-1)`` per interval a bound on how far the curve strays from its chord
    (m): an interval of arc length h whose curvature stays below K deviates from its chord by at
    most K h^2 / 8 (a circular arc's sagitta, to leading order), and the point at a fraction f of
    the arc length from the point at the same fraction of the chord by 4 f (1 - f) times that,
    plus a term of order K^2 h^3 covered by a factor 1.1. At the nodes the two coincide.
    """

    #: Fields that describe the grid itself, the same for every batch row.
    SHARED_FIELDS: ClassVar[tuple[str, ...]] = ("stop", "piece", "u0", "u1")

    s: FloatArray
    points: FloatArray
    kappa: FloatArray
    kappa_max: FloatArray
    stop: NDArray[np.bool_]
    piece: NDArray[np.intp]
    u0: FloatArray
    u1: FloatArray
    regularity: FloatArray
    sagitta: FloatArray

    @property
    def length(self) -> FloatArray:
        """Total arc length, ``(*B,)``."""
        return self.s[..., -1]


def _lastmin(a: FloatArray) -> FloatArray:
    """Minimum over a short last axis (a reduction over 3 is slow in numpy; spelled out)."""
    if a.shape[-1] == 3:
        return np.minimum(np.minimum(a[..., 0], a[..., 1]), a[..., 2])
    return a.min(axis=-1)


def peak_curvature(k_node: FloatArray, x_in: FloatArray, k_in: FloatArray) -> FloatArray:
    """Estimate of each interval's largest |K| from its samples, ``(..., n-1)``.

    ``k_node`` ``(..., n)`` |K| at the nodes, ``k_in`` ``(..., n-1, S)`` at the sorted interior
    parameter fractions ``x_in`` ``(S,)`` of every interval. A curvature peak between two
    samples is higher than both: where a sample is a local maximum of its two neighbours, the
    parabola through the three gives the peak (its vertex); the estimate is the largest of that
    and the samples themselves.
    """
    x = np.concatenate([[0.0], x_in, [1.0]])
    # The samples as a list of (..., n-1) arrays: no copy into one array (this runs per swarm
    # evaluation).
    y = [k_node[..., :-1], *(k_in[..., j] for j in range(x_in.size)), k_node[..., 1:]]
    best = y[0]
    for yj in y[1:]:
        best = np.maximum(best, yj)
    # A sample at a stationary point of the curve has |K| = inf: its parabola is NaN, and
    # ``curv < 0`` is False for NaN, so the mask drops it (``best`` already holds the inf).
    with np.errstate(invalid="ignore"):
        for j in range(1, x.size - 1):
            xa, xb, xc = x[j - 1], x[j], x[j + 1]
            ya, yb, yc = y[j - 1], y[j], y[j + 1]
            # Newton form through the three points; about xb: y = yb + slope t + curv t^2.
            s1 = (yb - ya) * (1.0 / (xb - xa))
            s2 = (yc - yb) * (1.0 / (xc - xb))
            curv = (s2 - s1) * (1.0 / (xc - xa))
            slope = s1 + curv * (xb - xa)
            # Only a local maximum with a concave parabola has a vertex above yb; elsewhere the
            # guarded denominator makes the term vanish or the mask drops it.
            top = yb - slope * slope / (4.0 * np.minimum(curv, -1e-200))
            local = (yb >= ya) & (yb >= yc) & (curv < 0)
            best = np.where(local, np.maximum(best, top), best)
    return best


def interval_demands(
    k_node: FloatArray,
    x_in: FloatArray,
    k_in: FloatArray,
    sp_node: FloatArray,
    sp_in: FloatArray,
    k_peak: FloatArray,
    yaw: bool,
) -> tuple[FloatArray, FloatArray]:
    """Curvature each interval needs its two nodes to carry so its limits hold inside it.

    ``k_node`` ``(..., n)`` and ``k_in`` ``(..., n-1, S)``: |K| at the nodes and at each
    interval's interior samples (sorted parameter fractions ``x_in`` ``(S,)``); ``sp_node``,
    ``sp_in`` likewise |B'(u)|; ``k_peak`` ``(..., n-1)`` each interval's
    :func:`peak_curvature`; ``yaw``: also keep a yaw-rate limit. Returns the demands on each
    interval's start and end node, ``(..., n-1)`` each.

    Within an interval v^2 is linear in arc length (constant tangential acceleration), and
    eq. (22) asks v^2 <= a_r_max R with R = 1/|K| the radius; the yaw-rate limit asks
    v^2 <= yaw^2 R^2. If the node ceilings, linearly interpolated to each sample's arc-length
    fraction lam, stay below R(lam) (and R(lam)^2), every limit holds at the samples. The tighter
    end keeps its own radius and the other end's radius is lowered just enough; when the
    interval's peak (:func:`peak_curvature`) is tighter than both ends, both ends take it.
    This costs second-order time only, where taking the largest |K| around every node for both
    ends would cost first-order time on curvature-limited stretches.
    """
    # Arc-length fractions of the interior samples (trapezoid rule on |B'|), (..., n-1, S).
    x = np.concatenate([[0.0], x_in, [1.0]])
    sp = [sp_node[..., :-1], *(sp_in[..., j] for j in range(x_in.size)), sp_node[..., 1:]]
    cum = [np.zeros_like(sp[0])]
    for j in range(1, x.size):
        cum.append(cum[-1] + (sp[j] + sp[j - 1]) * (x[j] - x[j - 1]))
    # A zero-length interval (total 0) gets lam = 0, clipped: its demands do not matter.
    total = np.maximum(cum[-1], 1e-300)[..., None]
    lam = np.minimum(np.maximum(np.stack(cum[1:-1], axis=-1) / total, 1e-9), 1.0 - 1e-9)
    inv0 = 1.0 / (1.0 - lam)
    inv1 = 1.0 / lam
    rad0 = 1.0 / np.maximum(k_node[..., :-1], 1e-12)
    rad1 = 1.0 / np.maximum(k_node[..., 1:], 1e-12)
    rad_in = 1.0 / np.maximum(k_in, 1e-12)
    rad_peak = 1.0 / np.maximum(k_peak, 1e-12)
    best0 = best1 = None
    for power in (1, 2) if yaw else (1,):  # radial acceleration (R), yaw rate (R^2)
        r0, r1, r_in = (rad0, rad1, rad_in) if power == 1 else (rad0**2, rad1**2, rad_in**2)
        peak = np.minimum(_lastmin(r_in), rad_peak**power)
        lift1 = _lastmin((r_in - (1.0 - lam) * r0[..., None]) * inv1)
        lift0 = _lastmin((r_in - lam * r1[..., None]) * inv0)
        left_tight = r0 <= r1
        e0 = np.where(left_tight, r0, np.minimum(r0, lift0))
        e1 = np.where(left_tight, np.minimum(r1, lift1), r1)
        inner = peak < np.minimum(r0, r1)
        e0 = np.maximum(np.where(inner, peak, e0), 1e-300)
        e1 = np.maximum(np.where(inner, peak, e1), 1e-300)
        # Back to curvature, K = 1 / R.
        d0, d1 = (1.0 / e0, 1.0 / e1) if power == 1 else (1.0 / np.sqrt(e0), 1.0 / np.sqrt(e1))
        best0 = d0 if best0 is None else np.maximum(best0, d0)
        best1 = d1 if best1 is None else np.maximum(best1, d1)
    assert best0 is not None and best1 is not None
    return best0, best1


def _grid_parameters(
    nodes_per_piece: int, extra_samples: int
) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
    """Node parameters ``u_nodes`` ``(n,)`` of every piece, the interior sample fractions
    ``x_in`` ``(S,)`` of every interval (unsorted) and the ``order`` ``(S,)`` that sorts them.

    The interior samples are the 3 Gauss-Legendre points (the middle one is the midpoint; also
    the quadrature of the arc length) and ``extra_samples`` more, evenly spaced.
    """
    n = int(nodes_per_piece)
    if n < 2:
        raise ValueError("nodes_per_piece: must be >= 2")
    u_nodes = np.linspace(0.0, 1.0, n)
    x_extra = np.linspace(0.0, 1.0, int(extra_samples) + 2)[1:-1]
    x_extra = x_extra[np.min(np.abs(x_extra[:, None] - _GL_X[None, :]), axis=1) > 1e-6]
    x_in = np.concatenate([_GL_X, x_extra])
    return u_nodes, x_in, np.argsort(x_in, kind="stable")


def _directions(n_pieces: int, directions: ArrayLike | None) -> FloatArray:
    """``directions`` ``(P,)`` as floats, all +1 when None."""
    return np.ones(n_pieces) if directions is None else np.asarray(directions, dtype=float)


@dataclass(frozen=True)
class _PieceSamples:
    """Every piece sampled at its nodes and interior points; batch ``(*B, P)``.

    ``points`` ``(*B, P, n, 2)``; ``k_node``, ``sp_node`` ``(*B, P, n)`` |K| and |B'(u)| at the
    nodes; ``k_in``, ``sp_in`` ``(*B, P, n-1, S)`` at the sorted interior fractions ``x_in``
    ``(S,)``; ``d1_node`` ``(*B, P, n, 2)``; ``ds`` ``(*B, P, n-1)`` each interval's arc length.
    """

    points: FloatArray
    k_node: FloatArray
    sp_node: FloatArray
    d1_node: FloatArray
    x_in: FloatArray
    k_in: FloatArray
    sp_in: FloatArray
    ds: FloatArray


def _sample_pieces(
    cp: FloatArray, u_nodes: FloatArray, x_in: FloatArray, order: NDArray[np.intp]
) -> _PieceSamples:
    """Control points ``(*B, P, 4, 2)`` at the nodes and all interior samples, in one call."""
    n, n_in = u_nodes.size, x_in.size
    h = np.diff(u_nodes)
    u_in = (u_nodes[:-1, None] + h[:, None] * x_in[None, :]).ravel()
    u_all = np.concatenate([u_nodes, u_in])
    p_all, d1_all, d2_all = bezier_derivatives(cp, u_all)  # (*B, P, n + S(n-1), 2)
    kap = np.abs(signed_curvature(d1_all, d2_all))
    k_in = kap[..., n:].reshape(*kap.shape[:-1], n - 1, n_in)
    g = d1_all[..., n:, :]
    sp_in = np.hypot(g[..., 0], g[..., 1]).reshape(*g.shape[:-2], n - 1, n_in)
    # (A sum over a last axis of 3 is slow in numpy; spelled out.)
    ds = (sp_in[..., 0] * _GL_W[0] + sp_in[..., 1] * _GL_W[1] + sp_in[..., 2] * _GL_W[2]) * h
    if n_in > 3:
        x_in, k_in, sp_in = x_in[order], k_in[..., order], sp_in[..., order]
    d1_node = d1_all[..., :n, :]
    sp_node = np.hypot(d1_node[..., 0], d1_node[..., 1])
    return _PieceSamples(p_all[..., :n, :], kap[..., :n], sp_node, d1_node, x_in, k_in, sp_in, ds)


def _chain_rows(
    k_cons: FloatArray, samples: _PieceSamples
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The pieces ``(*B, P, n)`` of a chain as one row of M = P (n - 1) + 1 nodes: ``kappa``,
    ``s`` ``(*B, M)`` and ``points`` ``(*B, M, 2)``."""
    batch, n_pieces, n = k_cons.shape[:-2], k_cons.shape[-2], k_cons.shape[-1]
    m = n_pieces * (n - 1) + 1
    pts = samples.points
    kappa = np.empty((*batch, m))
    points = np.empty((*batch, m, 2))
    kappa[..., :-1] = k_cons[..., :-1].reshape(*batch, n_pieces * (n - 1))
    points[..., :-1, :] = pts[..., :-1, :].reshape(*batch, n_pieces * (n - 1), 2)
    kappa[..., -1] = k_cons[..., -1, -1]
    points[..., -1, :] = pts[..., -1, -1, :]
    joins = np.arange(1, n_pieces) * (n - 1)
    # At a via-point the curvature may jump (only G1 continuity): the join node takes both sides.
    kappa[..., joins] = np.maximum(k_cons[..., 1:, 0], k_cons[..., :-1, -1])
    s = np.zeros((*batch, m))
    s[..., 1:] = np.cumsum(samples.ds.reshape(*batch, n_pieces * (n - 1)), axis=-1)
    return kappa, s, points


def _regularity(cp: FloatArray, samples: _PieceSamples) -> FloatArray:
    """:attr:`PathGrid.regularity` ``(*B,)`` of control points ``(*B, P, 4, 2)``."""
    legs = np.linalg.norm(np.diff(cp, axis=-2), axis=-1).sum(axis=-1)  # (*B, P)
    speed_nodes = samples.sp_node.min(axis=-1)  # (*B, P)
    regularity = speed_nodes / np.maximum(legs, 1e-12)  # (*B, P)
    # A cusp between two nodes: neighbouring tangents point apart (the direction of travel
    # reverses inside the interval), which the node speeds alone can miss.
    d1 = samples.d1_node
    dots = (d1[..., :-1, :] * d1[..., 1:, :]).sum(axis=-1)
    return np.where((dots < 0).any(axis=-1), 0.0, regularity).min(axis=-1)


def _discretise_compiled(
    fast: Any,
    control_points: ArrayLike,
    nodes_per_piece: int,
    directions: ArrayLike | None = None,
    *,
    conservative: bool = True,
    yaw: bool = True,
    extra_samples: int = 0,
) -> PathGrid:
    """:func:`discretise` by the compiled kernel
    (:func:`fleetplan.kernels.bezier.discretise_pieces`)."""
    cp = np.asarray(control_points, dtype=float)
    u_nodes, x_in, order = _grid_parameters(nodes_per_piece, extra_samples)
    dirs = _directions(cp.shape[-3], directions)
    batch, n_pieces, n = cp.shape[:-3], cp.shape[-3], u_nodes.size
    rows = int(np.prod(batch))
    m = n_pieces * (n - 1) + 1
    kappa, s = np.empty((rows, m)), np.empty((rows, m))
    points, sag = np.empty((rows, m, 2)), np.empty((rows, m - 1))
    kappa_max, regularity = np.empty(rows), np.empty(rows)
    fast.discretise_pieces(
        np.ascontiguousarray(cp.reshape(rows, n_pieces, 4, 2)),
        u_nodes,
        np.ascontiguousarray(x_in[order]),
        np.argsort(order)[:3],  # where the Gauss-Legendre points went in the sorted samples
        _GL_W,
        bool(conservative),
        bool(yaw),
        kappa,
        points,
        s,
        sag,
        kappa_max,
        regularity,
    )
    stop, piece, u0, u1 = _grid_layout(u_nodes, dirs)
    return PathGrid(
        s.reshape(*batch, m),
        points.reshape(*batch, m, 2),
        kappa.reshape(*batch, m),
        kappa_max.reshape(batch),
        stop,
        piece,
        u0,
        u1,
        regularity.reshape(batch),
        sag.reshape(*batch, m - 1),
    )


@kernels.dispatch(_discretise_compiled)
def discretise(
    control_points: ArrayLike,
    nodes_per_piece: int,
    directions: ArrayLike | None = None,
    *,
    conservative: bool = True,
    yaw: bool = True,
    extra_samples: int = 0,
) -> PathGrid:
    """Arc-length grid of a batch of piecewise-cubic paths.

    ``control_points`` ``(*B, P, 4, 2)`` (P pieces, joined end to start); ``nodes_per_piece``
    grid nodes per piece including both ends (the join node is shared); ``directions`` ``(P,)`` of
    +1/-1 (default all +1). Returns a :class:`PathGrid` with M = P (n - 1) + 1 nodes.

    ``conservative`` raises each node's curvature where a neighbouring interval needs it, so
    that speed limits set at the nodes also hold at the sampled points between them (see
    :func:`interval_demands`); ``yaw=False`` says no yaw-rate limit applies (that part of the rule
    is skipped); ``extra_samples`` adds evenly spaced curvature samples inside every interval
    to the rule's three (the arc lengths do not change, so neither does any timing the samples
    find nothing to add to). Without ``conservative`` the node curvature is used as is (the
    duration converges as fast, but the profile may exceed the radial limit between nodes).
    """
    cp = np.asarray(control_points, dtype=float)
    u_nodes, x_in, order = _grid_parameters(nodes_per_piece, extra_samples)
    dirs = _directions(cp.shape[-3], directions)
    sm = _sample_pieces(cp, u_nodes, x_in, order)
    # The largest |K| of each interval as sampled (with the peak estimate), (*B, P, n-1).
    k_int = peak_curvature(sm.k_node, sm.x_in, sm.k_in)
    k_cons = sm.k_node.copy()
    if conservative:
        left, right = interval_demands(
            sm.k_node, sm.x_in, sm.k_in, sm.sp_node, sm.sp_in, k_int, yaw
        )
        k_cons[..., :-1] = np.maximum(k_cons[..., :-1], left)
        k_cons[..., 1:] = np.maximum(k_cons[..., 1:], right)
    kappa, s, points = _chain_rows(k_cons, sm)
    stop, piece, u0, u1 = _grid_layout(u_nodes, dirs)
    sag = 1.1 * k_int * sm.ds * sm.ds / 8.0  # (*B, P, n-1)
    sag_flat = sag.reshape(*s.shape[:-1], s.shape[-1] - 1)
    kappa_max = k_int.max(axis=(-1, -2))
    return PathGrid(s, points, kappa, kappa_max, stop, piece, u0, u1, _regularity(cp, sm), sag_flat)


def _grid_layout(
    u_nodes: FloatArray, dirs: FloatArray
) -> tuple[NDArray[np.bool_], NDArray[np.intp], FloatArray, FloatArray]:
    """The batch-independent fields of a grid: ``stop`` ``(M,)``, ``piece``, ``u0``, ``u1``
    ``(M-1,)`` for pieces of ``u_nodes`` ``(n,)`` each, driven in directions ``dirs`` ``(P,)``."""
    n, n_pieces = u_nodes.size, dirs.size
    m = n_pieces * (n - 1) + 1
    stop = np.zeros(m, dtype=bool)
    stop[0] = stop[-1] = True
    flips = np.flatnonzero(dirs[1:] != dirs[:-1])
    stop[(flips + 1) * (n - 1)] = True
    piece = np.repeat(np.arange(n_pieces), n - 1)
    return stop, piece, np.tile(u_nodes[:-1], n_pieces), np.tile(u_nodes[1:], n_pieces)


@dataclass(frozen=True)
class BezierPath:
    """One vehicle's path: cubic pieces ``(P, 4, 2)`` joined G1, with a direction (+1/-1) each."""

    segments: FloatArray
    directions: tuple[int, ...]

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=float)
        if seg.ndim == 2:
            seg = seg[None]
        if seg.ndim != 3 or seg.shape[1:] != (4, 2) or seg.shape[0] < 1:
            raise ValueError(f"segments: expected shape (P, 4, 2), got {np.shape(self.segments)}")
        if not np.all(np.isfinite(seg)):
            raise ValueError("segments: must be finite")
        dirs = tuple(int(d) for d in self.directions) or (1,) * seg.shape[0]
        if len(dirs) != seg.shape[0] or any(d not in (1, -1) for d in dirs):
            raise ValueError("directions: one +1 or -1 per segment")
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "directions", dirs)

    @classmethod
    def single(cls, curve: CubicBezier | ArrayLike, direction: int = 1) -> BezierPath:
        cp = curve.control_points if isinstance(curve, CubicBezier) else np.asarray(curve)
        return cls(np.asarray(cp, dtype=float).reshape(1, 4, 2), (direction,))

    @property
    def pieces(self) -> int:
        return int(self.segments.shape[0])

    def grid(self, nodes_per_piece: int, *, yaw: bool = True) -> PathGrid:
        return discretise(self.segments, nodes_per_piece, self.directions, yaw=yaw)

    def arc_length(self, intervals: int = 256) -> float:
        return float(CubicBezier(self.segments).arc_length(intervals).sum())

    def evaluate(self, piece: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Point ``(N, 2)``, first and second u-derivatives ``(N, 2)`` at (piece index, u) pairs."""
        piece = np.asarray(piece, dtype=np.intp)
        u = np.asarray(u, dtype=float)
        c = power_coefficients(self.segments)[piece]  # (N, 4, 2)
        one = np.ones_like(u)
        p = c[:, 0] + u[:, None] * (c[:, 1] + u[:, None] * (c[:, 2] + u[:, None] * c[:, 3]))
        d1 = c[:, 1] + u[:, None] * (2.0 * c[:, 2] + 3.0 * u[:, None] * c[:, 3])
        d2 = 2.0 * c[:, 2] + 6.0 * (u * one)[:, None] * c[:, 3]
        return p, d1, d2
