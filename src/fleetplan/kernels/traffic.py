"""One free vehicle's particles against the vehicles already planned (search.cost's traffic
term): closest approach and separation deficit over sampled time intervals.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, clip01, maximum


def _interval_dev(cand_dev: FloatArray, p: int, j: int, chord: float) -> float:
    """Deviation bound of particle ``p``'s sample interval ``j`` (see traffic_intervals): the
    time chord plus the larger of its two samples' bounds; the chord alone once it holds still."""
    if j < cand_dev.shape[1] - 1:
        return chord + maximum(cand_dev[p, j], cand_dev[p, j + 1])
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
    """One free vehicle's particles against the planned ones (search.cost.FleetCost's traffic
    term).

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
            c_dev_max = maximum(c_dev_max, _interval_dev(cand_dev, p, j, chord))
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
                    tau = clip01(-(r0x * dx + r0y * dy) / dd) if dd > 0.0 else 0.0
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
