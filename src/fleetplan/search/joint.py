"""The paper's joint swarm (Section III-D): one swarm over all vehicles' variables."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.record import Outcome, StageRecord

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class JointResult:
    """The joint swarm's best ``candidate`` and its ``cost`` (see search.cost)."""

    candidate: Candidate
    cost: float


def joint_search(ctx: SearchContext, start: Candidate) -> JointResult:
    """One swarm over every vehicle of ``start``'s route shapes, warm-started from its paths."""
    free = list(range(ctx.problem.size))
    fc = ctx.fleet_cost(start.encodings, free)
    warm = np.concatenate(start.xs)
    initial = seeded_population(ctx.rng, warm, fc.lower, fc.upper, ctx.swarm.particles)
    run = ctx.run_swarm(fc, "joint", initial)
    return JointResult(Candidate.of(start.encodings, [run.x[sl] for sl in fc.slices]), run.cost)


def seeded_population(
    rng: np.random.Generator, warm: FloatArray, lower: FloatArray, upper: FloatArray, n: int
) -> FloatArray:
    """First rows ``(n0, dim)`` of a swarm of ``n``: the warm start ``(dim,)``, then half the
    swarm scattered around it (15 % of the box's width).

    The rest of the swarm starts uniformly in the box (done by
    :func:`fleetplan.search.swarm.minimise`).
    """
    k = max(1, n // 2)
    spread = 0.15 * (upper - lower)
    around = warm[None, :] + rng.normal(size=(k - 1, warm.size)) * spread
    return np.clip(np.vstack([warm[None, :], around]), lower, upper)


def joint_strategy(
    ctx: SearchContext, start: Candidate, solo_time: FloatArray, involved: Sequence[int] = ()
) -> Outcome:
    """:func:`joint_search` as a strategy of the planner (``solo_time`` and the vehicles
    ``involved`` in a final check's small miss are not needed: the whole fleet is searched)."""
    found = joint_search(ctx, start)
    return Outcome(found.candidate, StageRecord(joint_cost=found.cost))
