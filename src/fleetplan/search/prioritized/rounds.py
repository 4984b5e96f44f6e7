"""Rounds of vehicle-by-vehicle planning; the best round is kept, then shortened.

Each round plans the vehicles in order against the planned ones and the parked ones. Up to
``QUICK_ORDERS`` quick rounds come first: a vehicle that finds no plan is not rescued (a rescue
searches every route shape and costs seconds, a whole round of settled vehicles a fraction of
that), it just goes first in the next round, and a quick round reuses the plans of an order's
prefix that an earlier round already had. Once the failures repeat, or one fails with nobody
planned before it (re-ordering cannot help it), up to ``RETRIES`` rounds in which a failing
vehicle is also rerouted around the parked ones; under a time limit, these go on until it. The
best round is the one of fewest failures, then the shortest makespan. After each round the
failed vehicles are re-planned against the complete picture, and one that still fails, and
failed in an earlier round too, is swapped with a vehicle in its way (see :mod:`.repair`).

Before the rounds, :func:`~.roundabout.roundabout` tries the fleet at once keeping right; when
that is feasible it replaces the rounds. After them, unless the makespan is already the longest
time alone, :func:`~.repair.refine_latest_jointly` and then
:func:`~.repair.replan_latest_with_neighbours` shorten it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import FEASIBLE_BELOW, SearchContext
from fleetplan.search.prioritized.draft import Draft, with_item
from fleetplan.search.prioritized.order import blocking_scores, next_order, priority_order
from fleetplan.search.prioritized.repair import (
    PATIENCE,
    Replan,
    refine_latest_jointly,
    replan_failed,
    replan_involved,
    replan_latest_with_neighbours,
    reroute_around_parked,
)
from fleetplan.search.prioritized.roundabout import roundabout
from fleetplan.search.prioritized.traffic import (
    allow_wait,
    blockers,
    horizon_of,
    seed_rows,
    traffic_for,
)
from fleetplan.search.record import Outcome, StageRecord
from fleetplan.search.swarm import SwarmSettings

FloatArray = NDArray[np.float64]

RETRIES = 3
QUICK_ORDERS = 6
SOLO_PARTICLES = 20
SOLO_ITERATIONS = 30
#: A makespan within this fraction of the longest time alone (on the fine grid; the search
#: grid runs up to ~0.5 % slower) is not shortened further.
AT_BOUND = 5.0e-3


@dataclass(frozen=True, eq=False)
class RoundResult:
    """A round's plan: ``failures`` vehicles without a feasible plan, its ``makespan`` (s, on
    the search grid), decision vectors ``xs`` and route shapes ``encodings``."""

    failures: int
    makespan: float
    xs: dict[int, FloatArray]
    encodings: tuple[VehicleEncoding, ...]

    @property
    def score(self) -> tuple[int, float]:
        return (self.failures, self.makespan)


@dataclass(frozen=True, eq=False)
class VehicleAttempt:
    """One vehicle's turn in a round: its plan, and the vehicles in its way when it failed."""

    plan: Replan
    blocked: list[int] | None


@dataclass(frozen=True, eq=False)
class PlannedRound:
    """A round's ``draft``, its ``failures``, the vehicles in each failed one's way, whether the
    first vehicle failed, and the prefixes planned (for later quick rounds)."""

    draft: Draft
    failures: list[int]
    blockers: dict[int, list[int]]
    first_failed: bool
    prefixes: dict[tuple[int, ...], VehicleAttempt]


@dataclass
class _RoundsLog:
    """The bookkeeping of one run of rounds (owned by :func:`run_rounds`)."""

    quick_left: int = QUICK_ORDERS
    previous: list[int] = field(default_factory=list)
    orders_seen: set[tuple[int, ...]] = field(default_factory=set)
    failed_before: set[int] = field(default_factory=set)
    failed_swaps: frozenset[tuple[int, int]] = frozenset()
    prefixes: dict[tuple[int, ...], VehicleAttempt] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class RoundsResult:
    """The best round, how many rounds ran, and the seeds after the last one."""

    best: RoundResult
    tried: int
    seeds: tuple[FloatArray, ...]


def vehicle_swarm(swarm: SwarmSettings) -> SwarmSettings:
    """One vehicle's swarm: small, and it stops early once feasible and no longer improving
    (in a large fleet most vehicles are settled after a few iterations)."""
    return replace(
        swarm,
        particles=min(swarm.particles, SOLO_PARTICLES),
        iterations=min(swarm.iterations, SOLO_ITERATIONS),
        patience=PATIENCE,
        settled_below=FEASIBLE_BELOW,
    )


def prioritized_search(ctx: SearchContext, start: Candidate, solo_time: FloatArray) -> Outcome:
    """Every vehicle's route shape and decision vector (see the module docstring), from its
    path alone ``start`` (with timing) and its time alone ``solo_time`` ``(V,)`` s."""
    n = ctx.problem.size
    order = priority_order(ctx.problem.ids, solo_time, blocking_scores(ctx, start))
    ring = roundabout(ctx, start)
    if ring is not None:
        fixed = dict(enumerate(ring.xs))
        makespan = max(ctx.finish(j, start.encodings[j], x) for j, x in fixed.items())
        rounds = RoundsResult(RoundResult(0, makespan, fixed, start.encodings), 0, start.xs)
    else:
        rounds = run_rounds(ctx, Draft.of(start), order, vehicle_swarm(ctx.swarm))
    best = rounds.best
    record = StageRecord(
        roundabout_offset_m=None if ring is None else ring.offset_m,
        prioritized_orders_tried=rounds.tried,
        prioritized_failures=best.failures,
    )
    xs = best.xs
    # Shortening the makespan: not when it is already (nearly) the longest time alone.
    bound = float(np.max(solo_time)) * (1.0 + AT_BOUND)
    if best.failures == 0 and best.makespan > bound:
        refined = refine_latest_jointly(ctx, best.encodings, xs)
        xs = refined.xs
        record = replace(record, refine_rounds_improved=refined.improved)
        if max(ctx.finish(j, best.encodings[j], x) for j, x in xs.items()) > bound:
            replanned = replan_latest_with_neighbours(ctx, best.encodings, xs, rounds.seeds)
            xs = replanned.xs
            record = replace(record, replan_rounds_improved=replanned.improved)
    return Outcome(Candidate(best.encodings, tuple(xs[i] for i in range(n))), record)


def run_rounds(
    ctx: SearchContext, draft: Draft, order: list[int], settings: SwarmSettings
) -> RoundsResult:
    """Rounds of planning in ``order``, re-ordered after failures (see the module docstring).

    Under a time limit the rounds go on until it (the best round is kept whatever happens);
    without one, at most ``QUICK_ORDERS + RETRIES`` rounds.
    """
    log = _RoundsLog()
    best: RoundResult | None = None
    tried = 0
    for _ in range(RETRIES + QUICK_ORDERS if not ctx.budget.limited else 10**6):
        tried += 1
        quick = log.quick_left > 0
        log.orders_seen.add(tuple(order))
        planned = plan_round(ctx, draft, order, settings, quick, log.prefixes)
        log.prefixes.update(planned.prefixes)
        draft, failures = planned.draft, planned.failures
        if planned.first_failed:
            log.quick_left = 0
        if failures and not ctx.should_stop():
            # Swaps only for vehicles that failed in an earlier round too: most failures are
            # solved by the next order, and a swap that fails costs two full swarms.
            swap = {j for j in failures if j in log.failed_before}
            log.failed_before.update(failures)
            repaired = replan_failed(
                ctx, draft, failures, settings, rescue=not quick, swap=swap,
                failed_swaps=log.failed_swaps,
            )  # fmt: skip
            draft, failures, log.failed_swaps = (
                repaired.draft,
                repaired.still,
                repaired.failed_swaps,
            )
        if quick:
            log.quick_left = 0 if sorted(failures) == log.previous else log.quick_left - 1
            log.previous = sorted(failures)
        result = RoundResult(
            len(failures), draft.makespan(ctx), dict(draft.planned), draft.encodings
        )
        if best is None or result.score < best.score:
            best = result
        if not failures or ctx.should_stop():
            break
        order = next_order(ctx, order, failures, planned.blockers, log.orders_seen)
    assert best is not None
    return RoundsResult(best, tried, draft.seeds)


def plan_round(
    ctx: SearchContext,
    draft: Draft,
    order: Sequence[int],
    settings: SwarmSettings,
    quick: bool,
    prefixes: dict[tuple[int, ...], VehicleAttempt],
) -> PlannedRound:
    """One round: every vehicle of ``order`` planned in turn against the ones before it and the
    ones after it parked at their starts. A quick round whose order starts as an earlier one did
    plans those vehicles against the same traffic (the same planned prefix, the same set still
    parked): their ``prefixes`` are reused."""
    draft = draft.restarted()
    failures: list[int] = []
    blocked: dict[int, list[int]] = {}
    new: dict[tuple[int, ...], VehicleAttempt] = {}
    first_failed = False
    for rank, i in enumerate(order):
        key = tuple(order[: rank + 1])
        attempt = prefixes.get(key) if quick else None
        if attempt is None:
            label = f"vehicle {rank + 1}/{len(order)} ({ctx.problem.ids[i]})"
            attempt = plan_vehicle(ctx, draft, i, list(order[rank + 1 :]), settings, quick, label)
            if quick and not ctx.should_stop():
                new[key] = attempt
        first_failed = first_failed or (not attempt.plan.feasible and rank == 0)
        if attempt.blocked is not None:
            blocked[i] = attempt.blocked
        draft = draft.with_encoding(i, attempt.plan.encoding).with_plan(i, attempt.plan.x)
        if attempt.plan.seed is not None:
            draft = draft.with_seed(i, attempt.plan.seed)
        if not attempt.plan.feasible:
            failures.append(i)
        if ctx.should_stop():
            for j in order[rank + 1 :]:
                draft = draft.with_plan(j, draft.seeds[j])
                failures.append(j)
            break
    return PlannedRound(draft, failures, blocked, first_failed, new)


def plan_vehicle(
    ctx: SearchContext,
    draft: Draft,
    i: int,
    parked: list[int],
    settings: SwarmSettings,
    quick: bool,
    label: str,
) -> VehicleAttempt:
    """Vehicle i against ``draft``'s planned vehicles and the ``parked`` ones; outside quick
    rounds a vehicle that finds no plan is rerouted around the parked ones."""
    fixed = draft.planned
    # Planned vehicles are sampled until the last of them stops (then held at their goals);
    # the candidate's own samples run to its finish (FleetCost._separation).
    horizon = horizon_of(ctx, draft.encodings, fixed)
    enc = allow_wait(draft.encodings[i], horizon)
    encodings = with_item(draft.encodings, i, enc)
    traffic = traffic_for(ctx, encodings, [i], fixed, parked, horizon)
    fc = ctx.fleet_cost(encodings, [i], traffic)
    initial = seed_rows(draft.seeds[i], enc.delay_max, settings.particles // 2)
    if initial.shape[1] != fc.dim:  # should not happen: seeds follow the encodings
        initial = fc.initial()[None]
    # Its own best path, leaving at once, is as early as it can finish (the solo optimum):
    # when the traffic leaves that feasible, there is nothing to search.
    first = float(fc(initial[:1])[0])
    ctx.counters.evaluations += 1
    if first < FEASIBLE_BELOW:
        plan = Replan(initial[0].copy(), first, enc, traffic)
    else:
        run = ctx.run_swarm(fc, label, initial, settings)
        plan = Replan(run.x, run.cost, enc, traffic)
    if not plan.feasible and not quick and not ctx.should_stop():
        plan = reroute_around_parked(ctx, encodings, i, fixed, parked, traffic, plan)
    in_way = None
    if not plan.feasible and traffic is not None:
        in_way = blockers(ctx, i, plan.encoding, plan.x, traffic, list(fixed) + parked)
    return VehicleAttempt(plan, in_way)


def prioritized_strategy(
    ctx: SearchContext, start: Candidate, solo_time: FloatArray, involved: Sequence[int] = ()
) -> Outcome:
    """:func:`prioritized_search` as a strategy of the planner.

    After a final check's small miss, the vehicles ``involved`` are first re-planned alone
    (:func:`~.repair.replan_involved`); only when one of them still fails is the whole fleet
    searched again, from the route shapes that re-planning left.
    """
    repaired = replan_involved(ctx, start, involved)
    if repaired is None:
        return prioritized_search(ctx, start, solo_time)
    if not repaired.still:
        return Outcome(repaired.draft.candidate(ctx.problem.size), StageRecord())
    return prioritized_search(ctx, Candidate(repaired.draft.encodings, start.xs), solo_time)
