"""Closest approach in continuous time, shared by the separation and the obstacle checks.

Between two samples each vehicle is taken to move along the chord; the closest approach of the
relative chord motion is a closed form (a quadratic in the interval fraction).  A trajectory with
``|a| <= a_max`` deviates from its chord by at most ``a_max h^2 / 8``, so subtracting that bound
(``a_max = hypot(a_t_max, a_r_max)``) gives a guaranteed lower bound on the true distance, provided
the acceleration limits hold (which the acceleration checks verify).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fleetplan.model.scenario import Limits
from fleetplan.verification.vectors import norm

__all__ = ["Closest", "closest_over_intervals", "max_acceleration"]

_PAIR_BUDGET = 1_000_000  # (items x samples) per chunk: ~100 MB of temporaries at most


def max_acceleration(limits: Limits) -> float:
    """Largest acceleration magnitude the limits allow (conservative for the ellipse), m/s^2."""
    return math.hypot(float(limits.a_t_max), float(limits.a_r_max))


@dataclass(frozen=True)
class Closest:
    """Per item (pair, or vehicle x obstacle): closest approach over all samples and intervals."""

    sampled: np.ndarray  # (n_items,) min distance at the samples, m
    sampled_k: np.ndarray  # (n_items,) index of that sample
    bound: np.ndarray  # (n_items,) min over intervals of chord distance minus deviation bound, m
    bound_k: np.ndarray  # (n_items,) interval index of that minimum
    bound_s: np.ndarray  # (n_items,) fraction of the interval in [0, 1] where it occurs


def closest_over_intervals(
    relative: Callable[[np.ndarray], np.ndarray],
    n_items: int,
    h: np.ndarray,
    dev: np.ndarray,
) -> Closest:
    """Closest approach of relative motions, linear between samples.

    ``relative(idx)`` returns the relative positions of items ``idx`` at every sample, shape
    ``(len(idx), K, 2)``; ``h`` ``(K-1,)`` are the steps and ``dev`` ``(n_items,)`` the
    chord-deviation coefficient subtracted as ``dev * h^2``.  Over an interval the relative
    position is ``D(s) = D0 + s E``, ``s`` in [0, 1], whose norm is smallest at
    ``s* = clip(-D0.E / E.E, 0, 1)``.  Items are processed in chunks of ``_PAIR_BUDGET`` elements.
    """
    K = h.size + 1
    step = max(1, _PAIR_BUDGET // K)
    sampled = np.empty(n_items)
    sampled_k = np.empty(n_items, dtype=int)
    bound = np.empty(n_items)
    bound_k = np.empty(n_items, dtype=int)
    bound_s = np.empty(n_items)
    for lo in range(0, n_items, step):
        idx = np.arange(lo, min(lo + step, n_items))
        rows = np.arange(idx.size)
        D = relative(idx)  # (c, K, 2)
        dist = norm(D)  # (c, K)
        k = np.argmin(dist, axis=1)
        sampled[idx], sampled_k[idx] = dist[rows, k], k
        D0 = D[:, :-1]
        E = D[:, 1:] - D0  # (c, K-1, 2)
        ee = np.einsum("ckj,ckj->ck", E, E)
        de = np.einsum("ckj,ckj->ck", D0, E)
        s = np.clip(np.divide(-de, ee, out=np.zeros_like(ee), where=ee > 0), 0.0, 1.0)
        closest = norm(D0 + E * s[..., None]) - dev[idx, None] * h[None, :] ** 2
        kb = np.argmin(closest, axis=1)
        bound[idx], bound_k[idx], bound_s[idx] = closest[rows, kb], kb, s[rows, kb]
    return Closest(sampled, sampled_k, bound, bound_k, bound_s)
