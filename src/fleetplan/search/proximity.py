"""Close approaches of sampled tracks: every pair's least distance, without testing every pair.

The final check needs, for every pair of vehicles, the least distance between their chords
(each vehicle moving linearly between samples) and where it falls, and the closest sampled
distance of the fleet. Testing every pair at every sample costs V^2 K: 45 000 pairs x 8700
samples at 300 vehicles, 40 s. Here the samples are cut into short blocks (at most
``FINE_SAMPLES`` intervals, about ``BLOCK_REACH_M`` of motion) and each vehicle's block into
its bounding box: two chords inside boxes ``d`` apart are at least ``d`` apart (a chord lies in
the convex hull of its ends). In each block the boxes are swept along one axis (sorted, each
paired only with those starting within its reach), and only the pairs whose boxes come within
reach are computed exactly. The result is the same, to the last bit, as testing every pair at
every sample: every value is computed by the same operations on the same samples, and a block
skipped cannot hold a pair's least gap nor the closest sampled distance (the reach is at least
the closest distance at the first and last sample).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.search.cost import interval_min_distance

__all__ = ["FINE_SAMPLES", "PairMiss", "Proximity", "block_width", "proximity"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Sample intervals per block at most (at dt = 0.01 s and 2 m/s: boxes about 0.3 m long).
FINE_SAMPLES = 16
#: A block spans at most about this much (m) of the fastest typical motion: on a coarse time
#: grid (a build short of time) blocks are fewer samples long, so that their boxes stay small.
BLOCK_REACH_M = 0.5
#: Box distances are rounded; a box this much (m) beyond reach is still tested exactly.
SLACK_M = 1e-6


@dataclass(frozen=True)
class PairMiss:
    """Pair (i, j), i < j, whose least ``gap`` (m, negative: too close) is at interval ``k``
    (between samples k and k + 1), where the chords come ``distance`` m apart (less the two
    vehicles' deviation bounds from their chords)."""

    i: int
    j: int
    k: int
    distance: float
    gap: float


@dataclass(frozen=True)
class Proximity:
    """The pairs closer than required, by (i, j), and the closest sampled distance (m)."""

    misses: tuple[PairMiss, ...]
    closest: float


@dataclass(frozen=True)
class _Boxes:
    """Per vehicle and block the bounding box of its samples: ``lo``, ``hi`` ``(V, B, 2)``."""

    lo: FloatArray
    hi: FloatArray

    @classmethod
    def of(cls, pos: FloatArray, width: int) -> _Boxes:
        """Fine boxes of ``pos`` ``(V, K, 2)``, K >= 2: block b covers samples b*width up to
        (b + 1)*width inclusive (the last one up to K - 1)."""
        k = pos.shape[1]
        starts = np.arange(0, k - 1, width)
        lo = np.minimum.reduceat(pos, starts, axis=1)
        hi = np.maximum.reduceat(pos, starts, axis=1)
        # reduceat stops before the next start; a block's last sample is the next one's first.
        lo[:, :-1] = np.minimum(lo[:, :-1], pos[:, starts[1:]])
        hi[:, :-1] = np.maximum(hi[:, :-1], pos[:, starts[1:]])
        return cls(lo, hi)


def _box_distance(
    lo_a: FloatArray, hi_a: FloatArray, lo_b: FloatArray, hi_b: FloatArray
) -> FloatArray:
    """Least distance (m) between boxes ``(..., 2)`` (0 when they overlap)."""
    gap = np.maximum(np.maximum(lo_b - hi_a, lo_a - hi_b), 0.0)
    return np.sqrt((gap * gap).sum(axis=-1))


def proximity(pos: FloatArray, required: FloatArray, deviation: FloatArray) -> Proximity:
    """Every pair of ``pos`` ``(V, K, 2)`` whose chords come closer than ``required``
    ``(V, V)`` plus each one's ``deviation`` ``(V,)`` (m), and the closest sampled distance
    (inf for fewer than two vehicles); see the module docstring."""
    v, k = pos.shape[:2]
    if v < 2:
        return Proximity((), float("inf"))
    upper = np.triu(np.ones((v, v), dtype=bool), k=1)
    if k < 2:
        return Proximity((), _nan_min(_sample_distances(pos, 0)[upper]))
    width = block_width(pos)
    fine = _Boxes.of(pos, width)
    # The closest sampled distance is at most that at the first (or the last) sample.
    sampled = min(_nan_min(_sample_distances(pos, s)[upper]) for s in (0, k - 1))
    reach = np.maximum(required + deviation[:, None] + deviation[None, :], sampled) + SLACK_M
    widest = float(np.max(reach[upper]))
    found: list[_Near] = []
    for b in range(fine.lo.shape[1]):
        ii, jj = _swept_pairs(fine.lo[:, b], fine.hi[:, b], widest)
        if ii.size:
            far = _box_distance(fine.lo[ii, b], fine.hi[ii, b], fine.lo[jj, b], fine.hi[jj, b])
            near = ~(far >= reach[ii, jj])  # NaN boxes are tested, never skipped
            if near.any():
                pairs = (ii[near], jj[near])
                found.append(_near_in(pos, pairs, b * width, width, required, deviation))
    return _gather(found, sampled)


def _swept_pairs(lo: FloatArray, hi: FloatArray, reach: float) -> tuple[IntArray, IntArray]:
    """Pairs (i < j) of boxes ``lo``, ``hi`` ``(V, 2)`` that overlap, grown by ``reach`` (m),
    along the axis their centres spread most on (sort and sweep); a box with NaN pairs with
    all."""
    v = lo.shape[0]
    bad = np.isnan(lo).any(axis=1) | np.isnan(hi).any(axis=1)
    spread = np.nanmax(hi, axis=0) - np.nanmin(lo, axis=0) if not bad.all() else np.zeros(2)
    axis = int(np.argmax(spread))
    order = np.argsort(lo[:, axis], kind="stable")
    first = lo[order, axis]
    ends = np.searchsorted(first, hi[order, axis] + reach, side="right")  # (V,)
    begins = np.arange(1, v + 1)
    counts = np.maximum(ends - begins, 0)
    a = np.repeat(np.arange(v), counts)
    b = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + begins[a]
    i, j = order[a], order[b]
    if bad.any():
        odd = np.flatnonzero(bad)
        i = np.concatenate([i, np.repeat(odd, v)])
        j = np.concatenate([j, np.tile(np.arange(v), odd.size)])
    lo_ij, hi_ij = np.minimum(i, j), np.maximum(i, j)
    keep = lo_ij < hi_ij
    if bad.any():  # pairs listed twice
        pairs = np.unique(np.stack([lo_ij[keep], hi_ij[keep]]), axis=1)
        return pairs[0], pairs[1]
    return lo_ij[keep], hi_ij[keep]


@dataclass(frozen=True)
class _Near:
    """Exact results of some fine blocks: the intervals of negative gap (pairs ``i``, ``j``,
    interval ``k``, ``distance``, ``gap``, all ``(M,)``) and the closest sampled distance."""

    i: IntArray
    j: IntArray
    k: IntArray
    distance: FloatArray
    gap: FloatArray
    closest: float


def block_width(pos: FloatArray) -> int:
    """Sample intervals per block of ``pos`` ``(V, K, 2)``: ``FINE_SAMPLES``, or fewer when
    the median vehicle's longest step would carry it over ``BLOCK_REACH_M`` in a block."""
    head = pos[:, : 4 * 1024 + 1]  # enough steps to tell, without a copy of every track
    steps = np.linalg.norm(np.diff(head, axis=1), axis=-1)  # (V, <= 4096)
    with np.errstate(invalid="ignore"):
        step = float(np.nanmedian(np.nanmax(steps, axis=1))) if steps.size else 0.0
    if not step > 0.0:
        return FINE_SAMPLES
    return int(np.clip(BLOCK_REACH_M // step, 1, FINE_SAMPLES))


def _near_in(
    pos: FloatArray,
    pairs: tuple[IntArray, IntArray],
    first: int,
    width: int,
    required: FloatArray,
    deviation: FloatArray,
) -> _Near:
    """``pairs`` (``(M,)`` each) exactly, in the block of ``width`` intervals from sample
    ``first``."""
    pi, pj = pairs
    last = pos.shape[1] - 1
    idx = np.minimum(first + np.arange(width + 1), last)  # (F + 1,)
    rel = pos[pi[:, None], idx] - pos[pj[:, None], idx]  # (M, F + 1, 2)
    interval = first + np.arange(width)  # (F,)
    # The same operations, in the same order, as on a pair's whole track (see build).
    distance = interval_min_distance(rel) - deviation[pi][:, None] - deviation[pj][:, None]
    gap = distance - required[pi, pj][:, None]
    m, q = np.nonzero((gap < -1e-9) & (interval < last))
    return _Near(
        pi[m],
        pj[m],
        interval[q],
        distance[m, q],
        gap[m, q],
        _nan_min(np.linalg.norm(rel, axis=-1)),
    )


def _gather(found: list[_Near], sampled: float) -> Proximity:
    """Each pair's least gap (the earliest interval of it) from the blocks ``found``."""
    closest = min([sampled, *(f.closest for f in found)])
    if not found:
        return Proximity((), closest)
    i, j, k, distance, gap = (
        np.concatenate([getattr(f, name) for f in found])
        for name in ("i", "j", "k", "distance", "gap")
    )
    order = np.lexsort((k, gap, j, i))
    first = order[np.unique(np.stack([i[order], j[order]]), axis=1, return_index=True)[1]]
    misses = tuple(
        PairMiss(int(i[m]), int(j[m]), int(k[m]), float(distance[m]), float(gap[m])) for m in first
    )
    return Proximity(misses, closest)


def _sample_distances(pos: FloatArray, s: int) -> FloatArray:
    """Distances (m) of every pair at sample ``s``: ``(V, V)``."""
    return np.linalg.norm(pos[:, None, s] - pos[None, :, s], axis=-1)


def _nan_min(values: FloatArray) -> float:
    """The least of ``values``, NaN ignored; inf when there is none."""
    finite = values[~np.isnan(values)]
    return float(finite.min()) if finite.size else float("inf")
