"""Every Dubins word to a batch of goals: the shortest paths of a car driving forward only.

The six words LSL, RSR, LSR, RSL, RLR, LRL (Shkel & Lumelsky, "Classification of the Dubins
set", RAS 34 (2001)). Unit turning radius; the start at the origin facing +x; the goal
``(x, y, phi)``. Segments as in :mod:`.segments`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fleetplan.routing.car.segments import EDGE, LEFT, RIGHT, STRAIGHT, TWO_PI, FloatArray

_L, _S, _R = LEFT, STRAIGHT, RIGHT

#: Steering of the six Dubins words ``(6, 3)``: LSL, RSR, LSR, RSL, RLR, LRL.
DUBINS_STEER = np.array(
    [[_L, _S, _L], [_R, _S, _R], [_L, _S, _R], [_R, _S, _L], [_R, _L, _R], [_L, _R, _L]]
)


def _mod(v: FloatArray) -> FloatArray:
    """Angles to ``[0, 2 pi)``, but an angle a rounding error short of 2 pi is 0: not a full
    loop."""
    m = np.mod(v, TWO_PI)
    return np.where(m > TWO_PI - 1e-9, m - TWO_PI, m)


def dubins_words(
    x: FloatArray, y: FloatArray, phi: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Segment lengths ``(N, 6, 3)`` (unit radius, all >= 0) and validity ``(N, 6)``.

    ``x``, ``y``, ``phi`` ``(N,)``: goals in the start's frame, lengths in turning radii; the
    words' steering is :data:`DUBINS_STEER`.
    """
    d = np.hypot(x, y)
    th = np.arctan2(y, x)
    a = np.mod(-th, TWO_PI)
    b = np.mod(phi - th, TWO_PI)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    out = np.zeros((x.shape[0], 6, 3))
    ok = np.zeros((x.shape[0], 6), dtype=bool)
    with np.errstate(invalid="ignore"):
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)  # LSL
        tmp = np.arctan2(cb - ca, d + sa - sb)
        out[:, 0] = np.stack([_mod(tmp - a), np.sqrt(np.maximum(p2, 0)), _mod(b - tmp)], -1)
        ok[:, 0] = p2 >= -EDGE
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)  # RSR
        tmp = np.arctan2(ca - cb, d - sa + sb)
        out[:, 1] = np.stack([_mod(a - tmp), np.sqrt(np.maximum(p2, 0)), _mod(tmp - b)], -1)
        ok[:, 1] = p2 >= -EDGE
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)  # LSR
        p = np.sqrt(np.maximum(p2, 0))
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        out[:, 2] = np.stack([_mod(tmp - a), p, _mod(tmp - b)], -1)
        ok[:, 2] = p2 >= -EDGE
        p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)  # RSL
        p = np.sqrt(np.maximum(p2, 0))
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        out[:, 3] = np.stack([_mod(a - tmp), p, _mod(b - tmp)], -1)
        ok[:, 3] = p2 >= -EDGE
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0  # RLR
        p = _mod(TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
        t = _mod(a - np.arctan2(ca - cb, d - sa + sb) + 0.5 * p)
        out[:, 4] = np.stack([t, p, _mod(a - b - t + p)], -1)
        ok[:, 4] = np.abs(c) <= 1.0 + EDGE
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0  # LRL
        p = _mod(TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
        t = _mod(-a - np.arctan2(ca - cb, d + sa - sb) + 0.5 * p)
        out[:, 5] = np.stack([t, p, _mod(b - a - t + p)], -1)
        ok[:, 5] = np.abs(c) <= 1.0 + EDGE
    return out, ok
