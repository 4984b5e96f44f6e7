"""Joining poses by single collision-free path words, priced as the search prices driving.

Two uses: the search's *analytic expansion* (Dolgov et al. 2010: every few expansions the
current pose is joined to the goal by the cheapest free word, the only way a search ends, so a
route ends exactly at the goal pose), and the *shortcut* afterwards, which replaces runs of the
route by single words where that is no dearer and so removes the lattice's zig-zags.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fleetplan.routing.car.collision import SAMPLE_SPACING_M, Collider
from fleetplan.routing.car.dubins import DUBINS_STEER, dubins_words
from fleetplan.routing.car.pieces import SHORT_PIECE_M
from fleetplan.routing.car.reeds_shepp import RS_STEER, rs_words
from fleetplan.routing.car.segments import (
    NOISE_M,
    FloatArray,
    goal_in_start_frame,
    sample_paths,
    segment_poses,
)

#: Extra cost (m) of each segment of a word shorter than ``pieces.SHORT_PIECE_M``: such
#: segments make pieces too short for a cubic, so words with them are rare.
SHORT_SEGMENT_COST_M = 1.0
# Analytic expansion: the cheapest few words are tried for collisions, no more.
_WORDS_TRIED = 4


def word_costs(
    lengths: FloatArray,
    ok: NDArray[np.bool_],
    arrival: ArrayLike,
    rev_pen: float,
    sw_pen: float,
    exit_dir: ArrayLike = 0,
) -> FloatArray:
    """Search cost (m) of words ``lengths`` ``(..., W, k)`` valid where ``ok`` ``(..., W)``.

    The length driven, times ``rev_pen`` in reverse. The car arrives driving ``arrival`` and
    leaves driving ``exit_dir`` (``(...)`` or scalars, 0: at rest); every change of direction
    on the way costs ``sw_pen`` (m). Invalid words: inf. Returns ``(..., W)``.
    """
    a = np.abs(lengths)
    sign = np.sign(lengths) * (a > NOISE_M)
    cost = np.where(lengths < 0.0, rev_pen * a, a).sum(-1)
    cost += SHORT_SEGMENT_COST_M * ((a > NOISE_M) & (a < SHORT_PIECE_M)).sum(-1)
    last = np.broadcast_to(np.asarray(arrival, dtype=float)[..., None], cost.shape)
    switches = np.zeros(cost.shape)
    for j in range(lengths.shape[-1]):
        s = sign[..., j]
        switches += (s != 0) & (last != 0) & (s != last)
        last = np.where(s != 0, s, last)
    ex = np.asarray(exit_dir, dtype=float)[..., None]
    switches += (ex != 0) & (last != 0) & (ex != last)
    return np.where(ok, cost + sw_pen * switches, np.inf)


def candidate_words(
    x: FloatArray, y: FloatArray, phi: FloatArray, reverse: bool, rs: tuple[FloatArray, Any] | None
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.int_]]:
    """Words worth trying to goals ``(N,)`` in the start frame (unit radius): lengths
    ``(N, W, 5)``, validity ``(N, W)``, steering ``(W, 5)``.

    With reverse gear: the Reeds-Shepp words (``rs``, if already computed) and the Dubins
    words driven all forward or all in reverse; a forward C C C is never a shortest
    Reeds-Shepp word, but without a cusp it can be the cheapest. Forward only: Dubins.
    """
    if not reverse:
        dl, dok = dubins_words(x, y, phi)
        return np.pad(dl, ((0, 0), (0, 0), (0, 2))), dok, np.pad(DUBINS_STEER, ((0, 0), (0, 2)))
    lengths, ok = rs if rs is not None else rs_words(x, y, phi)
    n = x.shape[0]
    # All in reverse = the time flip of a forward word: goal (-x, y, -phi), lengths negated.
    dl, dok = dubins_words(np.r_[x, -x], np.r_[y, y], np.r_[phi, -phi])
    extra = np.zeros((n, 12, 5))
    extra[:, :6, :3], extra[:, 6:, :3] = dl[:n], -dl[n:]
    steer = np.pad(DUBINS_STEER, ((0, 0), (0, 2)))
    return (
        np.concatenate([lengths, extra], axis=1),
        np.concatenate([ok, dok[:n], dok[n:]], axis=1),
        np.concatenate([RS_STEER, steer, steer]),
    )


class _Driven(NamedTuple):
    """Prefix sums of a route's segments ``(S,)`` as driven: direction of each, cost (length,
    reverse penalty) up to each ``(S+1,)``, whether a direction switch comes before each, and the
    switches up to each."""

    dirs: FloatArray
    cum: FloatArray
    switch: FloatArray
    cum_sw: FloatArray


@dataclass(frozen=True)
class WordJoins:
    """Joins by single words on arcs of radius ``r`` (m), Reeds-Shepp and Dubins with
    ``reverse`` gear, else Dubins, clear by ``collider``, costed with ``rev_pen`` (factor in
    reverse) and ``sw_pen`` (m per change of direction)."""

    r: float
    reverse: bool
    collider: Collider
    rev_pen: float
    sw_pen: float

    def cheapest(
        self,
        pose: FloatArray,
        goal: FloatArray,
        arrival: int,
        rs: tuple[FloatArray, NDArray[np.bool_]],
    ) -> tuple[float, FloatArray] | None:
        """The cheapest collision-free word from ``pose`` ``(3,)`` to ``goal`` ``(3,)``, arriving
        at ``pose`` driving ``arrival``: (cost, segments ``(S, 2)``), or None.

        ``rs``: the Reeds-Shepp (or Dubins) words from ``pose``, lengths ``(W, k)`` in m and
        validity ``(W,)``, as the heuristic computed them.
        """
        x, y, phi = goal_in_start_frame(pose[None], goal[None], self.r)
        cached = (rs[0][None] / self.r, rs[1][None]) if self.reverse else None
        lengths, ok, steer = candidate_words(x, y, phi, self.reverse, cached)
        lengths, ok = lengths[0] * self.r, ok[0]
        cost = word_costs(lengths, ok, arrival, self.rev_pen, self.sw_pen)
        order = np.argsort(cost, kind="stable")[:_WORDS_TRIED]
        order = order[np.isfinite(cost[order])]
        if not order.size:
            return None
        pts = sample_paths(pose, steer[order], lengths[order], self.r, SAMPLE_SPACING_M)
        free = self.collider.free(pts)
        if not free.any():
            return None
        w = order[int(np.argmax(free))]  # the cheapest free one: order is sorted by cost
        keep = np.abs(lengths[w]) > NOISE_M
        return float(cost[w]), np.stack([steer[w][keep].astype(float), lengths[w][keep]], -1)

    def shortcut(self, start: FloatArray, segments: FloatArray) -> FloatArray:
        """Segments ``(S, 2)`` from ``start`` ``(3,)`` with runs of them replaced by cheaper
        collision-free words.

        Greedy from the start: from each kept pose, the farthest later pose that one free word
        reaches at less cost (length, reverse and switch penalties) than the segments between
        them replaces those. This removes the lattice's zig-zags; the end poses are unchanged.
        """
        poses = segment_poses(start, segments, self.r)
        dirs = np.sign(segments[:, 1])
        base = np.where(dirs < 0, self.rev_pen, 1.0) * np.abs(segments[:, 1])
        switch = np.r_[0.0, dirs[1:] != dirs[:-1]]  # switch[m]: before segment m
        driven = _Driven(dirs, np.r_[0.0, np.cumsum(base)], switch, np.cumsum(switch))
        out: list[FloatArray] = []
        i, n_seg, arrival = 0, len(segments), 0.0
        while i < n_seg:
            best = self._farthest_jump(poses, driven, i, arrival)
            if best is None:
                out.append(segments[i : i + 1])
                arrival = dirs[i]
                i += 1
            else:
                out.append(best[1].astype(float))
                moving = best[1][:, 1]
                arrival = float(np.sign(moving[-1])) if moving.size else arrival
                i = best[0]
        return np.concatenate(out) if out else segments

    def _farthest_jump(
        self, poses: FloatArray, driven: _Driven, i: int, arrival: float
    ) -> tuple[int, FloatArray] | None:
        """From ``poses[i]`` (``poses`` ``(S+1, 3)``), arriving driving ``arrival``: the farthest
        later pose ``j > i + 1`` one free word reaches at less cost than the route's segments
        ``i .. j-1``, and that word's segments ``(k, 2)``; or None."""
        n_seg = len(driven.dirs)
        j = np.arange(i + 2, n_seg + 1)  # candidate end poses
        if not j.size:
            return None
        now = self._cost_now(driven, i, j, arrival)
        exit_dir = np.where(j < n_seg, driven.dirs[np.minimum(j, n_seg - 1)], 0.0)
        x, y, phi = goal_in_start_frame(np.broadcast_to(poses[i], (j.size, 3)), poses[j], self.r)
        lengths, ok, steer = candidate_words(x, y, phi, self.reverse, None)
        lengths = lengths * self.r
        cost = word_costs(lengths, ok, arrival, self.rev_pen, self.sw_pen, exit_dir)
        w = np.argmin(cost, axis=-1)  # (J,) the cheapest word to each pose
        c = cost[np.arange(j.size), w]
        good = np.flatnonzero(c <= now - 1e-9)
        if not good.size:
            return None
        lw = lengths[good, w[good]]
        pts = sample_paths(poses[i], steer[w[good]], lw, self.r, SAMPLE_SPACING_M)
        free = self.collider.free(pts)
        if not free.any():
            return None
        g = good[np.flatnonzero(free)[-1]]  # the farthest pose reached
        keep = np.abs(lengths[g, w[g]]) > NOISE_M
        return int(j[g]), np.stack([steer[w[g]][keep], lengths[g, w[g]][keep]], -1)

    def _cost_now(self, driven: _Driven, i: int, j: NDArray[np.intp], arrival: float) -> FloatArray:
        """Cost ``(J,)`` of the segments i .. j-1 as driven now, with the switches into and out
        of them."""
        n_seg = len(driven.dirs)
        inner = driven.cum_sw[j - 1] - driven.cum_sw[i]
        into = float(arrival != 0 and arrival != driven.dirs[i])
        out_sw = np.where(j < n_seg, driven.switch[np.minimum(j, n_seg - 1)], 0.0)
        return driven.cum[j] - driven.cum[i] + self.sw_pen * (inner + into + out_sw)
