"""Many velocity profiles sampled on one common time grid at once.

:meth:`fleetplan.motion.profile.VelocityProfile.sample` samples one vehicle at a time, at about
0.3 ms a vehicle whatever the number of samples: a third of a second at 1000 vehicles, more
than a build after an interrupt can spend. Here every profile's nodes are concatenated and
gathered with one index per sample; only the two binary searches per vehicle stay in a loop
(a few microseconds each). The operations are those of ``VelocityProfile.sample`` (s(t) of the
piecewise-quadratic profile, the cubic Hermite u(s) on the timing grid, the curve's point and
derivatives there, through the profile's geometry grid when it has one). A profile that cannot
be driven (infinite duration) is sampled on its own, as is every profile of a long grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.bezier import power_coefficients
from fleetplan.motion.profile import TrajectorySample, VelocityProfile, hermite_parameter

__all__ = ["BATCH_SAMPLES_MAX", "sample_profiles"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Past this many samples per vehicle the gathers outweigh the calls they save (1000 vehicles:
#: 4x faster at 100 samples, slower at 1000), and each vehicle is sampled on its own.
BATCH_SAMPLES_MAX = 400


@dataclass(frozen=True)
class _Ends:
    """Grids of ``sizes`` ``(V,)`` nodes laid end to end: each one's first node ``node0`` and
    first interval ``step0`` ``(V,)`` in the concatenated node and interval arrays."""

    size: IntArray
    node0: IntArray
    step0: IntArray

    @classmethod
    def of(cls, sizes: Sequence[int]) -> _Ends:
        size = np.asarray(sizes, dtype=np.intp)
        node0 = np.concatenate([[0], np.cumsum(size)[:-1]]).astype(np.intp)
        return cls(size, node0, node0 - np.arange(size.size, dtype=np.intp))

    def interval(self, grids: Sequence[FloatArray], values: FloatArray) -> tuple[IntArray, ...]:
        """Per row r of ``values`` ``(V, K)`` the interval of ``grids[r]`` holding each value,
        clipped to the first and last as in ``VelocityProfile``: as node and interval indices
        into the concatenated arrays."""
        idx = np.empty(values.shape, dtype=np.intp)
        for r, grid in enumerate(grids):
            idx[r] = np.searchsorted(grid, values[r], side="right")
        idx = np.clip(idx - 1, 0, (self.size - 2)[:, None])
        return idx + self.node0[:, None], idx + self.step0[:, None]


@dataclass(frozen=True)
class _Nodes:
    """The profiles end to end: the timing grids' ``t``, ``s``, ``v`` (nodes) and ``a``
    (intervals), laid out by ``timing``; the geometry grids' (each profile's ``geometry``, or
    its timing grid) ``gs`` (nodes), ``piece``, ``u0``, ``u1`` (intervals), laid out by
    ``geo``; the paths' power coefficients ``(sum pieces, 4, 2)``, piece directions and each
    path's first piece ``piece0`` ``(V,)``."""

    t: FloatArray
    s: FloatArray
    v: FloatArray
    a: FloatArray
    timing: _Ends
    gs: FloatArray
    piece: IntArray
    u0: FloatArray
    u1: FloatArray
    geo: _Ends
    coefficients: FloatArray
    direction: FloatArray
    piece0: IntArray

    @classmethod
    def of(cls, profiles: Sequence[VelocityProfile]) -> _Nodes:
        geos = [p.grid if p.geometry is None else p.geometry for p in profiles]
        pieces = np.array([p.path.pieces for p in profiles], dtype=np.intp)
        return cls(
            np.concatenate([p.t for p in profiles]),
            np.concatenate([p.grid.s for p in profiles]),
            np.concatenate([p.v for p in profiles]),
            np.concatenate([p.a for p in profiles]),
            _Ends.of([p.t.size for p in profiles]),
            np.concatenate([g.s for g in geos]),
            np.concatenate([g.piece for g in geos]).astype(np.intp),
            np.concatenate([g.u0 for g in geos]),
            np.concatenate([g.u1 for g in geos]),
            _Ends.of([g.s.size for g in geos]),
            np.concatenate([power_coefficients(p.path.segments) for p in profiles]),
            np.concatenate([np.asarray(p.path.directions, dtype=float) for p in profiles]),
            np.concatenate([[0], np.cumsum(pieces)[:-1]]).astype(np.intp),
        )


def _evaluate(c: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Point and u-derivatives ``(V, K, 2)`` of power coefficients ``c`` ``(V, K, 4, 2)`` at
    ``u`` ``(V, K)`` (the operations of ``BezierPath.evaluate``)."""
    w = u[..., None]
    p = c[..., 0, :] + w * (c[..., 1, :] + w * (c[..., 2, :] + w * c[..., 3, :]))
    d1 = c[..., 1, :] + w * (2.0 * c[..., 2, :] + 3.0 * w * c[..., 3, :])
    d2 = 2.0 * c[..., 2, :] + 6.0 * w * c[..., 3, :]
    return p, d1, d2


def sample_profiles(
    profiles: Sequence[VelocityProfile], t: FloatArray, delay: FloatArray, scale: FloatArray
) -> list[TrajectorySample]:
    """``profiles[r].sample(t, delay=delay[r], scale=scale[r])`` for every r: times ``t``
    ``(K,)``, ``delay`` and ``scale`` ``(V,)``; see the module docstring."""
    batchable = all(np.isfinite(p.duration) for p in profiles)
    if not batchable or len(profiles) < 2 or not 2 <= t.size <= BATCH_SAMPLES_MAX:
        return [p.sample(t, delay=d, scale=f) for p, d, f in zip(profiles, delay, scale)]
    nodes = _Nodes.of(profiles)
    local = scale[:, None] * (t[None, :] - delay[:, None])  # (V, K)
    s, v, a = _arc_length_at(nodes, [p.t for p in profiles], local)
    v, a = v * scale[:, None], a * (scale**2)[:, None]
    geos = [p.grid if p.geometry is None else p.geometry for p in profiles]
    piece, u = _locate(nodes, [g.s for g in geos], s)
    p, d1, d2 = _evaluate(nodes.coefficients[piece], u)
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    sp2 = (d1 * d1).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(sp2 > 1e-24, cross / sp2**1.5, 0.0)
    direction = nodes.direction[piece]
    heading = np.arctan2(d1[..., 1], d1[..., 0]) + np.where(direction < 0, np.pi, 0.0)
    heading = np.mod(heading + np.pi, 2.0 * np.pi) - np.pi
    dv, da, ar = direction * v, direction * a, v * v * kappa
    return [
        TrajectorySample(t, s[r], p[r], heading[r], dv[r], da[r], ar[r])
        for r in range(len(profiles))
    ]


def _arc_length_at(
    nodes: _Nodes, times: Sequence[FloatArray], local: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """s(t), v(t) >= 0 and a_t(t) ``(V, K)`` at each profile's own times ``local`` (at rest
    before 0 and after its duration), as ``VelocityProfile.arc_length_at``."""
    n, q = nodes.timing.interval(times, local)
    tau = np.clip(local - nodes.t[n], 0.0, nodes.t[n + 1] - nodes.t[n])
    a = nodes.a[q]
    s = nodes.s[n] + nodes.v[n] * tau + 0.5 * a * tau**2
    v = nodes.v[n] + a * tau
    last = nodes.timing.node0 + nodes.timing.size - 1
    duration, length = nodes.t[last][:, None], nodes.s[last][:, None]
    moving = (local > 0.0) & (local < duration)
    s = np.where(local >= duration, length, np.where(local <= 0.0, 0.0, s))
    return s, np.where(moving, np.clip(v, 0.0, None), 0.0), np.where(moving, a, 0.0)


def _locate(
    nodes: _Nodes, grids: Sequence[FloatArray], s: FloatArray
) -> tuple[IntArray, FloatArray]:
    """The global piece index and curve parameter u ``(V, K)`` at arc lengths ``s`` (the cubic
    Hermite u(s) of ``VelocityProfile.locate``, du/ds = 1/|B'(u)| at both interval ends)."""
    n, q = nodes.geo.interval(grids, s)
    piece = nodes.piece[q] + nodes.piece0[:, None]
    u0, u1 = nodes.u0[q], nodes.u1[q]
    h = nodes.gs[n + 1] - nodes.gs[n]
    c = nodes.coefficients[piece]
    _, d0, _ = _evaluate(c, u0)
    _, d1, _ = _evaluate(c, u1)
    return piece, hermite_parameter(s, nodes.gs[n], h, u0, u1, d0, d1)
