"""Every Reeds-Shepp word to a batch of goals (routing.car.reeds_shepp's word table; Reeds &
Shepp 1990, formulas 8.1-8.11).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, maximum, minimum


def _mod2pi(a: float) -> float:
    """routing.car.reeds_shepp's _mod2pi: angles to [-pi, pi], ties to even as np.rint."""
    return a - 2.0 * math.pi * np.rint(a / (2.0 * math.pi))


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    """routing.car.reeds_shepp's _tau_omega (Reeds & Shepp 1990, 8.7-8.8)."""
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
    """routing.car.reeds_shepp.rs_words: every Reeds-Shepp word to goals ``(x, y, phi)``
    ``(N,)`` each.

    Fills the signed segment lengths ``(N, 44, 5)`` (unit radius; ``lengths`` arrives zeroed)
    and validity ``(N, 44)``: per goal the eight variants (identity, time flip, reflection,
    both; then the same backward) of the eight formulas 8.1-8.11, in its word order;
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
                    u = -2.0 * np.arcsin(minimum(0.25 * ra, 1.0))
                    t = _mod2pi(ta + 0.5 * u + math.pi)
                    w = _mod2pi(pv - t + u)
                    seg[0], seg[1], seg[2] = t, u, w
                    ok = ra <= 4.0 + edge and t >= -zero and u <= zero
                elif f == 3:  # 8.7
                    rho = 0.25 * (2.0 + rp)
                    u = np.arccos(minimum(rho, 1.0))
                    t, w = _tau_omega(u, -u, xp, yp, pv)
                    seg[0], seg[1], seg[2], seg[3] = t, u, -u, w
                    k = 4
                    ok = rho <= 1.0 + edge and t >= -zero and w <= zero
                elif f == 4:  # 8.8
                    rho = (20.0 - rp2) / 16.0
                    u = -np.arccos(minimum(maximum(rho, -1.0), 1.0))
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
