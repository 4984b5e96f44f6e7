"""Every policy that re-plans some vehicles of a prioritised plan, one name each.

* :func:`replan_failed`: after a round, the failed vehicles again, each against all the others;
* :func:`reroute_around_parked`: a failed vehicle's other route shapes, routed around the
  parked vehicles;
* :func:`swap_with_blocker`: a failed vehicle passes first, the vehicle in its way after it;
* :func:`replan_involved`: the vehicles of a final check's small miss, with a larger margin;
* :func:`refine_latest_jointly`: the vehicles that finish last, in one swarm;
* :func:`replan_latest_with_neighbours`: the latest vehicle and two neighbours, one by one.

:func:`replan_vehicle` is the step they share: one swarm for one vehicle against the others.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.routing.via import candidate_encodings
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import FEASIBLE_BELOW, SearchContext
from fleetplan.search.cost import Traffic
from fleetplan.search.prioritized.draft import Draft, with_item
from fleetplan.search.prioritized.traffic import (
    allow_wait,
    blockers,
    goals_on_path,
    horizon_of,
    path_neighbours,
    seed_rows,
    traffic_for,
)
from fleetplan.search.solo import successive_halving
from fleetplan.search.swarm import SwarmSettings

FloatArray = NDArray[np.float64]

#: Early stop of a vehicle's swarm once its plan is feasible and no longer improving.
PATIENCE = 8
REFINE_GROUP = 6
REFINE_ROUNDS = 3
REPLAN_ROUNDS = 8
REPLAN_PATIENCE = 3
#: Hybrid A* budget of a rescue's car or tight route (cells; about 0.65 ms each): among parked
#: discs a route is found quickly or not at all, and a failed search at the full budget took 2.6 s
#: (next to a parked disc many poses are tight, and a tight route's budget is 5 times larger).
RESCUE_EXPANSIONS = 1500
#: Vehicles in a failed vehicle's way that :func:`swap_with_blocker` tries to let it pass (each
#: try is two swarm runs).
SWAP_TRIES = 2
#: Code of a parked vehicle's disc among the obstacles (for messages; never reported).
PARKED_CODE = -3


@dataclass(frozen=True, eq=False)
class Replan:
    """One vehicle's new decision vector ``x``, its ``cost``, its route shape ``encoding`` (its
    delay bound possibly widened), and the ``traffic`` it was planned against."""

    x: FloatArray
    cost: float
    encoding: VehicleEncoding
    traffic: Traffic | None = None
    #: A new seed (the new route shape leaving at once), when the route shape changed.
    seed: FloatArray | None = None

    @property
    def feasible(self) -> bool:
        return self.cost < FEASIBLE_BELOW


@dataclass(frozen=True, eq=False)
class Repair:
    """``draft`` after a repair; ``still`` the vehicles still failing; ``failed_swaps`` the
    pairs (failed vehicle, vehicle in its way) whose swap failed."""

    draft: Draft
    still: list[int]
    failed_swaps: frozenset[tuple[int, int]] = frozenset()


@dataclass(frozen=True, eq=False)
class Shortened:
    """Decision vectors ``xs`` after a shortening policy and how many of its rounds gained."""

    xs: dict[int, FloatArray]
    improved: int


def replan_vehicle(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    i: int,
    others: Mapping[int, FloatArray],
    current: FloatArray,
    seed: FloatArray,
    settings: SwarmSettings,
    label: str,
    vanish: frozenset[int] = frozenset(),
) -> Replan:
    """One swarm for vehicle i against all ``others`` (planned), free to wait until they have
    all stopped, started from ``current`` and from ``seed`` leaving at a spread of delays."""
    horizon = horizon_of(ctx, encodings, others)
    enc = allow_wait(encodings[i], horizon)
    encodings = with_item(encodings, i, enc)
    traffic = traffic_for(ctx, encodings, [i], others, [], horizon, vanish)
    fc = ctx.fleet_cost(encodings, [i], traffic)
    seeded = seed_rows(seed, enc.delay_max, settings.particles // 2)
    rows = [r for r in (current[None], seeded) if r.shape[1] == fc.dim]
    run = ctx.run_swarm(fc, f"{label} {ctx.problem.specs[i].id}", np.vstack(rows), settings)
    return Replan(run.x, run.cost, enc, traffic)


def replan_failed(
    ctx: SearchContext,
    draft: Draft,
    failures: Sequence[int],
    settings: SwarmSettings,
    *,
    rescue: bool = True,
    swap: set[int] | None = None,
    failed_swaps: frozenset[tuple[int, int]] = frozenset(),
) -> Repair:
    """Re-plan only the failed vehicles, each against all the others, before a full retry.

    A vehicle fails against the ones planned before it; the ones planned after it have since
    avoided its (infeasible) trajectory, so against the complete picture a fresh search with
    the larger swarm and (with ``rescue``) the other route shapes often succeeds. A vehicle of
    ``swap`` (default: all) that still fails is swapped with one in its way
    (:func:`swap_with_blocker`); a pair (failed vehicle, vehicle in its way) in
    ``failed_swaps`` is not tried again, and one that fails is added to it.
    """
    still: list[int] = []
    bigger = replace(settings, particles=ctx.swarm.particles, iterations=ctx.swarm.iterations)
    for i in failures:
        if ctx.should_stop():
            still.append(i)
            continue
        swappable = swap is None or i in swap
        draft, ok, failed_swaps = _replan_one_failed(
            ctx, draft, i, bigger, rescue, swappable, failed_swaps
        )
        if not ok:
            still.append(i)
    ctx.counters.count("repaired", len(failures) - len(still))
    return Repair(draft, still, failed_swaps)


def _replan_one_failed(
    ctx: SearchContext,
    draft: Draft,
    i: int,
    settings: SwarmSettings,
    rescue: bool,
    swappable: bool,
    failed_swaps: frozenset[tuple[int, int]],
) -> tuple[Draft, bool, frozenset[tuple[int, int]]]:
    """:func:`replan_failed` of vehicle i: the draft, whether i is feasible, the failed swaps."""
    others = draft.others(i)
    r = replan_vehicle(
        ctx, draft.encodings, i, others, draft.planned[i], draft.seeds[i], settings, "repair"
    )
    draft = draft.with_encoding(i, r.encoding)
    if not r.feasible and rescue and not ctx.should_stop():
        r = reroute_around_parked(ctx, draft.encodings, i, others, [], r.traffic, r)
        draft = draft.with_encoding(i, r.encoding)
        if r.seed is not None:
            draft = draft.with_seed(i, r.seed)
    draft = draft.with_plan(i, r.x)
    if r.feasible or r.traffic is None or not swappable or ctx.should_stop():
        return draft, r.feasible, failed_swaps
    in_way = blockers(ctx, i, draft.encodings[i], r.x, r.traffic, list(others))
    # (its path alone: the seed, unless a cached round left it another route shape)
    seed = draft.seeds[i]
    own = seed if seed.shape[0] == draft.encodings[i].dim else r.x
    goals = goals_on_path(ctx, i, draft.encodings[i], own, list(others))
    in_way += [j for j in goals if j not in in_way]
    # A pair whose swap failed in an earlier round is not tried again: the same few vehicles
    # fail round after round (obstacle 20 ex0: 11 of 21 swaps were repeats), and a swap costs
    # up to two full swarms.
    for b in [b for b in in_way[:SWAP_TRIES] if (i, b) not in failed_swaps]:
        swapped = swap_with_blocker(ctx, draft, i, b, settings)
        if swapped is not None:
            return swapped, True, failed_swaps
        if not ctx.should_stop():
            failed_swaps = failed_swaps | {(i, b)}
    return draft, False, failed_swaps


def swap_with_blocker(
    ctx: SearchContext, draft: Draft, i: int, b: int, settings: SwarmSettings
) -> Draft | None:
    """Let failed vehicle i pass ahead of vehicle b, then re-plan b to arrive after it.

    In a dense fleet two vehicles often each park on the other's way: whichever is planned
    first arrives, and the second finds its path blocked by that goal whatever order is tried.
    Vehicle i is re-planned against everyone, with b as traffic only until b arrives (so i
    avoids b on the way, but may pass b's goal after b would have arrived); then b is re-planned
    against everyone including the new i, with time to wait (departure delay, speed scale) so
    that it arrives after i has passed. Returns the draft with both, or None unless both plans
    are feasible.
    """
    ids = ctx.problem.ids
    past = f"swap (past {ids[b]})"
    ahead = replan_vehicle(
        ctx, draft.encodings, i, draft.others(i), draft.planned[i], draft.seeds[i], settings,
        past, frozenset({b}),
    )  # fmt: skip
    if not ahead.feasible or ctx.should_stop():
        return None
    draft = draft.with_encoding(i, ahead.encoding)
    others = draft.others(b) | {i: ahead.x}
    # b's seeds are its own plan leaving at a spread of delays, up to when all others are done.
    current = draft.planned[b]
    label = f"swap (after {ids[i]})"
    behind = replan_vehicle(ctx, draft.encodings, b, others, current, current, settings, label)
    if not behind.feasible:
        return None
    ctx.counters.count("swapped", 1)
    return draft.with_encoding(b, behind.encoding).with_plan(i, ahead.x).with_plan(b, behind.x)


def reroute_around_parked(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    i: int,
    fixed: Mapping[int, FloatArray],
    parked: Sequence[int],
    traffic: Traffic | None,
    current: Replan,
) -> Replan:
    """Other route shapes for vehicle i, routed around the planned vehicles' goals.

    Planned vehicles end parked at their goals and unplanned ones start parked at their starts:
    for routing (not for the cost, which has them as traffic) those become circles of radius
    separation - own radius, and every route shape of :func:`candidate_encodings` is searched
    against the traffic by successive halving. Returns ``current`` unless that finds a better
    particle; then that particle, its route shape and, as the seed for later rounds, the
    particle leaving at once.
    """
    problem = ctx.problem
    base = problem.obstacles
    others = list(fixed) + list(parked)
    centers = [problem.goals[j, :2] for j in fixed] + [problem.starts[j, :2] for j in parked]
    radii = [max(problem.contacts[i, j] - problem.vehicles[i].radius, 1e-3) for j in others]
    extended = replace(
        base,
        centers=np.vstack([base.centers, np.asarray(centers, dtype=float).reshape(-1, 2)]),
        radii=np.concatenate([base.radii, np.asarray(radii, dtype=float)]),
        index_of_circle=base.index_of_circle + tuple(PARKED_CODE for _ in others),
    )
    delay_max = encodings[i].delay_max
    shapes = candidate_encodings(
        problem.vehicles[i], problem.limits[i], extended, RESCUE_EXPANSIONS, RESCUE_EXPANSIONS
    )
    cands = [c.with_timing(True, delay_max) for c in shapes]
    best = successive_halving(ctx, i, cands, traffic=traffic)
    if not best.cost < current.cost:
        return current
    # A new route shape: later rounds start vehicle i from it, leaving at once.
    seed = best.x.copy()
    seed[-2:] = (0.0, 1.0)
    return Replan(best.x, best.cost, best.encoding, traffic, seed)


def replan_involved(ctx: SearchContext, cand: Candidate, vehicles: Sequence[int]) -> Repair | None:
    """Re-plan only ``vehicles``, each against all the others, under the current cost settings.

    For a plan whose final check found small misses (the fine profiles run a little off the
    search grid's timing): with the larger margin the planner then asks for, re-planning the
    vehicles involved is far cheaper than searching the whole fleet again. None for no
    vehicles; else the repair (``still`` empty when every vehicle found a feasible plan).
    """
    if not vehicles:
        return None
    draft = Draft.of(cand, dict(enumerate(cand.xs)))
    settings = replace(ctx.swarm, patience=PATIENCE, settled_below=FEASIBLE_BELOW)
    repaired = replan_failed(ctx, draft, list(vehicles), settings)
    if not repaired.still:
        ctx.counters.count("mended", len(vehicles))
    return repaired


def refine_latest_jointly(
    ctx: SearchContext, encodings: Sequence[VehicleEncoding], xs: dict[int, FloatArray]
) -> Shortened:
    """Joint swarm steps on the vehicles that determine the makespan, the rest held fixed.

    The vehicles that finish last (within 10 % of the makespan, at most ``REFINE_GROUP``) are
    searched jointly against all others, up to ``REFINE_ROUNDS`` rounds, keeping a change only
    when the plan stays feasible and the makespan shrinks.
    """
    n = len(xs)
    improved = 0
    # Twice the iterations: the refined vehicles are few and decide the makespan.
    settings = replace(ctx.swarm, iterations=2 * ctx.swarm.iterations)
    for _ in range(REFINE_ROUNDS):
        if ctx.should_stop():
            break
        finish = np.array([ctx.finish(i, encodings[i], xs[i]) for i in range(n)])
        makespan = float(finish.max())
        late = [int(i) for i in np.argsort(-finish) if finish[i] >= 0.9 * makespan][:REFINE_GROUP]
        others = {j: xs[j] for j in range(n) if j not in late}
        rest = max((finish[j] for j in others), default=0.0)
        traffic = traffic_for(ctx, encodings, late, others, [], rest)
        fc = ctx.fleet_cost(encodings, late, traffic)
        current = np.concatenate([xs[i] for i in late])
        run = ctx.run_swarm(fc, "refine", current[None], settings)
        ev = fc.evaluate(run.x[None])
        if not (
            ev.violation[0] <= 0 and max(float(ev.finish.max()), float(rest)) < makespan - 1e-6
        ):
            break
        xs = {**xs, **{i: run.x[sl] for i, sl in zip(late, fc.slices)}}
        improved += 1
    return Shortened(xs, improved)


def replan_latest_with_neighbours(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    xs: dict[int, FloatArray],
    seeds: Sequence[FloatArray],
) -> Shortened:
    """Large-neighbourhood search on the makespan: re-plan the latest vehicle and two neighbours.

    The vehicle that finishes last and two vehicles drawn (seeded) from those whose paths come
    within reach of its path are taken out; the latest is planned first against the rest (the
    two still parked at their starts), then the two against everyone. The new plans are kept
    only if all three are feasible and the makespan drops. Up to ``REPLAN_ROUNDS`` rounds within
    the time limit, ending after ``REPLAN_PATIENCE`` rounds in a row without a gain; a group
    already tried is not tried again.
    """
    n = len(xs)
    improved = misses = 0
    tried: set[tuple[int, ...]] = set()
    for _ in range(REPLAN_ROUNDS):
        if ctx.should_stop() or misses >= REPLAN_PATIENCE:
            break
        finish = np.array([ctx.finish(i, encodings[i], xs[i]) for i in range(n)])
        late = int(np.argmax(finish))
        pool = [j for j in path_neighbours(ctx, encodings, xs, late) if j != late]
        if not pool:
            break
        pick = ctx.rng.choice(len(pool), size=min(2, len(pool)), replace=False)
        group = (late, *sorted(int(pool[k]) for k in pick))
        if group in tried:
            continue
        tried.add(group)
        new = _replan_group(ctx, encodings, xs, group, seeds, float(finish[late]))
        if new is None:
            misses += 1
        else:
            xs, improved, misses = new, improved + 1, 0
    return Shortened(xs, improved)


def _replan_group(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    xs: dict[int, FloatArray],
    group: tuple[int, ...],
    seeds: Sequence[FloatArray],
    makespan: float,
) -> dict[int, FloatArray] | None:
    """The vehicles of ``group`` re-planned in turn, each against the rest with the later ones
    parked at their starts; None unless each is feasible and finishes before ``makespan``."""
    settings = ctx.swarm
    n = len(xs)
    new = dict(xs)
    for rank, i in enumerate(group):
        parked = list(group[rank + 1 :])
        others = {j: new[j] for j in range(n) if j not in group[rank:]}
        horizon = horizon_of(ctx, encodings, others)
        traffic = traffic_for(ctx, encodings, [i], others, parked, horizon)
        fc = ctx.fleet_cost(encodings, [i], traffic)
        seeded = seed_rows(seeds[i], encodings[i].delay_max, settings.particles // 2)
        # (a round's rescue may have changed seeds[i]'s route shape since the best round)
        rows = np.vstack([r for r in (new[i][None], seeded) if r.shape[1] == fc.dim])
        run = ctx.run_swarm(fc, f"re-plan {ctx.problem.specs[i].id}", rows, settings)
        if not run.feasible or ctx.finish(i, encodings[i], run.x) >= makespan - 1e-6:
            return None
        new[i] = run.x
    return new
