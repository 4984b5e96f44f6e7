"""Compiled inner loops of the swarm's cost (numba), beside the numpy code they replace.

The cost of one swarm batch is a chain of some hundred small numpy operations, each a pass over
arrays of a few thousand elements and a temporary: on the CL-CBS fleets numpy's per-call
overhead, not arithmetic, is most of the time (``benchmarks/bench_kernels.py`` measures each
kernel against its numpy original). Each kernel here does one of those chains in a single
loop over the batch, with the same formulas in the same order; the numpy version stays the
reference (``tests/test_kernels.py`` checks that the two agree) and the fallback when numba is
missing or ``FLEETPLAN_JIT=0`` is set.

Compiled code is cached on disk (``cache=True``): the first plan after an install compiles
(about seven seconds, once), later processes load it. Importing this module does not import
numba; :func:`compiled` does, on first use.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from functools import cache
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


#: Returned by a compiled twin that cannot take this call (an option only numpy has).
FALLBACK = object()


def dispatch(
    compiled_twin: Callable[..., Any],
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The one place that chooses numba or numpy: decorates a numpy reference function.

    A call runs ``compiled_twin(kernels, *args, **kwargs)`` (``kernels``: the namespace of
    :func:`compiled`) when the kernels are compiled, unless it returns :data:`FALLBACK`; else the
    numpy reference, which stays reachable as ``.reference`` for the tests that compare the two.
    """

    def wrap(reference: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(reference)
        def choose(*args: Any, **kwargs: Any) -> Any:
            fast = compiled()
            if fast is not None:
                out = compiled_twin(fast, *args, **kwargs)
                if out is not FALLBACK:
                    return out
            return reference(*args, **kwargs)

        choose.reference = reference  # type: ignore[attr-defined]
        return choose

    return wrap


#: Scalar helpers the kernels call: compiled first, so that the kernels call compiled code.
_HELPERS = (
    "_clip01",
    "_segment_distance",
    "_hull_distance",
    "_maximum",
    "_minimum",
    "_abs_curvature",
    "_demands",
    "_bezier_at",
    "_mod2pi",
    "_tau_omega",
    "_interval_dev",
)
_KERNELS = (
    "circle_segments",
    "traffic_intervals",
    "sample_track",
    "discretise_pieces",
    "profile_box",
    "segments_clear",
    "clearance_circles",
    "rs_words",
)


@cache
def compiled() -> SimpleNamespace | None:
    """The compiled kernels, or None without numba or with ``FLEETPLAN_JIT=0``.

    Each is compiled on its first call (or loaded from the disk cache).
    """
    if os.environ.get("FLEETPLAN_JIT", "1").strip() == "0":
        return None
    try:
        import numba
    except ImportError:
        return None
    jit = numba.njit(cache=True, nogil=True, error_model="numpy")
    space = globals()
    # (py_func: the Python function again when this runs a second time, after cache_clear.)
    # Kernels may call each other too: every compiled function replaces its Python original.
    for name in (*_HELPERS, *_KERNELS):
        space[name] = jit(getattr(space[name], "py_func", space[name]))
    return SimpleNamespace(**{name: space[name] for name in _KERNELS})


def _clip01(x: float) -> float:
    """np.clip(x, 0, 1), NaN kept (numba's min/max would drop it)."""
    if math.isnan(x):
        return x
    return 0.0 if x < 0.0 else (min(x, 1.0))


def _segment_distance(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """Distance from the segment [a, b] to the point c (as obstacles.segment_point_distance)."""
    abx, aby = bx - ax, by - ay
    denom = abx * abx + aby * aby
    t = ((cx - ax) * abx + (cy - ay) * aby) / denom if denom > 0.0 else 0.0
    t = _clip01(t)
    dx = cx - (ax + t * abx)
    dy = cy - (ay + t * aby)
    return math.sqrt(dx * dx + dy * dy)


def _hull_distance(cp: FloatArray, cx: float, cy: float) -> float:
    """Distance from c to the convex hull of a cubic's 4 control points ``(4, 2)`` (0 inside).

    As obstacles.hull_distance: the boundary lies on the 6 segments between the points, and the
    hull is the union of the 4 triangles they span.
    """
    d = math.inf
    for i in range(3):
        for j in range(i + 1, 4):
            d = min(d, _segment_distance(cp[i, 0], cp[i, 1], cp[j, 0], cp[j, 1], cx, cy))
    for i, j, k in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)):
        ax, ay, bx, by, ex, ey = cp[i, 0], cp[i, 1], cp[j, 0], cp[j, 1], cp[k, 0], cp[k, 1]
        s1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        s2 = (ex - bx) * (cy - by) - (ey - by) * (cx - bx)
        s3 = (ax - ex) * (cy - ey) - (ay - ey) * (cx - ex)
        if (s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0):
            return 0.0
    return d


def circle_segments(
    points: FloatArray,
    reach: FloatArray,
    centers: FloatArray,
    control_points: FloatArray,
    use_hull: bool,
    seg: FloatArray,
    which: NDArray[np.intp],
) -> None:
    """Fill ``seg`` / ``which`` ``(R, M-1)``: each node segment's least distance to a circle
    minus its reach ``(R, C)``, and which circle (see ObstacleField._circle_segments).

    With ``use_hull`` a piece of ``control_points`` ``(R, P, 4, 2)`` is tested against a circle
    only where its control points' box and then their hull come within the reach; otherwise
    every segment meets every circle. ``seg`` arrives filled with inf, ``which`` with 0.
    """
    r_n, m = points.shape[0], points.shape[1]
    n_c = centers.shape[0]
    pieces = control_points.shape[1]
    per = (m - 1) // pieces if use_hull else m - 1
    for r in range(r_n):
        for pc in range(pieces if use_hull else 1):
            if use_hull:
                cp = control_points[r, pc]
                lox = min(min(cp[0, 0], cp[1, 0]), min(cp[2, 0], cp[3, 0]))
                hix = max(max(cp[0, 0], cp[1, 0]), max(cp[2, 0], cp[3, 0]))
                loy = min(min(cp[0, 1], cp[1, 1]), min(cp[2, 1], cp[3, 1]))
                hiy = max(max(cp[0, 1], cp[1, 1]), max(cp[2, 1], cp[3, 1]))
            for c in range(n_c):
                cx, cy = centers[c, 0], centers[c, 1]
                rc = reach[r, c]
                if use_hull:
                    ox = max(max(lox - cx, cx - hix), 0.0)
                    oy = max(max(loy - cy, cy - hiy), 0.0)
                    if not math.hypot(ox, oy) < rc:
                        continue
                    if not _hull_distance(cp, cx, cy) < rc:
                        continue
                for q in range(pc * per, pc * per + per):
                    d = (
                        _segment_distance(
                            points[r, q, 0],
                            points[r, q, 1],
                            points[r, q + 1, 0],
                            points[r, q + 1, 1],
                            cx,
                            cy,
                        )
                        - rc
                    )
                    if d < seg[r, q]:
                        seg[r, q] = d
                        which[r, q] = c


def clearance_circles(
    points: FloatArray,
    radius: FloatArray,
    reach: FloatArray,
    centers: FloatArray,
    control_points: FloatArray,
    use_hull: bool,
    bulge: FloatArray,
    workspace: FloatArray,
    use_workspace: bool,
    violation: FloatArray,
    worst: FloatArray,
    worst_node: NDArray[np.intp],
    worst_obstacle: NDArray[np.intp],
) -> None:
    """ObstacleField.clearance for circles and the workspace (no polygons), row by row.

    ``points`` ``(R, M, 2)``, ``radius`` ``(R,)``, ``reach`` ``(R, C)`` circle radius plus
    vehicle radius, ``control_points`` and ``use_hull`` as in :func:`circle_segments`,
    ``bulge`` ``(R, M-1)`` (zeros for none), ``workspace`` ``(4,)`` x0, y0, x1, y1. A node's
    clearance is the smaller of its two segments' (circles) and its margin to the workspace
    edge. Fills the four :class:`fleetplan.geometry.obstacles.Clearance` fields ``(R,)``.
    """
    r_n, m = points.shape[0], points.shape[1]
    n_c = centers.shape[0]
    seg = np.full((r_n, m - 1), np.inf)
    seg_which = np.zeros((r_n, m - 1), dtype=np.intp)
    if n_c:
        circle_segments(points, reach, centers, control_points, use_hull, seg, seg_which)
    for r in range(r_n):
        top = 0.0
        total = 0.0
        best = 0.0
        at = -1
        for q in range(m):
            if n_c:
                node = seg[r, q] - bulge[r, q] if q < m - 1 else math.inf
                which = seg_which[r, q] if q < m - 1 else 0
                if q > 0 and seg[r, q - 1] - bulge[r, q - 1] < node:
                    node = seg[r, q - 1] - bulge[r, q - 1]
                    which = seg_which[r, q - 1]
            else:
                node, which = math.inf, -2
            if use_workspace:
                x, y = points[r, q, 0], points[r, q, 1]
                margin = (
                    _minimum(
                        _minimum(_minimum(x - workspace[0], workspace[2] - x), y - workspace[1]),
                        workspace[3] - y,
                    )
                    - radius[r]
                )
                if margin < node:
                    node, which = margin, -1
            over = -node if not -node < 0.0 else 0.0  # np.clip(-node, 0, None)
            top = _maximum(top, over)
            total += over
            # np.argmin: the first minimum, or the first NaN.
            if at < 0 or (not math.isnan(best) and (math.isnan(node) or node < best)):
                best, at = node, q
                worst_obstacle[r] = which
        violation[r] = top + total / m
        worst[r] = best
        worst_node[r] = at


def _interval_dev(cand_dev: FloatArray, p: int, j: int, chord: float) -> float:
    """Deviation bound of particle ``p``'s sample interval ``j`` (see traffic_intervals): the
    time chord plus the larger of its two samples' bounds; the chord alone once it holds still."""
    if j < cand_dev.shape[1] - 1:
        return chord + _maximum(cand_dev[p, j], cand_dev[p, j + 1])
    return chord


def traffic_intervals(
    cand: FloatArray,
    cand_dev: FloatArray,
    chord: float,
    traffic: FloatArray,
    t_dev: FloatArray,
    t_win: FloatArray,
    present: NDArray[np.bool_],
    until: FloatArray,
    separation: FloatArray,
    t_dev_max: FloatArray,
    margin: float,
    w: int,
    n_win: int,
    dt: float,
    closest: FloatArray,
    min_dist: FloatArray,
    violation: FloatArray,
) -> None:
    """One free vehicle's particles against the planned ones (see FleetCost._against_traffic).

    ``cand`` ``(P, K, 2)`` the particles' samples, ``cand_dev`` ``(P, K)`` each sample's
    distance bound from the curve and ``chord`` the time-chord term a dt^2 / 8: an interval's
    deviation bound is ``chord`` plus the larger of its two samples'. After its K samples a
    particle holds its last position (deviation ``chord``). ``traffic`` ``(G, K', 2)`` and
    ``t_dev`` ``(G, K'-1)`` the planned vehicles' samples and interval bounds, ``t_win``
    ``(G, n', 4)`` their window boxes, ``present`` ``(G, n')``, ``until`` ``(G,)``,
    ``separation`` ``(G,)``, ``t_dev_max`` ``(G,)`` their largest bound over the checked
    intervals. The first ``n_win`` windows of ``w`` intervals are checked. Updates
    ``closest``, ``min_dist`` and ``violation`` ``(P,)`` in place.
    """
    p_n, k_n = cand.shape[0], cand.shape[1]
    g_n = traffic.shape[0]
    span = n_win * w
    for p in range(p_n):
        # The box test must allow for both deviation bounds, which the exact test subtracts.
        c_dev_max = -math.inf
        for j in range(span):
            c_dev_max = _maximum(c_dev_max, _interval_dev(cand_dev, p, j, chord))
        worst = 0.0
        total = 0.0
        for k in range(n_win):
            j0 = k * w
            last = min(j0, k_n - 1)
            lox = hix = cand[p, last, 0]
            loy = hiy = cand[p, last, 1]
            for j in range(j0 + 1, j0 + w + 1):
                q = min(j, k_n - 1)
                x, y = cand[p, q, 0], cand[p, q, 1]
                lox, hix = min(lox, x), max(hix, x)
                loy, hiy = min(loy, y), max(hiy, y)
            for g in range(g_n):
                if not present[g, k]:
                    continue
                reach = separation[g] + (margin + c_dev_max + t_dev_max[g] + 1e-9)
                if not max(lox - t_win[g, k, 2], t_win[g, k, 0] - hix) < reach:
                    continue
                if not max(loy - t_win[g, k, 3], t_win[g, k, 1] - hiy) < reach:
                    continue
                for j in range(j0, j0 + w):
                    if j >= until[g]:
                        break
                    q0, q1 = min(j, k_n - 1), min(j + 1, k_n - 1)
                    # Interval minimum of |rel| with rel linear in between (interval_min_distance).
                    r0x = cand[p, q0, 0] - traffic[g, j, 0]
                    r0y = cand[p, q0, 1] - traffic[g, j, 1]
                    dx = cand[p, q1, 0] - traffic[g, j + 1, 0] - r0x
                    dy = cand[p, q1, 1] - traffic[g, j + 1, 1] - r0y
                    dd = dx * dx + dy * dy
                    tau = _clip01(-(r0x * dx + r0y * dy) / dd) if dd > 0.0 else 0.0
                    ex, ey = r0x + tau * dx, r0y + tau * dy
                    dev = _interval_dev(cand_dev, p, j, chord)
                    dmin = math.sqrt(ex * ex + ey * ey) - dev - t_dev[g, j]
                    gap = dmin - separation[g]
                    closest[p] = min(closest[p], gap)
                    min_dist[p] = min(min_dist[p], dmin)
                    deficit = margin - gap
                    if deficit > 0.0:
                        total += deficit
                        worst = max(worst, deficit)
        violation[p] += total * dt + worst


def sample_track(
    node_t: FloatArray,
    s: FloatArray,
    v: FloatArray,
    a: FloatArray,
    points: FloatArray,
    sagitta: FloatArray,
    local: FloatArray,
    pos: FloatArray,
    dev: FloatArray,
) -> None:
    """Positions ``pos`` ``(R, K, 2)`` and deviation bounds ``dev`` ``(R, K)`` at the profiles'
    local times ``local`` ``(R, K)`` (see profile.sample_grid_track).

    ``node_t``, ``s``, ``v`` ``(R, M)`` the profiles' node times (finite), arc lengths and
    speeds, ``a`` ``(R, M-1)``, ``points`` ``(R, M, 2)``, ``sagitta`` ``(R, M-1)``. Each sample
    falls in the interval that starts at the last node at or before it; the search for it walks
    on from the previous sample's (the times of a row are sorted, so the walk is linear).
    """
    r_n, m = node_t.shape
    k_n = local.shape[1]
    for r in range(r_n):
        i = 0
        for k in range(k_n):
            t = local[r, k]
            # i = (number of nodes <= t) - 1, clipped to an interval index [0, m - 2].
            while i < m - 1 and node_t[r, i + 1] <= t:
                i += 1
            while i > 0 and node_t[r, i] > t:
                i -= 1
            fi = min(i, m - 2)
            t0 = node_t[r, fi]
            tau = min(max(t - t0, 0.0), node_t[r, fi + 1] - t0)
            ds = s[r, fi + 1] - s[r, fi]
            step = v[r, fi] * tau + 0.5 * a[r, fi] * tau * tau
            frac = _clip01(step / ds) if ds > 0.0 else 0.0
            if t <= 0.0:
                frac = 0.0
            pos[r, k, 0] = points[r, fi, 0] + frac * (points[r, fi + 1, 0] - points[r, fi, 0])
            pos[r, k, 1] = points[r, fi, 1] + frac * (points[r, fi + 1, 1] - points[r, fi, 1])
            dev[r, k] = 4.0 * frac * (1.0 - frac) * sagitta[r, fi]


def _maximum(a: float, b: float) -> float:
    """np.maximum: NaN wins."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return max(a, b)


def _minimum(a: float, b: float) -> float:
    """np.minimum: NaN wins."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return min(a, b)


def _abs_curvature(d1x: float, d1y: float, d2x: float, d2y: float) -> float:
    """|K| of eq. (21) (as geometry.signed_curvature; inf where the curve stops)."""
    speed2 = d1x**2 + d1y**2
    if not speed2 > 1e-24:
        return math.inf
    return abs((d1x * d2y - d1y * d2x) / (speed2 * math.sqrt(speed2)))


def _bezier_at(c: FloatArray, u: float) -> tuple[float, float, float, float, float, float]:
    """Point, first and second derivative (x, y each) at ``u`` of the cubic with power-basis
    coefficients ``c`` ``(4, 2)`` (geometry.bezier_derivatives, eqs. 8-9 and 14-15)."""
    px = c[0, 0] + u * c[1, 0] + u * u * c[2, 0] + u * u * u * c[3, 0]
    py = c[0, 1] + u * c[1, 1] + u * u * c[2, 1] + u * u * u * c[3, 1]
    d1x = c[1, 0] + 2.0 * u * c[2, 0] + 3.0 * u * u * c[3, 0]
    d1y = c[1, 1] + 2.0 * u * c[2, 1] + 3.0 * u * u * c[3, 1]
    d2x = 2.0 * c[2, 0] + 6.0 * u * c[3, 0]
    d2y = 2.0 * c[2, 1] + 6.0 * u * c[3, 1]
    return px, py, d1x, d1y, d2x, d2y


def discretise_pieces(
    control_points: FloatArray,
    u_nodes: FloatArray,
    x_in: FloatArray,
    gl_at: NDArray[np.intp],
    gl_w: FloatArray,
    conservative: bool,
    yaw: bool,
    kappa: FloatArray,
    points: FloatArray,
    s: FloatArray,
    sagitta: FloatArray,
    kappa_max: FloatArray,
    regularity: FloatArray,
) -> None:
    """The per-row arrays of geometry.discretise, for ``control_points`` ``(R, P, 4, 2)``.

    ``u_nodes`` ``(n,)`` the node parameters of every piece, ``x_in`` ``(S,)`` the sorted
    interior sample fractions of every interval, ``gl_at`` ``(3,)`` where the Gauss-Legendre
    points (weights ``gl_w``) are among them. Fills ``kappa``, ``s`` ``(R, M)``, ``points``
    ``(R, M, 2)``, ``sagitta`` ``(R, M-1)``, ``kappa_max`` and ``regularity`` ``(R,)`` with
    M = P (n - 1) + 1, the same quantities by the same formulas as the numpy code (peak
    curvature, interval demands, eq. 21).
    """
    r_n, p_n = control_points.shape[0], control_points.shape[1]
    n = u_nodes.shape[0]
    n_s = x_in.shape[0]
    k_node = np.empty(n)
    sp_node = np.empty(n)
    d1_node = np.empty((n, 2))
    k_in = np.empty(n_s)
    sp_in = np.empty(n_s)
    lam = np.empty(n_s)
    k_cons = np.empty(n)
    left = np.empty(n - 1)
    right = np.empty(n - 1)
    k_int = np.empty(n - 1)
    ds = np.empty(n - 1)
    c = np.empty((4, 2))
    for r in range(r_n):
        reg = math.inf
        kmax = -math.inf
        s[r, 0] = 0.0
        for pc in range(p_n):
            cp = control_points[r, pc]
            # Power basis, eqs. (10)-(13).
            for d in range(2):
                c[0, d] = cp[0, d]
                c[1, d] = -3.0 * cp[0, d] + 3.0 * cp[1, d]
                c[2, d] = 3.0 * cp[0, d] - 6.0 * cp[1, d] + 3.0 * cp[2, d]
                c[3, d] = -cp[0, d] + 3.0 * cp[1, d] - 3.0 * cp[2, d] + cp[3, d]
            base = pc * (n - 1)
            for i in range(n):
                px, py, d1x, d1y, d2x, d2y = _bezier_at(c, u_nodes[i])
                k_node[i] = _abs_curvature(d1x, d1y, d2x, d2y)
                sp_node[i] = math.sqrt(d1x * d1x + d1y * d1y)
                d1_node[i, 0], d1_node[i, 1] = d1x, d1y
                if i < n - 1 or pc == p_n - 1:
                    points[r, base + i, 0], points[r, base + i, 1] = px, py
            for i in range(n - 1):
                h = u_nodes[i + 1] - u_nodes[i]
                for j in range(n_s):
                    _, _, d1x, d1y, d2x, d2y = _bezier_at(c, u_nodes[i] + h * x_in[j])
                    k_in[j] = _abs_curvature(d1x, d1y, d2x, d2y)
                    sp_in[j] = math.sqrt(d1x * d1x + d1y * d1y)
                ds[i] = (
                    sp_in[gl_at[0]] * gl_w[0]
                    + sp_in[gl_at[1]] * gl_w[1]
                    + sp_in[gl_at[2]] * gl_w[2]
                ) * h
                # peak_curvature: the samples' maximum, raised to a parabola's vertex where a
                # sample is a local maximum of its neighbours.
                best = _maximum(k_node[i], k_in[0])
                for j in range(1, n_s):
                    best = _maximum(best, k_in[j])
                best = _maximum(best, k_node[i + 1])
                for j in range(n_s):
                    xa = x_in[j - 1] if j > 0 else 0.0
                    xb = x_in[j]
                    xc = x_in[j + 1] if j < n_s - 1 else 1.0
                    ya = k_in[j - 1] if j > 0 else k_node[i]
                    yb = k_in[j]
                    yc = k_in[j + 1] if j < n_s - 1 else k_node[i + 1]
                    s1 = (yb - ya) * (1.0 / (xb - xa))
                    s2 = (yc - yb) * (1.0 / (xc - xb))
                    curv = (s2 - s1) * (1.0 / (xc - xa))
                    slope = s1 + curv * (xb - xa)
                    if yb >= ya and yb >= yc and curv < 0:
                        top = yb - slope * slope / (4.0 * _minimum(curv, -1e-200))
                        best = _maximum(best, top)
                k_int[i] = best
                kmax = _maximum(kmax, best)
                if conservative:
                    left[i], right[i] = _demands(
                        k_node[i],
                        k_node[i + 1],
                        x_in,
                        k_in,
                        sp_node[i],
                        sp_node[i + 1],
                        sp_in,
                        best,
                        yaw,
                        lam,
                    )
            for i in range(n):
                k_cons[i] = k_node[i]
            if conservative:
                for i in range(n - 1):
                    k_cons[i] = _maximum(k_cons[i], left[i])
                for i in range(n - 1):
                    k_cons[i + 1] = _maximum(k_cons[i + 1], right[i])
            # The join node takes both sides' curvature: the previous piece left its end there.
            joined = _maximum(k_cons[0], kappa[r, base]) if pc > 0 else k_cons[0]
            for i in range(n - 1):
                kappa[r, base + i] = k_cons[i]
                s[r, base + i + 1] = s[r, base + i] + ds[i]
                sagitta[r, base + i] = 1.1 * k_int[i] * ds[i] * ds[i] / 8.0
            kappa[r, base] = joined
            kappa[r, base + n - 1] = k_cons[n - 1]
            legs = 0.0
            for j in range(3):
                dx, dy = cp[j + 1, 0] - cp[j, 0], cp[j + 1, 1] - cp[j, 1]
                legs += math.sqrt(dx * dx + dy * dy)
            low = sp_node[0]
            for i in range(1, n):
                low = _minimum(low, sp_node[i])
            piece_reg = low / max(legs, 1e-12)
            for i in range(n - 1):
                if d1_node[i, 0] * d1_node[i + 1, 0] + d1_node[i, 1] * d1_node[i + 1, 1] < 0:
                    piece_reg = 0.0
                    break
            reg = _minimum(reg, piece_reg)
        kappa_max[r] = kmax
        regularity[r] = reg


def _demands(
    k0: float,
    k1: float,
    x_in: FloatArray,
    k_in: FloatArray,
    sp0: float,
    sp1: float,
    sp_in: FloatArray,
    k_peak: float,
    yaw: bool,
    lam: FloatArray,
) -> tuple[float, float]:
    """geometry._interval_demands for one interval: the curvature its start and end node carry.

    ``lam`` ``(S,)`` is scratch space.
    """
    n_s = x_in.shape[0]
    cum = 0.0
    prev_sp, prev_x = sp0, 0.0
    for j in range(n_s):
        cum = cum + (sp_in[j] + prev_sp) * (x_in[j] - prev_x)
        lam[j] = cum
        prev_sp, prev_x = sp_in[j], x_in[j]
    total = cum + (sp1 + prev_sp) * (1.0 - prev_x)
    total = _maximum(total, 1e-300)
    for j in range(n_s):
        lam[j] = _minimum(_maximum(lam[j] / total, 1e-9), 1.0 - 1e-9)
    rad0 = 1.0 / _maximum(k0, 1e-12)
    rad1 = 1.0 / _maximum(k1, 1e-12)
    rad_peak = 1.0 / _maximum(k_peak, 1e-12)
    best0 = -math.inf
    best1 = -math.inf
    for power in range(1, 3 if yaw else 2):
        r0 = rad0 if power == 1 else rad0 * rad0
        r1 = rad1 if power == 1 else rad1 * rad1
        low = math.inf
        lift1 = math.inf
        lift0 = math.inf
        for j in range(n_s):
            ri = 1.0 / _maximum(k_in[j], 1e-12)
            if power == 2:
                ri = ri * ri
            low = _minimum(low, ri)
            lift1 = _minimum(lift1, (ri - (1.0 - lam[j]) * r0) * (1.0 / lam[j]))
            lift0 = _minimum(lift0, (ri - lam[j] * r1) * (1.0 / (1.0 - lam[j])))
        peak = _minimum(low, rad_peak if power == 1 else rad_peak**2)
        if r0 <= r1:
            e0, e1 = r0, _minimum(r1, lift1)
        else:
            e0, e1 = _minimum(r0, lift0), r1
        if peak < _minimum(r0, r1):
            e0 = e1 = peak
        e0 = _maximum(e0, 1e-300)
        e1 = _maximum(e1, 1e-300)
        if power == 1:
            d0, d1 = 1.0 / e0, 1.0 / e1
        else:
            d0, d1 = 1.0 / math.sqrt(e0), 1.0 / math.sqrt(e1)
        best0 = d0 if power == 1 else _maximum(best0, d0)
        best1 = d1 if power == 1 else _maximum(best1, d1)
    return best0, best1


def profile_box(
    s: FloatArray,
    kappa: FloatArray,
    stop: NDArray[np.bool_],
    v_max: FloatArray,
    a_t_max: FloatArray,
    a_r_max: FloatArray,
    yaw_rate_max: FloatArray,
    v: FloatArray,
    t: FloatArray,
    a: FloatArray,
) -> None:
    """profile.grid_profile without the friction ellipse, for ``R`` grids of ``M`` nodes.

    ``s``, ``kappa`` ``(R, M)``, ``stop`` ``(M,)``, limits ``(R,)``. Fills the node speeds
    ``v`` and times ``t`` ``(R, M)`` and each interval's acceleration ``a`` ``(R, M-1)``: the
    speed ceiling of eq. (22) (and the yaw rate), zero at stops, then the closed-form forward
    and backward passes v^2_i = 2 a s_i + min_{j<=i}(ceil2_j - 2 a s_j), each interval at
    constant acceleration.
    """
    r_n, m = s.shape
    fwd = np.empty(m)
    sq = np.empty(m)
    for r in range(r_n):
        two_a = 2.0 * a_t_max[r]
        vmax2 = v_max[r] ** 2
        run = math.inf
        for i in range(m):
            k = abs(kappa[r, i])
            radial = a_r_max[r] / k if k > 0 else math.inf
            turning = (yaw_rate_max[r] / k) ** 2 if k > 0 else math.inf
            ceil2 = 0.0 if stop[i] else _minimum(_minimum(vmax2, radial), turning)
            run = _minimum(run, ceil2 - two_a * s[r, i]) if i > 0 else ceil2 - two_a * s[r, i]
            fwd[i] = two_a * s[r, i] + run
        length = s[r, m - 1]
        for j in range(m):
            i = m - 1 - j
            back = length - s[r, i]
            term = fwd[i] - two_a * back
            run = _minimum(run, term) if j > 0 else term
            v2 = _minimum(fwd[i], two_a * back + run)
            sq[i] = v2 if not v2 < 0.0 else 0.0  # np.clip(v2, 0, None): NaN stays
            v[r, i] = math.sqrt(sq[i])
        t[r, 0] = 0.0
        for i in range(m - 1):
            ds = s[r, i + 1] - s[r, i]
            if ds > 0:
                dt = 2.0 * ds / (v[r, i] + v[r, i + 1])
                a[r, i] = (sq[i + 1] - sq[i]) / (2.0 * ds)
            else:
                dt = 0.0
                a[r, i] = 0.0
            t[r, i + 1] = t[r, i] + dt


def segments_clear(
    a: FloatArray, b: FloatArray, centers: FloatArray, allowed: FloatArray, free: NDArray[np.bool_]
) -> None:
    """Which segments a-b ``(E, 2)`` keep at least ``allowed`` ``(C,)`` from every centre
    ``(C, 2)``: fills ``free`` ``(E,)`` (routing.Router.segments_free, circles part)."""
    for e in range(a.shape[0]):
        ok = True
        for c in range(centers.shape[0]):
            d = _segment_distance(a[e, 0], a[e, 1], b[e, 0], b[e, 1], centers[c, 0], centers[c, 1])
            if not d >= allowed[c]:
                ok = False
                break
        free[e] = ok


def _mod2pi(a: float) -> float:
    """carpath._mod2pi: angles to [-pi, pi], ties to even as np.rint."""
    return a - 2.0 * math.pi * np.rint(a / (2.0 * math.pi))


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    """carpath._tau_omega (Reeds & Shepp 1990, 8.7-8.8)."""
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + math.pi if t2 < 0.0 else t1)
    return tau, _mod2pi(tau - u + v - phi)


def rs_words(
    x: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    zero: float,
    edge: float,
    lengths: FloatArray,
    valid: NDArray[np.bool_],
) -> None:
    """carpath._rs_words: every Reeds-Shepp word to goals ``(x, y, phi)`` ``(N,)`` each.

    Fills the signed segment lengths ``(N, 44, 5)`` (unit radius; ``lengths`` arrives zeroed)
    and validity ``(N, 44)``: per goal the eight variants (identity, time flip, reflection,
    both; then the same backward) of the eight formulas 8.1-8.11, in carpath's word order;
    ``zero`` and ``edge`` are its tolerances of the sign and existence conditions.
    """
    half = -0.5 * math.pi
    seg = np.empty(5)
    for n in range(x.shape[0]):
        c, s = math.cos(phi[n]), math.sin(phi[n])
        xb = x[n] * c + y[n] * s
        yb = x[n] * s - y[n] * c
        for v in range(8):
            xv = (xb if v >= 4 else x[n]) * (-1.0 if v % 2 else 1.0)
            yv = (yb if v >= 4 else y[n]) * (-1.0 if v % 4 >= 2 else 1.0)
            sign_p = 1.0 if v % 4 in (0, 3) else -1.0
            pv, sin_p = sign_p * phi[n], sign_p * s
            xa, ya = xv - sin_p, yv - 1.0 + c
            xp, yp = xv + sin_p, yv - 1.0 - c
            ra, ta = math.hypot(xa, ya), math.atan2(ya, xa)
            rp2 = xp * xp + yp * yp
            rp = math.sqrt(rp2)
            flip = -1.0 if v % 2 else 1.0
            row = 0
            for f in range(8):
                backward = f in (2, 5, 6)
                if v >= 4 and not backward:
                    row += 4
                    continue
                k = 3
                if f == 0:  # 8.1
                    t, u, w = ta, ra, _mod2pi(pv - ta)
                    seg[0], seg[1], seg[2] = t, u, w
                    ok = t >= -zero and w >= -zero
                elif f == 1:  # 8.2
                    u = math.sqrt(max(rp2 - 4.0, 0.0))
                    t = _mod2pi(math.atan2(yp, xp) + math.atan2(2.0, u))
                    w = _mod2pi(t - pv)
                    seg[0], seg[1], seg[2] = t, u, w
                    ok = rp2 >= 4.0 - edge and t >= -zero and w >= -zero
                elif f == 2:  # 8.3 / 8.4
                    u = -2.0 * np.arcsin(_minimum(0.25 * ra, 1.0))
                    t = _mod2pi(ta + 0.5 * u + math.pi)
                    w = _mod2pi(pv - t + u)
                    seg[0], seg[1], seg[2] = t, u, w
                    ok = ra <= 4.0 + edge and t >= -zero and u <= zero
                elif f == 3:  # 8.7
                    rho = 0.25 * (2.0 + rp)
                    u = np.arccos(_minimum(rho, 1.0))
                    t, w = _tau_omega(u, -u, xp, yp, pv)
                    seg[0], seg[1], seg[2], seg[3] = t, u, -u, w
                    k = 4
                    ok = rho <= 1.0 + edge and t >= -zero and w <= zero
                elif f == 4:  # 8.8
                    rho = (20.0 - rp2) / 16.0
                    u = -np.arccos(_minimum(_maximum(rho, -1.0), 1.0))
                    t, w = _tau_omega(u, u, xp, yp, pv)
                    seg[0], seg[1], seg[2], seg[3] = t, u, u, w
                    k = 4
                    ok = rho >= -edge and rho <= 1.0 + edge and u >= half
                    ok = ok and t >= -zero and w >= -zero
                elif f == 5:  # 8.9
                    root = math.sqrt(max(ra * ra - 4.0, 0.0))
                    u = 2.0 - root
                    t = _mod2pi(ta + math.atan2(root, -2.0))
                    w = _mod2pi(pv - 0.5 * math.pi - t)
                    seg[0], seg[1], seg[2], seg[3] = t, half, u, w
                    k = 4
                    ok = ra >= 2.0 - edge and t >= -zero and u <= zero and w <= zero
                elif f == 6:  # 8.10
                    t = math.atan2(xp, -yp)
                    u = 2.0 - rp
                    w = _mod2pi(t + 0.5 * math.pi - pv)
                    seg[0], seg[1], seg[2], seg[3] = t, half, u, w
                    k = 4
                    ok = rp >= 2.0 - edge and t >= -zero and u <= zero and w <= zero
                else:  # 8.11
                    u = 4.0 - math.sqrt(max(rp2 - 4.0, 0.0))
                    t = _mod2pi(math.atan2((4.0 - u) * xp - 2.0 * yp, -2.0 * xp + (u - 4.0) * yp))
                    w = _mod2pi(t - pv)
                    seg[0], seg[1], seg[2], seg[3], seg[4] = t, half, u, half, w
                    k = 5
                    ok = rp >= 2.0 - edge and u <= zero and t >= -zero and w >= -zero
                out = row + v
                finite = True
                for j in range(k):
                    val = flip * (seg[k - 1 - j] if v >= 4 else seg[j])
                    lengths[n, out, j] = val
                    finite = finite and math.isfinite(val)
                valid[n, out] = ok and finite
                row += 8 if backward else 4
