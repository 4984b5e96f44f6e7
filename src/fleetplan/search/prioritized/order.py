"""The planning order, and how it changes after a round in which vehicles failed.

The vehicle parked on others' way goes first, the one whose goal is on others' way last; then
the longest time alone first (it has the least slack, and the makespan is at least its time);
ties by id. When a vehicle finds no feasible plan, it moves to just before the first planned
vehicle in its way (:func:`reorder`; the front when none was).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext

FloatArray = NDArray[np.float64]


def priority_order(
    ids: Sequence[str], solo_time: FloatArray, blocking: FloatArray | None = None
) -> list[int]:
    """Vehicles in planning order.

    ``blocking[i]`` (default 0) counts how many other vehicles' paths alone pass near vehicle
    i's start minus how many pass near its goal: a vehicle parked on others' way should leave
    first, one whose goal is on others' way should arrive last. Then the longest time alone
    first (least slack); ties by id, so the order is reproducible.
    """
    b = np.zeros(len(ids)) if blocking is None else np.asarray(blocking, dtype=float)
    return sorted(range(len(ids)), key=lambda i: (-float(b[i]), -float(solo_time[i]), ids[i]))


def blocking_scores(ctx: SearchContext, alone: Candidate) -> FloatArray:
    """Per vehicle ``(V,)``: paths alone (``alone``) of others near its start minus paths of
    others near its goal (one path against every start and goal at once: V passes, not V^2)."""
    problem = ctx.problem
    n = problem.size
    starts = np.asarray(problem.starts[:, :2], dtype=float)  # (V, 2)
    goals = np.asarray(problem.goals[:, :2], dtype=float)
    score = np.zeros(n)
    for j in range(n):
        if ctx.should_stop():
            break  # out of time: the order by time alone (see priority_order)
        pts = ctx.track(j, alone.encodings[j], alone.xs[j]).grid.points[0]  # (N, 2)
        reach = problem.separation[:, j]  # (V,)
        near_start = np.linalg.norm(pts[:, None] - starts[None], axis=-1).min(axis=0) < reach
        near_goal = np.linalg.norm(pts[:, None] - goals[None], axis=-1).min(axis=0) < reach
        near_start[j] = near_goal[j] = False
        score += near_start.astype(float) - near_goal.astype(float)
    return score


def reorder(
    order: Sequence[int], failures: Sequence[int], blockers: Mapping[int, Sequence[int]]
) -> list[int]:
    """``order`` with each failed vehicle moved to just before the earliest vehicle in its way
    that was planned before it (to the front when none was: it met only parked ones, or none)."""
    new = list(order)
    for j in failures:
        ahead = [b for b in blockers.get(j, []) if new.index(b) < new.index(j)]
        at = min((new.index(b) for b in ahead), default=0)
        new.remove(j)
        new.insert(at, j)
    return new


def next_order(
    ctx: SearchContext,
    order: Sequence[int],
    failures: Sequence[int],
    blockers: Mapping[int, Sequence[int]],
    seen: set[tuple[int, ...]],
) -> list[int]:
    """The order of the next round: each failed vehicle just before the first planned vehicle
    in its way (the least change of order that lets it pass first); if that order was tried
    (in ``seen``), the failed vehicles first and the rest in their previous order; if that too,
    the failed first and the rest shuffled."""
    new = reorder(order, failures, blockers)
    if tuple(new) in seen:
        new = list(failures) + [j for j in new if j not in failures]
    if tuple(new) in seen:
        rest = [j for j in new if j not in failures]
        new = list(failures) + [rest[k] for k in ctx.rng.permutation(len(rest))]
    return new
