"""Minimum-time profiles under box limits and their sampling at common times
(motion.profile.grid_profile and sample_grid_track).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, clip01, minimum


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
    """motion.profile.grid_profile without the friction ellipse, for ``R`` grids of ``M`` nodes.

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
            ceil2 = 0.0 if stop[i] else minimum(minimum(vmax2, radial), turning)
            run = minimum(run, ceil2 - two_a * s[r, i]) if i > 0 else ceil2 - two_a * s[r, i]
            fwd[i] = two_a * s[r, i] + run
        length = s[r, m - 1]
        for j in range(m):
            i = m - 1 - j
            back = length - s[r, i]
            term = fwd[i] - two_a * back
            run = minimum(run, term) if j > 0 else term
            v2 = minimum(fwd[i], two_a * back + run)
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
    local times ``local`` ``(R, K)`` (see motion.profile.sample_grid_track).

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
            frac = clip01(step / ds) if ds > 0.0 else 0.0
            if t <= 0.0:
                frac = 0.0
            pos[r, k, 0] = points[r, fi, 0] + frac * (points[r, fi + 1, 0] - points[r, fi, 0])
            pos[r, k, 1] = points[r, fi, 1] + frac * (points[r, fi + 1, 1] - points[r, fi, 1])
            dev[r, k] = 4.0 * frac * (1.0 - frac) * sagitta[r, fi]
