"""Prioritised planning with joint refinement, for fleets beyond a handful of vehicles.

One swarm over 2 x N (or more) dimensions does not scale, so vehicles are planned one at a time,
each with a small swarm over its own path shape, departure delay and speed scale, against the
vehicles planned before it as moving obstacles (:class:`fleetplan.search.cost.Traffic`) and the ones
still to plan as discs parked at their starts (they are there at t = 0 whatever they do later).

Order heuristic: the vehicle with the longest time alone goes first (it has the least slack, and
the makespan is at least its time); ties by id. When a vehicle finds no feasible plan, it moves to
just before the first planned vehicle in its way (:func:`_reorder`; the front when none was) and
the round starts again: up to ``QUICK_ORDERS`` quick rounds (quick rounds reuse the plans of an
order's prefix that an earlier round already had), then up to
``RETRIES`` rounds in which a failing vehicle is also rescued (:func:`_rescue`: every route shape,
routed around the parked vehicles); under a time limit, rescue rounds go on until it. The best
round (fewest failures, then makespan) is kept. After each round the failed vehicles are
re-planned against the complete picture (:func:`_repair`); one that still fails, and failed in
an earlier round too, is swapped with a vehicle in its way (:func:`_swap`; a pair whose swap
failed is not tried again): it passes first, and the other is re-planned to arrive after it.
That resolves two vehicles parked on each other's way, which no order can.

Before the rounds, :func:`roundabout` tries the fleet at once with every head-on vehicle's
keep-right via-point moved right by one common offset (a swap then needs no waiting); when that
is feasible it replaces the rounds.

Then joint refinement: the vehicles that finish last (within 10 % of the makespan, at most
``REFINE_GROUP``) are searched jointly against all others, a few rounds, keeping a change only
when the plan stays feasible and the makespan shrinks; and a large-neighbourhood search
(:func:`replan_latest`) re-plans the latest vehicle with two of its neighbours. Neither runs
when the makespan is already the longest time alone.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fleetplan.motion.profile import sample_grid_track
from fleetplan.search.cost import FleetCost, Traffic

if TYPE_CHECKING:
    from fleetplan.planner import SearchContext

FloatArray = NDArray[np.float64]

RETRIES = 3
QUICK_ORDERS = 6
REFINE_GROUP = 6
REFINE_ROUNDS = 3
SOLO_PARTICLES = 20
SOLO_ITERATIONS = 30
REPLAN_ROUNDS = 8
PATIENCE = 8
REPLAN_PATIENCE = 3
#: A makespan within this fraction of the longest time alone (on the fine grid; the search
#: grid runs up to ~0.5 % slower) is not shortened further.
AT_BOUND = 5.0e-3
ROUNDABOUT_MAX = 24
#: Hybrid A* budget of a rescue's car or tight route (cells; about 0.65 ms each): among parked
#: discs a route is found quickly or not at all, and a failed search at the full budget took 2.6 s
#: (next to a parked disc many poses are tight, and a tight route's budget is 5 times larger).
RESCUE_EXPANSIONS = 1500
#: Vehicles in a failed vehicle's way that :func:`_swap` tries to let it pass (each try is two
#: swarm runs).
SWAP_TRIES = 2


def priority_order(
    ids: list[str], solo_time: FloatArray, blocking: FloatArray | None = None
) -> list[int]:
    """Vehicles in planning order.

    ``blocking[i]`` (default 0) counts how many other vehicles' paths alone pass near vehicle
    i's start minus how many pass near its goal: a vehicle parked on others' way should leave
    first, one whose goal is on others' way should arrive last. Then the longest time alone
    first (least slack); ties by id, so the order is reproducible.
    """
    b = np.zeros(len(ids)) if blocking is None else np.asarray(blocking, dtype=float)
    return sorted(range(len(ids)), key=lambda i: (-float(b[i]), -float(solo_time[i]), ids[i]))


def blocking_scores(ctx: SearchContext, solo_x: list[FloatArray]) -> FloatArray:
    """Per vehicle: paths of others near its start minus paths of others near its goal."""
    n = len(ctx.specs)
    pts = []
    for i in range(n):
        grid, _, _, _ = ctx.track(i, solo_x[i])
        pts.append(grid.points[0])
    score = np.zeros(n)
    for i in range(n):
        v = ctx.scenario.vehicles[i]
        s0 = np.asarray(v.start[:2])
        g0 = np.asarray(v.goal[:2])
        for j in range(n):
            if j == i:
                continue
            reach = ctx.separation[i, j]
            score[i] += float(np.min(np.linalg.norm(pts[j] - s0, axis=1)) < reach)
            score[i] -= float(np.min(np.linalg.norm(pts[j] - g0, axis=1)) < reach)
    return score


def _trajectory(
    ctx: SearchContext, i: int, x: FloatArray, times: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Vehicle i's positions ``(K, 2)`` at ``times`` on the search grid, and their distance
    bound ``(K,)`` from the true curve."""
    grid, prof, delay, scale = ctx.track(i, x)
    pos, dev = sample_grid_track(prof, grid.points, grid.sagitta, times, delay, scale)
    assert dev is not None
    return pos[0], dev[0]


def _finish(ctx: SearchContext, i: int, x: FloatArray) -> float:
    """Vehicle i's finish time (s) on the search grid: departure + duration / speed scale."""
    _, prof, delay, scale = ctx.track(i, x)
    return float(delay[0] + prof.duration[0] / scale[0])


def _traffic(
    ctx: SearchContext,
    free: list[int],
    fixed: dict[int, FloatArray],
    parked: list[int],
    horizon: float,
    vanish: frozenset[int] = frozenset(),
) -> Traffic | None:
    """Moving obstacles for ``free``: ``fixed`` (planned) vehicles and ``parked`` ones at start.

    The planned vehicles in ``vanish`` are out of the picture once they arrive (they are
    about to be re-planned to arrive later, see :func:`_swap`)."""
    others = list(fixed) + parked
    if not others:
        return None
    dt = ctx.cost.dt_check
    # A vehicle still to plan is at its start at t = 0 whatever it does later; it is kept there
    # for the time it needs to drive clear of it (twice the separation from rest), after which
    # it is out of the picture (its own turn will avoid the others). The samples must outlast
    # that, since the last sample is held for ever.
    t_park = {
        j: float(
            np.sqrt(
                2.0
                * (2.0 * float(ctx.separation[j].max(initial=0.0)) + 2.0 * ctx.specs[j].radius)
                / ctx.specs[j].a_t_max
            )
        )
        for j in parked
    }
    horizon = max([horizon] + list(t_park.values())) + dt
    times = np.arange(int(np.ceil(horizon / dt)) + 2) * dt
    moving = [_trajectory(ctx, j, x, times) for j, x in fixed.items()]
    pos = [p for p, _ in moving]
    deviation = [e for _, e in moving]
    until = [
        float(np.ceil(_finish(ctx, j, x) / dt)) if j in vanish else np.inf for j, x in fixed.items()
    ]
    for j in parked:
        start = np.asarray(ctx.scenario.vehicles[j].start[:2], dtype=float)
        pos.append(np.broadcast_to(start, (times.size, 2)).copy())
        deviation.append(np.zeros(times.size))
        until.append(float(np.searchsorted(times, t_park[j], side="right")))
    a_bound = np.array([ctx.specs[j].a_bound for j in list(fixed)] + [0.0] * len(parked))
    sep = ctx.separation[np.ix_(free, others)]
    return Traffic(np.stack(pos), a_bound, sep, dt, np.stack(deviation), np.asarray(until))


def _blockers(
    ctx: SearchContext, i: int, x: FloatArray, traffic: Traffic, others: list[int]
) -> list[int]:
    """The vehicles of ``others`` (the rows of ``traffic``) that vehicle i's trajectory ``x``
    comes closer to than the cost allows, at the traffic's time samples: the separation plus
    the search's margin plus both samples' distance bounds from the true curves (a plan that
    fails by less than the margin is as failed as one that collides)."""
    dt = traffic.dt
    k = max(traffic.positions.shape[1], int(np.ceil(_finish(ctx, i, x) / dt)) + 2)
    pos, dev = _trajectory(ctx, i, x, np.arange(k) * dt)  # (K, 2), (K,)
    dist = np.linalg.norm(traffic.padded(k) - pos[None], axis=2)  # (G, K)
    dist -= traffic.padded_deviation(k) + dev[None]
    dist[np.arange(k)[None, :] >= np.asarray(traffic.until)[:, None]] = np.inf
    gap = dist.min(axis=1) - traffic.separation[0] - ctx.cost.margin
    return [others[g] for g in np.flatnonzero(gap < 0.0)]


def _reorder(order: list[int], failures: list[int], blockers: dict[int, list[int]]) -> list[int]:
    """``order`` with each failed vehicle moved to just before the earliest vehicle in its way
    that was planned before it (to the front when none was: it met only parked ones, or none)."""
    new = list(order)
    for j in failures:
        ahead = [b for b in blockers.get(j, []) if new.index(b) < new.index(j)]
        at = min((new.index(b) for b in ahead), default=0)
        new.remove(j)
        new.insert(at, j)
    return new


def _allow_wait(ctx: SearchContext, i: int, horizon: float) -> None:
    """Let vehicle i wait at its start until every planned vehicle has stopped (``horizon``, s).

    The delay bound starts at the longest time alone; in a dense fleet the vehicle that must
    let others pass first may have to wait longer than that. Waiting until all planned vehicles
    have arrived leaves only their parked discs in its way, so a larger bound never removes a
    plan, and the swarm only uses what it needs (the makespan is minimised).
    """
    enc = ctx.encodings[i]
    if enc.timing and horizon > enc.delay_max:
        ctx.encodings[i] = enc.with_timing(True, horizon)


def _seeds(x: FloatArray, delay_max: float, n: int) -> FloatArray:
    """Initial rows for one vehicle: its solo path leaving at a spread of delays, at full speed."""
    rows = np.repeat(np.asarray(x)[None], n, axis=0)
    # Quadratic spacing: most seeds leave early, a few wait long.
    rows[:, -2] = delay_max * np.linspace(0.0, 1.0, n) ** 2
    rows[:, -1] = 1.0
    return rows


def prioritized_search(
    ctx: SearchContext, solo_x: list[FloatArray], solo_time: FloatArray
) -> list[FloatArray]:
    """Decision vectors of all vehicles (see the module docstring)."""
    ids = [s.id for s in ctx.specs]
    n = len(ids)
    order = priority_order(ids, solo_time, blocking_scores(ctx, solo_x))
    # A vehicle whose plan is feasible and no longer improving stops early (PATIENCE): in a
    # large fleet most vehicles are settled after a few iterations.
    settings = replace(
        ctx.swarm,
        particles=min(ctx.swarm.particles, SOLO_PARTICLES),
        iterations=min(ctx.swarm.iterations, SOLO_ITERATIONS),
        patience=PATIENCE,
        settled_below=1e3,
    )
    best: tuple[int, float, dict[int, FloatArray], list[Any]] | None = None
    seeds = list(solo_x)
    tried = 0
    ring = roundabout(ctx, solo_x)
    if ring is not None:
        fixed = dict(enumerate(ring))
        best = (0, max(_finish(ctx, j, x) for j, x in fixed.items()), fixed, list(ctx.encodings))
    # Quick rounds first: a vehicle that finds no plan is not rescued (a rescue searches every
    # route shape and costs seconds, a whole round of settled vehicles a fraction of that), it
    # just goes first in the next round. Once the failures repeat, or one fails with nobody
    # planned before it (re-ordering cannot help it), the rounds rescue.
    quick_left = QUICK_ORDERS
    previous: list[int] = []
    orders_seen: set[tuple[int, ...]] = set()
    failed_before: set[int] = set()
    failed_swaps: set[tuple[int, int]] = set()
    prefix_cache: dict[tuple[int, ...], tuple[FloatArray, float, Any, list[int] | None]] = {}
    # Under a time limit the rounds go on until it (the best round is kept whatever happens);
    # without one, at most QUICK_ORDERS + RETRIES rounds.
    rounds = RETRIES + QUICK_ORDERS if not np.isfinite(ctx.deadline) else 10**6
    for attempt in range(0 if ring is not None else rounds):
        tried += 1
        quick = quick_left > 0
        orders_seen.add(tuple(order))
        fixed: dict[int, FloatArray] = {}
        failures: list[int] = []
        blockers: dict[int, list[int]] = {}
        for rank, i in enumerate(order):
            parked = [j for j in order[rank + 1 :]]
            # A quick round whose order starts as an earlier one did plans those vehicles
            # against the same traffic (the same planned prefix, the same set still parked):
            # their results are reused.
            key = tuple(order[: rank + 1])
            hit = prefix_cache.get(key) if quick else None
            if hit is not None:
                x, cost, ctx.encodings[i], blocked = hit
            else:
                # Planned vehicles are sampled until the last of them stops (then held at their
                # goals); the candidate's own samples run to its finish (FleetCost._separation).
                horizon = max([_finish(ctx, j, x) for j, x in fixed.items()] + [0.0])
                _allow_wait(ctx, i, horizon)
                traffic = _traffic(ctx, [i], fixed, parked, horizon)
                fc = ctx.fleet_cost([i], traffic)
                initial = _seeds(seeds[i], ctx.encodings[i].delay_max, settings.particles // 2)
                if initial.shape[1] != fc.dim:  # should not happen: seeds follow the encodings
                    initial = fc.initial()[None]
                # Its own best path, leaving at once, is as early as it can finish (the solo
                # optimum): when the traffic leaves that feasible, there is nothing to search.
                first = float(fc(initial[:1])[0])
                ctx.evaluations += 1
                if first < 1e3:
                    x, cost = initial[0].copy(), first
                else:
                    x, cost = ctx.run_swarm(
                        fc, f"vehicle {rank + 1}/{n} ({ids[i]})", initial, settings
                    )
                if cost >= 1e3 and not quick and not ctx.should_stop():
                    x, cost = _rescue(ctx, i, fixed, parked, traffic, settings, (x, cost), seeds)
                blocked = None
                if cost >= 1e3 and traffic is not None:
                    blocked = _blockers(ctx, i, x, traffic, list(fixed) + parked)
                if quick and not ctx.should_stop():
                    prefix_cache[key] = (x, cost, ctx.encodings[i], blocked)
            if cost >= 1e3 and rank == 0:
                quick_left = 0
            if blocked is not None:
                blockers[i] = blocked
            fixed[i] = x
            if cost >= 1e3:
                failures.append(i)
            if ctx.should_stop():
                for j in order[rank + 1 :]:
                    fixed[j] = seeds[j]
                    failures.append(j)
                break
        if failures and not ctx.should_stop():
            # Swaps only for vehicles that failed in an earlier round too: most failures are
            # solved by the next order, and a swap that fails costs two full swarms.
            swap = {j for j in failures if j in failed_before}
            failed_before.update(failures)
            failures = _repair(
                ctx,
                fixed,
                failures,
                seeds,
                settings,
                rescue=not quick,
                swap=swap,
                failed_swaps=failed_swaps,
            )
        if quick:
            quick_left = 0 if sorted(failures) == previous else quick_left - 1
            previous = sorted(failures)
        makespan = max(_finish(ctx, j, x) for j, x in fixed.items())
        score = (len(failures), makespan)
        if best is None or score < best[:2]:
            best = (len(failures), makespan, dict(fixed), list(ctx.encodings))
        if not failures or ctx.should_stop():
            break
        # Retry with each failed vehicle just before the first planned vehicle in its way (the
        # least change of order that lets it pass first); if that order was tried, with the
        # failed vehicles first, the rest in their previous order.
        order = _reorder(order, failures, blockers)
        if tuple(order) in orders_seen:
            order = failures + [j for j in order if j not in failures]
        if tuple(order) in orders_seen:  # both seen: the failed first, the rest shuffled
            rest = [j for j in order if j not in failures]
            order = failures + [rest[k] for k in ctx.rng.permutation(len(rest))]
    assert best is not None
    ctx.stages["prioritized_orders_tried"] = tried
    ctx.stages["prioritized_failures"] = best[0]
    xs = best[2]
    ctx.encodings[:] = best[3]  # the route shapes that round used
    # Shortening the makespan: not when it is already (nearly) the longest time alone.
    bound = float(np.max(solo_time)) * (1.0 + AT_BOUND)
    if best[0] == 0 and best[1] > bound:
        xs = refine(ctx, xs)
        if max(_finish(ctx, j, x) for j, x in xs.items()) > bound:
            xs = replan_latest(ctx, xs, seeds)
    return [xs[i] for i in range(n)]


def mend(ctx: SearchContext, xs: list[FloatArray], vehicles: list[int]) -> list[FloatArray] | None:
    """Re-plan only ``vehicles``, each against all the others, under the current cost settings.

    For a plan whose final check found small misses (the fine profiles run a little off the
    search grid's timing): with the larger margin the planner then asks for, re-planning the
    vehicles involved is far cheaper than searching the whole fleet again. Returns the new
    decision vectors, or None when a vehicle still finds no feasible plan.
    """
    if not vehicles:
        return None
    fixed = dict(enumerate(xs))
    settings = replace(ctx.swarm, patience=PATIENCE, settled_below=1e3)
    if _repair(ctx, fixed, list(vehicles), list(xs), settings):
        return None
    ctx.stages["mended"] = ctx.stages.get("mended", 0) + len(vehicles)
    return [fixed[i] for i in range(len(xs))]


def roundabout(ctx: SearchContext, solo_x: list[FloatArray]) -> list[FloatArray] | None:
    """All head-on vehicles keep right by one common offset, all leaving at once, if that works.

    Vehicles driving straight at each other (a swap, a crossing of lanes) each carry a keep-right
    via-point (:func:`fleetplan.routing.via.keep_right_encoding`). Moving every such via-point right
    by the same offset turns the crossing into a roundabout: for vehicles converging on one
    point from symmetric directions no delay is needed at all, which vehicle-by-vehicle planning
    with delays cannot find. A few offsets (1 to 3 separations) are evaluated jointly for the
    whole fleet in one batch; returns the feasible one of smallest makespan, or None. Only for
    fleets of up to ``ROUNDABOUT_MAX`` vehicles (the joint check is quadratic in N).
    """
    n = len(ctx.specs)
    if n > ROUNDABOUT_MAX or not all(e.timing for e in ctx.encodings):
        return None
    ring = []
    for i, enc in enumerate(ctx.encodings):
        if enc.n_via != 1 or enc.directions != (1, 1):
            continue
        chord = enc.goal[:2] - enc.start[:2]
        heading = float(np.arctan2(chord[1], chord[0]))
        turns = [np.angle(np.exp(1j * (h - heading))) for h in (enc.start[2], enc.goal[2])]
        if max(abs(t) for t in turns) < 0.05:
            ring.append((i, heading))
    if len(ring) < 2:
        return None
    sep = float(ctx.separation.max(initial=0.0))
    offsets = sep * np.array([1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0])
    fc = ctx.fleet_cost(list(range(n)))
    # Each offset twice: with the shapes found alone, and with every piece's (d1, d2) at a third
    # of its chord, the same for all (a symmetric fleet then gets a symmetric plan).
    rows = np.concatenate(
        [
            np.repeat(np.concatenate(solo_x)[None], offsets.size, axis=0),
            np.repeat(fc.initial()[None], offsets.size, axis=0),
        ]
    )
    offsets = np.tile(offsets, 2)
    for i, heading in ring:
        enc = ctx.encodings[i]
        mid = 0.5 * (enc.start[:2] + enc.goal[:2])
        right = np.array([np.sin(heading), -np.cos(heading)])
        k = fc.slices[i].start + 2 * enc.pieces  # the via-point's (x, y, heading)
        rows[:, k : k + 2] = mid + offsets[:, None] * right
        rows[:, k + 2] = heading
    rows = np.clip(rows, fc.lower, fc.upper)
    for i in range(n):  # everyone leaves at once, at full speed
        rows[:, fc.slices[i].stop - 2] = 0.0
        rows[:, fc.slices[i].stop - 1] = 1.0
    ev = fc.evaluate(rows)
    ctx.evaluations += rows.shape[0]
    ok = np.flatnonzero(ev.feasible)
    if not ok.size:
        return None
    b = int(ok[np.argmin(ev.makespan[ok])])
    ctx.stages["roundabout_offset_m"] = float(offsets[b])
    return [rows[b, sl].copy() for sl in fc.slices]


def _repair(
    ctx: SearchContext,
    fixed: dict[int, FloatArray],
    failures: list[int],
    seeds: list[FloatArray],
    settings: Any,
    *,
    rescue: bool = True,
    swap: set[int] | None = None,
    failed_swaps: set[tuple[int, int]] | None = None,
) -> list[int]:
    """Re-plan only the failed vehicles, each against all the others, before a full retry.

    A vehicle fails against the ones planned before it; the ones planned after it have since
    avoided its (infeasible) trajectory, so against the complete picture a fresh search with
    the larger swarm and (with ``rescue``) the other route shapes often succeeds. A vehicle of
    ``swap`` (default: all) that still fails is swapped with one in its way (:func:`_swap`);
    a pair (failed vehicle, vehicle in its way) in ``failed_swaps`` is not tried again, and one
    that fails is added to it. Returns the vehicles still failing.
    """
    still: list[int] = []
    failed_swaps = set() if failed_swaps is None else failed_swaps
    bigger = replace(settings, particles=ctx.swarm.particles, iterations=ctx.swarm.iterations)
    for i in failures:
        if ctx.should_stop():
            still.append(i)
            continue
        others = {j: x for j, x in fixed.items() if j != i}
        x, cost, traffic = _replan(ctx, i, others, fixed[i], seeds[i], bigger, "repair")
        if cost >= 1e3 and rescue and not ctx.should_stop():
            x, cost = _rescue(ctx, i, others, [], traffic, bigger, (x, cost), seeds)
        fixed[i] = x
        swappable = swap is None or i in swap
        if cost >= 1e3 and traffic is not None and swappable and not ctx.should_stop():
            in_way = _blockers(ctx, i, x, traffic, list(others))
            # (its path alone: the seed, unless a cached round left it another route shape)
            own = seeds[i] if seeds[i].shape[0] == ctx.encodings[i].dim else x
            in_way += [j for j in _goals_on_path(ctx, i, own, list(others)) if j not in in_way]
            # A pair whose swap failed in an earlier round is not tried again: the same few
            # vehicles fail round after round (obstacle 20 ex0: 11 of 21 swaps were repeats),
            # and a swap costs up to two full swarms.
            for b in [b for b in in_way[:SWAP_TRIES] if (i, b) not in failed_swaps]:
                if _swap(ctx, fixed, i, b, seeds, bigger):
                    cost = 0.0
                    break
                if not ctx.should_stop():
                    failed_swaps.add((i, b))
        if cost >= 1e3:
            still.append(i)
    ctx.stages["repaired"] = ctx.stages.get("repaired", 0) + len(failures) - len(still)
    return still


def _replan(
    ctx: SearchContext,
    i: int,
    others: dict[int, FloatArray],
    current: FloatArray,
    seed: FloatArray,
    settings: Any,
    label: str,
    vanish: frozenset[int] = frozenset(),
) -> tuple[FloatArray, float, Traffic | None]:
    """One swarm for vehicle i against all ``others`` (planned), free to wait until they have
    all stopped, started from ``current`` and from ``seed`` leaving at a spread of delays.
    Returns its best decision vector, cost and the traffic it was planned against."""
    horizon = max([_finish(ctx, j, x) for j, x in others.items()] + [0.0])
    _allow_wait(ctx, i, horizon)
    traffic = _traffic(ctx, [i], others, [], horizon, vanish)
    fc = ctx.fleet_cost([i], traffic)
    seed_rows = _seeds(seed, ctx.encodings[i].delay_max, settings.particles // 2)
    rows = [r for r in (current[None], seed_rows) if r.shape[1] == fc.dim]
    x, cost = ctx.run_swarm(fc, f"{label} {ctx.specs[i].id}", np.vstack(rows), settings)
    return x, cost, traffic


def _goals_on_path(ctx: SearchContext, i: int, x: FloatArray, others: list[int]) -> list[int]:
    """The vehicles of ``others`` whose goal discs vehicle i's path ``x`` runs through (closer
    than separation plus the search's margin), in the order of ``others``.

    A failed plan may show no close approach at all (it swerved out of the workspace, or into
    an obstacle, to keep clear), so the blockers of its own path are found this way too.
    """
    pts = ctx.track(i, x)[0].points[0]  # (M, 2)
    out = []
    for j in others:
        goal = np.asarray(ctx.scenario.vehicles[j].goal[:2], dtype=float)
        reach = ctx.separation[i, j] + ctx.cost.margin
        if float(np.min(np.linalg.norm(pts - goal, axis=1))) < reach:
            out.append(j)
    return out


def _swap(
    ctx: SearchContext,
    fixed: dict[int, FloatArray],
    i: int,
    b: int,
    seeds: list[FloatArray],
    settings: Any,
) -> bool:
    """Let failed vehicle i pass ahead of vehicle b, then re-plan b to arrive after it.

    In a dense fleet two vehicles often each park on the other's way: whichever is planned
    first arrives, and the second finds its path blocked by that goal whatever order is tried.
    Vehicle i is re-planned against everyone, with b as traffic only until b arrives (so i
    avoids b on the way, but may pass b's goal after b would have arrived); then b is re-planned
    against everyone including the new i, with time to wait (departure delay, speed scale) so
    that it arrives after i has passed. Both are kept only if both plans are feasible; returns
    whether they were (``fixed`` is updated in place).
    """
    others = {j: x for j, x in fixed.items() if j != i}
    ahead = f"swap (past {ctx.specs[b].id})"
    xi, cost, _ = _replan(ctx, i, others, fixed[i], seeds[i], settings, ahead, frozenset({b}))
    if cost >= 1e3 or ctx.should_stop():
        return False
    others = {j: x for j, x in fixed.items() if j != b} | {i: xi}
    saved = ctx.encodings[b]
    # b's seeds are its own plan leaving at a spread of delays, up to when all others are done.
    behind = f"swap (after {ctx.specs[i].id})"
    xb, cost, _ = _replan(ctx, b, others, fixed[b], fixed[b], settings, behind)
    if cost >= 1e3:
        ctx.encodings[b] = saved
        return False
    fixed[i] = xi
    fixed[b] = xb
    ctx.stages["swapped"] = ctx.stages.get("swapped", 0) + 1
    return True


def _rescue(
    ctx: SearchContext,
    i: int,
    fixed: dict[int, FloatArray],
    parked: list[int],
    traffic: Traffic | None,
    settings: Any,
    current: tuple[FloatArray, float],
    seeds: list[FloatArray],
) -> tuple[FloatArray, float]:
    """Other route shapes for vehicle i, routed around the planned vehicles' goals.

    Planned vehicles end parked at their goals and unplanned ones start parked at their starts:
    for routing (not for the cost, which has them as traffic) those become circles of radius
    separation - own radius, and every route shape of :func:`candidate_encodings` is searched
    against the traffic by successive halving. The encoding changes only if that finds a better
    particle; then ``seeds[i]`` becomes that particle leaving at once, for later rounds.
    """
    from fleetplan.geometry.obstacles import ObstacleField
    from fleetplan.planner import _successive_halving
    from fleetplan.routing.via import candidate_encodings

    base = ctx.obstacles
    others = list(fixed) + parked
    centers = [ctx.scenario.vehicles[j].goal[:2] for j in fixed] + [
        ctx.scenario.vehicles[j].start[:2] for j in parked
    ]
    radii = [max(ctx.separation[i, j] - ctx.specs[i].radius, 1e-3) for j in others]
    # Only nearby parked discs matter to the route; far ones would only slow the router down.
    extended = ObstacleField(
        np.vstack([base.centers, np.asarray(centers, dtype=float).reshape(-1, 2)]),
        np.concatenate([base.radii, np.asarray(radii, dtype=float)]),
        base.polygons,
        base.workspace,
        base.index_of_circle + tuple(-3 for _ in others),
        base.index_of_polygon,
    )
    enc0 = ctx.encodings[i]
    cands = [
        c.with_timing(True, enc0.delay_max)
        for c in candidate_encodings(
            ctx.scenario, extended, i, RESCUE_EXPANSIONS, RESCUE_EXPANSIONS
        )
    ]
    cost_settings = ctx.cost
    saved = ctx.encodings[i]
    best_cost, best_x, best_enc = _successive_halving(ctx, i, cands, cost_settings, traffic=traffic)
    if best_cost < current[1]:
        ctx.encodings[i] = best_enc
        # A new route shape: later rounds start vehicle i from it, leaving at once.
        seeds[i] = best_x.copy()
        seeds[i][-2:] = (0.0, 1.0)
        return best_x, best_cost
    ctx.encodings[i] = saved
    return current


def refine(ctx: SearchContext, xs: dict[int, FloatArray]) -> dict[int, FloatArray]:
    """Joint swarm steps on the vehicles that determine the makespan, the rest held fixed."""
    n = len(xs)
    improved_rounds = 0
    for _ in range(REFINE_ROUNDS):
        if ctx.should_stop():
            break
        finish = np.array([_finish(ctx, i, xs[i]) for i in range(n)])
        makespan = float(finish.max())
        late = [int(i) for i in np.argsort(-finish) if finish[i] >= 0.9 * makespan][:REFINE_GROUP]
        others = {j: xs[j] for j in range(n) if j not in late}
        traffic = _traffic(ctx, late, others, [], max((finish[j] for j in others), default=0.0))
        fc: FleetCost = ctx.fleet_cost(late, traffic)
        current = np.concatenate([xs[i] for i in late])
        # Twice the iterations: the refined vehicles are few and decide the makespan.
        refine_settings = replace(ctx.swarm, iterations=2 * ctx.swarm.iterations)
        x, _ = ctx.run_swarm(fc, "refine", current[None], refine_settings)
        ev = fc.evaluate(x[None])
        new_late = float(ev.finish.max())
        rest = float(max((finish[j] for j in others), default=0.0))
        if ev.violation[0] <= 0 and max(new_late, rest) < makespan - 1e-6:
            for i, sl in zip(late, fc.slices):
                xs[i] = x[sl]
            improved_rounds += 1
        else:
            break
    ctx.stages["refine_rounds_improved"] = improved_rounds
    return xs


def replan_latest(
    ctx: SearchContext, xs: dict[int, FloatArray], seeds: list[FloatArray]
) -> dict[int, FloatArray]:
    """Large-neighbourhood search on the makespan: re-plan the latest vehicle and two neighbours.

    The vehicle that finishes last and two vehicles drawn (seeded) from those whose paths come
    within reach of its path are taken out; the latest is planned first against the rest (the
    two still parked at their starts), then the two against everyone. The new plans are kept
    only if all three are feasible and the makespan drops. Up to ``REPLAN_ROUNDS`` rounds within
    the time limit, ending after ``REPLAN_PATIENCE`` rounds in a row without a gain; a group
    already tried is not tried again.
    """
    n = len(xs)
    settings = ctx.swarm
    improved = 0
    misses = 0
    tried: set[tuple[int, ...]] = set()
    for _ in range(REPLAN_ROUNDS):
        if ctx.should_stop() or misses >= REPLAN_PATIENCE:
            break
        finish = np.array([_finish(ctx, i, xs[i]) for i in range(n)])
        late = int(np.argmax(finish))
        makespan = float(finish[late])
        near = _path_neighbours(ctx, xs, late)
        pool = [j for j in near if j != late]
        if not pool:
            break
        pick = ctx.rng.choice(len(pool), size=min(2, len(pool)), replace=False)
        group = (late, *sorted(int(pool[k]) for k in pick))
        if group in tried:
            continue
        tried.add(group)
        new = dict(xs)
        ok = True
        for rank, i in enumerate(group):
            parked = list(group[rank + 1 :])
            others = {j: new[j] for j in range(n) if j not in group[rank:]}
            horizon = max([_finish(ctx, j, x) for j, x in others.items()] + [0.0])
            traffic = _traffic(ctx, [i], others, parked, horizon)
            fc = ctx.fleet_cost([i], traffic)
            seed_rows = _seeds(seeds[i], ctx.encodings[i].delay_max, settings.particles // 2)
            # (a round's rescue may have changed seeds[i]'s route shape since the best round)
            rows = np.vstack([r for r in (new[i][None], seed_rows) if r.shape[1] == fc.dim])
            x, cost = ctx.run_swarm(fc, f"re-plan {ctx.specs[i].id}", rows, settings)
            if cost >= 1e3 or _finish(ctx, i, x) >= makespan - 1e-6:
                ok = False
                break
            new[i] = x
        if ok:
            xs = new
            improved += 1
            misses = 0
        else:
            misses += 1
    ctx.stages["replan_rounds_improved"] = improved
    return xs


def _path_neighbours(ctx: SearchContext, xs: dict[int, FloatArray], i: int) -> list[int]:
    """Vehicles whose search-grid paths come within separation of vehicle i's path."""
    pi = ctx.track(i, xs[i])[0].points[0]
    out = []
    for j, x in xs.items():
        if j == i:
            continue
        pj = ctx.track(j, x)[0].points[0]
        d = np.linalg.norm(pi[:, None, :] - pj[None, :, :], axis=-1).min()
        if d < ctx.separation[i, j] + 1e-9:
            out.append(j)
    return out
