"""Scalar helpers the kernels share: numpy's NaN rules spelled out for numba, and the
distance from a segment to a point.

numba's ``min`` / ``max`` drop a NaN where ``np.minimum`` / ``np.maximum`` keep it; the kernels
must give the numpy reference's results bit for bit, NaN included.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def clip01(x: float) -> float:
    """np.clip(x, 0, 1), NaN kept (numba's min/max would drop it)."""
    if math.isnan(x):
        return x
    return 0.0 if x < 0.0 else (min(x, 1.0))


def maximum(a: float, b: float) -> float:
    """np.maximum: NaN wins."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return max(a, b)


def minimum(a: float, b: float) -> float:
    """np.minimum: NaN wins."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return min(a, b)


def segment_distance(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """Distance from the segment [a, b] to the point c (as
    geometry.obstacles.segment_point_distance)."""
    abx, aby = bx - ax, by - ay
    denom = abx * abx + aby * aby
    t = ((cx - ax) * abx + (cy - ay) * aby) / denom if denom > 0.0 else 0.0
    t = clip01(t)
    dx = cx - (ax + t * abx)
    dy = cy - (ay + t * aby)
    return math.sqrt(dx * dx + dy * dy)
