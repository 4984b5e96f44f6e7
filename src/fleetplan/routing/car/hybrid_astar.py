"""Hybrid A* for one car (Dolgov et al., "Path planning for autonomous vehicles in unknown
semi-structured environments", IJRR 2010).

A* over cells of ``(x, y, heading, direction)``, each cell keeping one continuous pose. Motion
primitives are arcs at exactly the planning radius and straight segments, forward and
(optionally) in reverse; a primitive blocked part of the way is tried at a third of its length,
which lets the car shuffle round in pockets narrower than a step. The heuristic is the largest
of the Euclidean distance, the Reeds-Shepp (or, forward only, the Dubins) length ignoring
obstacles, and a grid distance around the obstacles ignoring the heading
(:class:`.heuristic.GridDistance`), weighted by :data:`HEURISTIC_WEIGHT` for speed. Every few
expansions the current pose is joined to the goal by the cheapest obstacle-free word
(:meth:`.joins.WordJoins.cheapest`); such joins are the only way the search ends, so the route
ends exactly at the goal pose.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.routing.car.collision import SAMPLE_SPACING_M, Collider
from fleetplan.routing.car.dubins import dubins_words
from fleetplan.routing.car.heuristic import GridDistance
from fleetplan.routing.car.joins import WordJoins
from fleetplan.routing.car.reeds_shepp import rs_words
from fleetplan.routing.car.segments import (
    LEFT,
    RIGHT,
    STRAIGHT,
    TWO_PI,
    FloatArray,
    goal_in_start_frame,
    wrap_angle,
)

#: Heading bins of the search's cells (5 degrees each).
HEADING_BINS = 72
#: A primitive blocked on the way is tried at 1/this of its length.
SHORT_FRACTION_DEN = 3
#: Weight of the heuristic (weighted A*): far fewer cells are expanded than with weight 1, for
#: routes that cost a few per cent more at most on the benchmarks.
HEURISTIC_WEIGHT = 1.5
#: After the first route is found the search goes on for this many more expansions, or as
#: many as it took to find it if more, for a cheaper one.
EXTRA_EXPANSIONS = 100
# A small cost (m) for each change of steering: of equally long routes it prefers the one with
# fewer pieces, which the swarm then has fewer variables for.
_STEER_CHANGE_COST_M = 0.2

#: A search cell: x and y bins, heading bin, arriving direction.
Cell = tuple[int, int, int, int]
#: Words from a pose to the goal: lengths ``(W, k)`` (m), validity ``(W,)``.
Words = tuple[FloatArray, NDArray[np.bool_]]


class _Frontier:
    """The nodes of one run (a tree by ``parent``), its open heap and its closed cells.

    Per node: pose ``(3,)``, cost so far, arriving direction, steering of the last primitive,
    parent, motion from the parent (segments ``(S, 2)``) and the words from the pose to the
    goal, kept from the heuristic for the analytic expansion (None: a route's end).
    """

    def __init__(
        self, start: FloatArray, words: Words, f0: float, start_cell: Cell, stop_at: int
    ) -> None:
        self.poses: list[FloatArray] = [start]
        self.cost_g: list[float] = [0.0]
        self.arrive: list[int] = [0]
        self.steer_of: list[float] = [np.nan]
        self.parent: list[int] = [-1]
        self.motion: list[FloatArray] = [np.zeros((0, 2))]
        self.words: list[Words | None] = [words]
        self.heap: list[tuple[float, int, int]] = [(f0, 0, 0)]
        self.counter = 1
        self.best_g: dict[Cell, float] = {start_cell: 0.0}
        self.closed: set[Cell] = set()
        self.goal_node, self.best_total = -1, math.inf
        #: Expansions so far, and after how many the run stops (fewer once a route is found).
        self.expansions, self.stop_at = 0, stop_at

    def push(
        self,
        pose: FloatArray,
        g: float,
        arrive: int,
        steer: float,
        parent: int,
        motion: FloatArray,
        words: Words | None,
        f: float,
    ) -> int:
        """Adds a node, open with priority ``f``; its index."""
        self.poses.append(pose)
        self.cost_g.append(g)
        self.arrive.append(arrive)
        self.steer_of.append(steer)
        self.parent.append(parent)
        self.motion.append(motion)
        self.words.append(words)
        node = len(self.poses) - 1
        heapq.heappush(self.heap, (f, self.counter, node))
        self.counter += 1
        return node

    def segments_to(self, node: int) -> FloatArray:
        """Segments ``(S, 2)`` from the start to ``node``."""
        chain = []
        while node >= 0:
            chain.append(self.motion[node])
            node = self.parent[node]
        return np.concatenate(chain[::-1])


class Search:
    """Hybrid A* from pose ``start`` to ``goal`` (``(3,)`` each) on arcs of radius ``r`` (m).

    ``grid``: the heuristic's grid distance; ``resolution`` (m): the cells' size, primitives
    1.5 cells long; ``reverse``: whether reverse gear may be used; at most ``max_expansions``
    expanded cells. Cost: the length driven, times ``rev_pen`` in reverse, plus ``sw_pen`` (m)
    per change of direction. :meth:`run` returns the segments ``(S, 2)`` from start to goal.
    """

    def __init__(
        self,
        start: FloatArray,
        goal: FloatArray,
        r: float,
        collider: Collider,
        grid: GridDistance,
        resolution: float,
        reverse: bool,
        max_expansions: int,
        rev_pen: float,
        sw_pen: float,
    ) -> None:
        self.start, self.goal, self.r = start, goal, r
        self.collider, self.grid = collider, grid
        self.res = resolution
        self.reverse = reverse
        self.max_expansions = max_expansions
        self.rev_pen, self.sw_pen = rev_pen, sw_pen
        self.joins = WordJoins(r, reverse, collider, rev_pen, sw_pen)
        #: Counters of the last run: expanded cells, and at which expansion a route was first found.
        self.stats: dict[str, int] = {"expansions": 0, "first_route": -1}
        step = 1.5 * resolution
        dirs = (1, -1) if reverse else (1,)
        steers = (LEFT, STRAIGHT, RIGHT)
        self.prims = np.array([(k, d * step) for d in dirs for k in steers], dtype=float)
        # A primitive blocked part of the way may still be driven for its first third: in a
        # pocket narrower than a full step that is what lets the car turn round by shuffling.
        self.n_short = max(1, math.ceil(step / (SHORT_FRACTION_DEN * SAMPLE_SPACING_M)))
        n = SHORT_FRACTION_DEN * self.n_short
        f = np.arange(n + 1) / n
        k, s = self.prims[:, :1], self.prims[:, 1:]
        dth = k * s * f / r  # (P, n+1)
        chord = s * f * np.sinc(dth / TWO_PI)
        # Samples of every primitive in the frame of the pose it starts from.
        self.local_x = chord * np.cos(0.5 * dth)
        self.local_y = chord * np.sin(0.5 * dth)
        self.local_th = dth

    def words(self, poses: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Words from poses ``(N, 3)`` to the goal: lengths ``(N, W, k)`` (m), validity
        ``(N, W)``."""
        x, y, phi = goal_in_start_frame(poses, np.broadcast_to(self.goal, poses.shape), self.r)
        lengths, ok = (rs_words if self.reverse else dubins_words)(x, y, phi)
        return lengths * self.r, ok

    def heuristic(
        self, poses: FloatArray, lengths: FloatArray, ok: NDArray[np.bool_]
    ) -> FloatArray:
        """Estimates ``(N,)`` of the remaining length (m) from poses ``(N, 3)`` with words to the
        goal ``lengths`` ``(N, W, k)``: the largest of Euclid, the shortest word and the grid
        (the first two are lower bounds; the grid's guide can exceed the true length where it
        closes a passage narrower than a cell)."""
        g = self.goal
        euclid = np.hypot(poses[:, 0] - g[0], poses[:, 1] - g[1])
        word = np.where(ok, np.abs(lengths).sum(-1), np.inf).min(-1)
        return np.maximum(np.maximum(euclid, word), self.grid(poses[:, :2]))

    def shortcut(self, segments: FloatArray) -> FloatArray:
        """The route's segments ``(S, 2)`` with runs replaced by cheaper free words
        (:meth:`.joins.WordJoins.shortcut`)."""
        return self.joins.shortcut(self.start, segments)

    def key(self, x: float, y: float, th: float, direction: int) -> Cell:
        """The search cell of a pose reached driving ``direction`` (+1, -1; 0 at the start)."""
        return (
            math.floor(x / self.res),
            math.floor(y / self.res),
            round(th * (HEADING_BINS / TWO_PI)) % HEADING_BINS,
            direction,
        )

    def run(self) -> FloatArray | None:
        """The segments ``(S, 2)`` of the cheapest route found from start to goal, or None."""
        start, goal = self.start, self.goal
        if (
            np.allclose(start[:2], goal[:2], atol=1e-9, rtol=0)
            and abs(wrap_angle(goal[2] - start[2])) < 1e-9
        ):
            return np.zeros((0, 2))
        lengths0, ok0 = self.words(start[None])
        h0 = float(self.heuristic(start[None], lengths0, ok0)[0])
        if not np.isfinite(h0):
            return None
        words0, f0 = (lengths0[0], ok0[0]), HEURISTIC_WEIGHT * h0
        front = _Frontier(start, words0, f0, self.key(*start, 0), self.max_expansions)
        while front.heap:
            f, _, node = heapq.heappop(front.heap)
            if node == front.goal_node:
                return front.segments_to(node)
            if f >= front.best_total or node > 0 and front.words[node] is None:
                continue  # cannot improve on the route found, or a superseded route
            pose = front.poses[node]
            key = self.key(pose[0], pose[1], pose[2], front.arrive[node])
            if key in front.closed:
                continue
            front.closed.add(key)
            front.expansions += 1
            self.stats["expansions"] = front.expansions
            if front.expansions > min(self.max_expansions, front.stop_at):
                break
            self._join_to_goal(front, node, f)
            self._expand(front, node)
        if front.goal_node >= 0:
            return front.segments_to(front.goal_node)
        return None

    def _join_to_goal(self, front: _Frontier, node: int, f: float) -> None:
        """Analytic expansion of ``node`` (popped with priority ``f``): at every expansion near
        the goal, more rarely far away (a word from far off is rarely free, and trying one
        costs about as much as an expansion). A join cheaper than the route so far is a route."""
        g = front.cost_g[node]
        h_here = (f - g) / HEURISTIC_WEIGHT
        every = max(2, min(8, int(h_here / (3.0 * self.r))))
        if not (front.expansions % every == 0 or front.expansions == 1):
            return
        words = front.words[node]
        assert words is not None  # a route's end is never expanded
        found = self.joins.cheapest(front.poses[node], self.goal, front.arrive[node], words)
        if found is None or not (g + found[0] < front.best_total):
            return
        if front.goal_node < 0:
            self.stats["first_route"] = front.expansions
            # Improving on a first route pays only for so long.
            front.stop_at = front.expansions + max(EXTRA_EXPANSIONS, front.expansions)
        front.best_total = g + found[0]
        front.goal_node = front.push(
            self.goal, front.best_total, 0, np.nan, node, found[1], None, front.best_total
        )

    def _expand(self, front: _Frontier, node: int) -> None:
        """Opens the children of ``node``: every primitive clear all the way, or for its first
        :data:`SHORT_FRACTION_DEN`-th, into a cell not closed and not reached more cheaply."""
        pose, n_short, lth = front.poses[node], self.n_short, self.local_th
        c, s = math.cos(pose[2]), math.sin(pose[2])
        px = pose[0] + c * self.local_x - s * self.local_y
        py = pose[1] + s * self.local_x + c * self.local_y
        chords = self.collider.free_chords(np.stack([px, py], -1))  # (P, n)
        full = chords.all(axis=-1)
        short = ~full & chords[:, :n_short].all(axis=-1)
        idx = np.flatnonzero(full | short)
        if not idx.size:
            return
        end = np.where(full[idx], lth.shape[1] - 1, n_short)
        child = np.stack([px[idx, end], py[idx, end], pose[2] + lth[idx, end]], -1)
        lengths, wok = self.words(child)
        h = HEURISTIC_WEIGHT * self.heuristic(child, lengths, wok)
        for j, i in enumerate(idx):
            if not np.isfinite(h[j]):
                continue
            k, step = self.prims[i]
            if short[i]:
                step /= SHORT_FRACTION_DEN
            d = 1 if step > 0 else -1
            g_new = self._cost_to(front, node, k, step, d)
            ck = self.key(child[j, 0], child[j, 1], child[j, 2], d)
            if ck in front.closed or g_new >= front.best_g.get(ck, math.inf):
                continue
            front.best_g[ck] = g_new
            motion = np.array([[k, step]])
            front.push(
                child[j], g_new, d, k, node, motion, (lengths[j], wok[j]), g_new + float(h[j])
            )

    def _cost_to(self, front: _Frontier, node: int, k: float, step: float, d: int) -> float:
        """Cost so far after driving steer ``k``, signed ``step`` (m) in direction ``d`` from
        ``node``."""
        g_new = front.cost_g[node] + (self.rev_pen * -step if d < 0 else step)
        if front.arrive[node] != 0 and front.arrive[node] != d:
            g_new += self.sw_pen
        if front.steer_of[node] != k and not math.isnan(front.steer_of[node]):
            g_new += _STEER_CHANGE_COST_M
        return g_new
