"""The arc-length grid of piecewise-cubic paths in one loop per row (geometry.bezier.discretise)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, maximum, minimum


def _abs_curvature(d1x: float, d1y: float, d2x: float, d2y: float) -> float:
    """|K| of eq. (21) (as geometry.bezier.signed_curvature; inf where the curve stops)."""
    speed2 = d1x**2 + d1y**2
    if not speed2 > 1e-24:
        return math.inf
    return abs((d1x * d2y - d1y * d2x) / (speed2 * math.sqrt(speed2)))


def _bezier_at(c: FloatArray, u: float) -> tuple[float, float, float, float, float, float]:
    """Point, first and second derivative (x, y each) at ``u`` of the cubic with power-basis
    coefficients ``c`` ``(4, 2)`` (geometry.bezier.bezier_derivatives, eqs. 8-9 and 14-15)."""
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
    """The per-row arrays of geometry.bezier.discretise, for ``control_points`` ``(R, P, 4, 2)``.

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
                best = maximum(k_node[i], k_in[0])
                for j in range(1, n_s):
                    best = maximum(best, k_in[j])
                best = maximum(best, k_node[i + 1])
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
                        top = yb - slope * slope / (4.0 * minimum(curv, -1e-200))
                        best = maximum(best, top)
                k_int[i] = best
                kmax = maximum(kmax, best)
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
                    k_cons[i] = maximum(k_cons[i], left[i])
                for i in range(n - 1):
                    k_cons[i + 1] = maximum(k_cons[i + 1], right[i])
            # The join node takes both sides' curvature: the previous piece left its end there.
            joined = maximum(k_cons[0], kappa[r, base]) if pc > 0 else k_cons[0]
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
                low = minimum(low, sp_node[i])
            piece_reg = low / max(legs, 1e-12)
            for i in range(n - 1):
                if d1_node[i, 0] * d1_node[i + 1, 0] + d1_node[i, 1] * d1_node[i + 1, 1] < 0:
                    piece_reg = 0.0
                    break
            reg = minimum(reg, piece_reg)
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
    """geometry.bezier.interval_demands for one interval: the curvature its start and end node
    carry.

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
    total = maximum(total, 1e-300)
    for j in range(n_s):
        lam[j] = minimum(maximum(lam[j] / total, 1e-9), 1.0 - 1e-9)
    rad0 = 1.0 / maximum(k0, 1e-12)
    rad1 = 1.0 / maximum(k1, 1e-12)
    rad_peak = 1.0 / maximum(k_peak, 1e-12)
    best0 = -math.inf
    best1 = -math.inf
    for power in range(1, 3 if yaw else 2):
        r0 = rad0 if power == 1 else rad0 * rad0
        r1 = rad1 if power == 1 else rad1 * rad1
        low = math.inf
        lift1 = math.inf
        lift0 = math.inf
        for j in range(n_s):
            ri = 1.0 / maximum(k_in[j], 1e-12)
            if power == 2:
                ri = ri * ri
            low = minimum(low, ri)
            lift1 = minimum(lift1, (ri - (1.0 - lam[j]) * r0) * (1.0 / lam[j]))
            lift0 = minimum(lift0, (ri - lam[j] * r1) * (1.0 / (1.0 - lam[j])))
        peak = minimum(low, rad_peak if power == 1 else rad_peak**2)
        if r0 <= r1:
            e0, e1 = r0, minimum(r1, lift1)
        else:
            e0, e1 = minimum(r0, lift0), r1
        if peak < minimum(r0, r1):
            e0 = e1 = peak
        e0 = maximum(e0, 1e-300)
        e1 = maximum(e1, 1e-300)
        if power == 1:
            d0, d1 = 1.0 / e0, 1.0 / e1
        else:
            d0, d1 = 1.0 / math.sqrt(e0), 1.0 / math.sqrt(e1)
        best0 = d0 if power == 1 else maximum(best0, d0)
        best1 = d1 if power == 1 else maximum(best1, d1)
    return best0, best1
