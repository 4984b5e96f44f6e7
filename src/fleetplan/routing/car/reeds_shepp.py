"""Every Reeds-Shepp word to a batch of goals: the shortest paths of a car with reverse gear.

Reeds & Shepp, "Optimal paths for a car that goes both forwards and backwards", Pacific J. Math.
145 (1990), Section 8, formulas 8.1-8.11, in the five families CSC, CCC, CCCC, CCSC and CCSCC
with their time-flip, reflection and backward variants (44 words; the formulas as arranged by
OMPL's ``ReedsSheppStateSpace``). Unit turning radius; the start at the origin facing +x; the
goal ``(x, y, phi)``. Segments as in :mod:`.segments`.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from fleetplan import kernels
from fleetplan.routing.car.segments import EDGE, LEFT, RIGHT, STRAIGHT, TWO_PI, FloatArray

_L, _S, _R = LEFT, STRAIGHT, RIGHT
# Tolerance of the word formulas' sign conditions (OMPL uses 10 machine epsilons).
_ZERO = 10.0 * np.finfo(float).eps
# Steering of each formula's base word and whether its backward variants exist, in the order
# :func:`rs_words` evaluates them (Reeds & Shepp 1990, Section 8).
_RS_BASES = (
    ((_L, _S, _L), False),  # 8.1  L+S+L+          (CSC)
    ((_L, _S, _R), False),  # 8.2  L+S+R+
    ((_L, _R, _L), True),  # 8.3/8.4  L+R-L     (C|C|C, C|CC and, backward, CC|C)
    ((_L, _R, _L, _R), False),  # 8.7  L+R+L-R-  (CCu|CuC)
    ((_L, _R, _L, _R), False),  # 8.8  L+R-L-R+  (C|CuCu|C)
    ((_L, _R, _S, _L), True),  # 8.9  L+R-S-L-   (C|C(pi/2)SC and backward)
    ((_L, _R, _S, _R), True),  # 8.10 L+R-S-R-
    ((_L, _R, _S, _L, _R), False),  # 8.11 L+R-S-L-R+ (C|C(pi/2)SC(pi/2)|C)
)
# Each formula solves for goals in a base position; the other words come from symmetries
# (Section 8 of the paper): time flip, goal (-x, y, -phi), lengths negated; reflection, goal
# (x, -y, -phi), left and right swapped; backward (the path driven from the goal), goal
# (x cos phi + y sin phi, x sin phi - y cos phi, phi), segments in reverse order. Variant rows:
# identity, flip, reflection, both; then the same four backward.
_VARIANT_FLIP = np.array([False, True, False, True] * 2)
_VARIANT_REFLECT = np.array([False, False, True, True] * 2)

#: One formula's words for the eight variants: segment lengths ``[(8, N)] * k``, valid ``(8, N)``.
_Words = tuple[list[Any], NDArray[np.bool_]]


def _build_rs_table() -> NDArray[np.int_]:
    rows = []
    for pattern, has_backward in _RS_BASES:
        for v in range(8 if has_backward else 4):
            steer = list(pattern[::-1] if v >= 4 else pattern)
            steer = [-s for s in steer] if _VARIANT_REFLECT[v] else steer
            rows.append(steer + [0] * (5 - len(steer)))
    return np.array(rows, dtype=int)


#: Steering of the 44 Reeds-Shepp words ``(W, 5)``; shorter words padded with zero-length S.
RS_STEER = _build_rs_table()


def _mod2pi(a: FloatArray) -> FloatArray:
    """Angles to ``[-pi, pi]`` (OMPL's ``mod2pi`` but for ties at exactly odd multiples of pi)."""
    return a - TWO_PI * np.rint(a / TWO_PI)


class _Circles(NamedTuple):
    """The eight variant goals ``(8, N)`` each, and the two turning circles the formulas
    measure from: left of the goal (``xa``, ``ya``; polar ``ra``, ``ta``) and right (``xp``,
    ``yp``; ``rp2`` = ``rp`` squared)."""

    phi: FloatArray
    xa: FloatArray
    ya: FloatArray
    xp: FloatArray
    yp: FloatArray
    ra: FloatArray
    ta: FloatArray
    rp2: FloatArray
    rp: FloatArray
    half: FloatArray  # -pi/2 everywhere: the C(pi/2) of 8.9-8.11


def _circles(x: FloatArray, y: FloatArray, phi: FloatArray) -> _Circles:
    """The variants (identity, flip, reflection, both; then backward) of goals ``(N,)``."""
    n = x.shape[0]
    c, s = np.cos(phi), np.sin(phi)
    xb = x * c + y * s
    yb = x * s - y * c
    X = np.stack([x, -x, x, -x, xb, -xb, xb, -xb])  # (8, N)
    Y = np.stack([y, y, -y, -y, yb, yb, -yb, -yb])
    P = np.stack([phi, -phi, -phi, phi] * 2)
    sin_p = np.stack([s, -s, -s, s] * 2)
    cos_p = np.broadcast_to(c, (8, n))
    xa, ya = X - sin_p, Y - 1.0 + cos_p
    xp, yp = X + sin_p, Y - 1.0 - cos_p
    ra, ta = np.hypot(xa, ya), np.arctan2(ya, xa)
    rp2 = xp * xp + yp * yp
    rp = np.sqrt(rp2)
    half = np.full((8, n), -0.5 * math.pi)
    return _Circles(P, xa, ya, xp, yp, ra, ta, rp2, rp, half)


def _tau_omega(
    u: FloatArray, v: FloatArray, xi: FloatArray, eta: FloatArray, phi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The first and last arcs of formulas 8.7 and 8.8, given their middle arcs ``u``, ``v``."""
    delta = _mod2pi(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = _mod2pi(np.where(t2 < 0.0, t1 + math.pi, t1))
    return tau, _mod2pi(tau - u + v - phi)


def _csc(c: _Circles) -> list[_Words]:
    """Formulas 8.1 (L+S+L+) and 8.2 (L+S+R+)."""
    z = _ZERO
    v = _mod2pi(c.phi - c.ta)
    lsl = ([c.ta, c.ra, v], (c.ta >= -z) & (v >= -z))
    u = np.sqrt(np.maximum(c.rp2 - 4.0, 0.0))
    t = _mod2pi(np.arctan2(c.yp, c.xp) + np.arctan2(2.0, u))
    v = _mod2pi(t - c.phi)
    lsr = ([t, u, v], (c.rp2 >= 4.0 - EDGE) & (t >= -z) & (v >= -z))
    return [lsl, lsr]


def _ccc_cccc(c: _Circles) -> list[_Words]:
    """Formulas 8.3/8.4 (L+R-L, with OMPL's correction of the paper's typo), 8.7 and 8.8."""
    z = _ZERO
    u = -2.0 * np.arcsin(np.minimum(0.25 * c.ra, 1.0))
    t = _mod2pi(c.ta + 0.5 * u + math.pi)
    v = _mod2pi(c.phi - t + u)
    lrl = ([t, u, v], (c.ra <= 4.0 + EDGE) & (t >= -z) & (u <= z))
    rho = 0.25 * (2.0 + c.rp)
    u = np.arccos(np.minimum(rho, 1.0))
    t, v = _tau_omega(u, -u, c.xp, c.yp, c.phi)
    lrlr_87 = ([t, u, -u, v], (rho <= 1.0 + EDGE) & (t >= -z) & (v <= z))
    rho = (20.0 - c.rp2) / 16.0
    u = -np.arccos(np.clip(rho, -1.0, 1.0))
    t, v = _tau_omega(u, u, c.xp, c.yp, c.phi)
    ok = (rho >= -EDGE) & (rho <= 1.0 + EDGE) & (u >= -0.5 * math.pi)
    lrlr_88 = ([t, u, u, v], ok & (t >= -z) & (v >= -z))
    return [lrl, lrlr_87, lrlr_88]


def _ccsc_ccscc(c: _Circles) -> list[_Words]:
    """Formulas 8.9 (L+R-S-L-), 8.10 (L+R-S-R-) and 8.11 (L+R-S-L-R+)."""
    z = _ZERO
    root = np.sqrt(np.maximum(c.ra * c.ra - 4.0, 0.0))
    u = 2.0 - root
    t = _mod2pi(c.ta + np.arctan2(root, -2.0))
    v = _mod2pi(c.phi - 0.5 * math.pi - t)
    lrsl = ([t, c.half, u, v], (c.ra >= 2.0 - EDGE) & (t >= -z) & (u <= z) & (v <= z))
    t = np.arctan2(c.xp, -c.yp)
    u = 2.0 - c.rp
    v = _mod2pi(t + 0.5 * math.pi - c.phi)
    lrsr = ([t, c.half, u, v], (c.rp >= 2.0 - EDGE) & (t >= -z) & (u <= z) & (v <= z))
    u = 4.0 - np.sqrt(np.maximum(c.rp2 - 4.0, 0.0))
    t = _mod2pi(np.arctan2((4.0 - u) * c.xp - 2.0 * c.yp, -2.0 * c.xp + (u - 4.0) * c.yp))
    v = _mod2pi(t - c.phi)
    ok = (c.rp >= 2.0 - EDGE) & (u <= z) & (t >= -z) & (v >= -z)
    return [lrsl, lrsr, ([t, c.half, u, c.half, v], ok)]


def _word_table(words: list[_Words], n: int) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The formulas' variants as rows of :data:`RS_STEER`: lengths ``(N, W, 5)``, ``(N, W)``."""
    lengths = np.zeros((n, len(RS_STEER), 5))
    valid = np.zeros((n, len(RS_STEER)), dtype=bool)
    sign = np.where(_VARIANT_FLIP, -1.0, 1.0)[:, None, None]
    w = 0
    for (segs, ok), (pattern, has_backward) in zip(words, _RS_BASES):
        rows, k = (8 if has_backward else 4), len(pattern)
        block = np.stack(segs, axis=-1)[:rows] * sign[:rows]  # (rows, N, k)
        if has_backward:
            block[4:] = block[4:, :, ::-1]
        lengths[:, w : w + rows, :k] = block.transpose(1, 0, 2)
        valid[:, w : w + rows] = ok[:rows].T
        w += rows
    valid &= np.all(np.isfinite(lengths), axis=-1)
    return lengths, valid


def _rs_words_compiled(
    fast: Any, x: FloatArray, y: FloatArray, phi: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """:func:`rs_words` by :func:`fleetplan.kernels.words.rs_words`."""
    n = x.shape[0]
    lengths = np.zeros((n, len(RS_STEER), 5))
    valid = np.empty((n, len(RS_STEER)), dtype=bool)
    fast.rs_words(
        *(np.ascontiguousarray(a, dtype=float) for a in (x, y, phi)),
        _ZERO,
        EDGE,
        lengths,
        valid,
    )
    return lengths, valid


@kernels.dispatch(_rs_words_compiled)
def rs_words(x: FloatArray, y: FloatArray, phi: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Signed segment lengths ``(N, W, 5)`` (unit radius) and validity ``(N, W)`` of every word.

    ``x``, ``y``, ``phi`` ``(N,)``: goals in the start's frame, lengths in turning radii; the
    words' steering is :data:`RS_STEER` ``(W, 5)``. All eight variants of all formulas are
    evaluated in one pass over ``(8, N)`` arrays.
    """
    c = _circles(x, y, phi)
    with np.errstate(invalid="ignore", divide="ignore"):
        words = [*_csc(c), *_ccc_cccc(c), *_ccsc_ccscc(c)]
    return _word_table(words, x.shape[0])
