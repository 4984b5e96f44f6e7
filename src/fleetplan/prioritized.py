"""Prioritised planning with joint refinement, for fleets beyond a handful of vehicles.

One swarm over 2 x N (or more) dimensions does not scale, so vehicles are planned one at a time,
each with a small swarm over its own path shape, departure delay and speed scale, against the
vehicles planned before it as moving obstacles (:class:`fleetplan.cost.Traffic`) and the ones
still to plan as discs parked at their starts (they are there at t = 0 whatever they do later).

Order heuristic: the vehicle with the longest time alone goes first (it has the least slack, and
the makespan is at least its time); ties by id. When a vehicle finds no feasible plan, it moves to
the front of the order and the round starts again (up to ``RETRIES`` orders, within the time
limit); the best round (fewest failures, then makespan) is kept.

Then joint refinement: the vehicles that finish last (within 2 % of the makespan, at most
``REFINE_GROUP``) are searched jointly against all others, a few rounds, keeping a change only
when the plan stays feasible and the makespan shrinks.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fleetplan.cost import FleetCost, Traffic
from fleetplan.profile import sample_grid_points

if TYPE_CHECKING:
    from fleetplan.planner import SearchContext

FloatArray = NDArray[np.float64]

RETRIES = 3
REFINE_GROUP = 3
REFINE_ROUNDS = 3
SOLO_PARTICLES = 20
SOLO_ITERATIONS = 30


def priority_order(ids: list[str], solo_time: FloatArray) -> list[int]:
    """Longest time alone first; ties broken by id so the order is reproducible."""
    return sorted(range(len(ids)), key=lambda i: (-float(solo_time[i]), ids[i]))


def _trajectory(ctx: SearchContext, i: int, x: FloatArray, times: FloatArray) -> FloatArray:
    """Vehicle i's positions ``(K, 2)`` at ``times`` on the search grid."""
    fc = ctx.fleet_cost([i])
    grid, prof, delay, scale = fc.profiles(np.asarray(x)[None])[0]
    return sample_grid_points(prof, grid.points, times, delay, scale)[0]


def _finish(ctx: SearchContext, i: int, x: FloatArray) -> float:
    return float(ctx.fleet_cost([i]).evaluate(np.asarray(x)[None]).finish[0, 0])


def _traffic(
    ctx: SearchContext, free: list[int], fixed: dict[int, FloatArray], parked: list[int], horizon: float
) -> Traffic | None:
    """Moving obstacles for ``free``: ``fixed`` (planned) vehicles and ``parked`` ones at start."""
    others = list(fixed) + parked
    if not others:
        return None
    dt = ctx.cost.dt_check
    times = np.arange(int(np.ceil(horizon / dt)) + 2) * dt
    pos = [_trajectory(ctx, j, x, times) for j, x in fixed.items()]
    for j in parked:
        # A vehicle still to plan is at its start at t = 0 whatever it does later; it is kept
        # there for the time it needs to drive clear of it (twice the separation from rest),
        # after which it is out of the picture (its own turn will avoid the others).
        start = np.asarray(ctx.scenario.vehicles[j].start[:2], dtype=float)
        clear = 2.0 * float(ctx.separation[j].max(initial=0.0)) + 2.0 * ctx.specs[j].radius
        t_park = float(np.sqrt(2.0 * clear / ctx.specs[j].a_t_max))
        track = np.broadcast_to(start, (times.size, 2)).copy()
        track[times > t_park] = start + 1.0e9
        pos.append(track)
    a_bound = np.array([ctx.specs[j].a_bound for j in list(fixed)] + [0.0] * len(parked))
    sep = ctx.separation[np.ix_(free, others)]
    return Traffic(np.stack(pos), a_bound, sep, dt)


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
    order = priority_order(ids, solo_time)
    settings = replace(
        ctx.swarm,
        particles=min(ctx.swarm.particles, SOLO_PARTICLES),
        iterations=min(ctx.swarm.iterations, SOLO_ITERATIONS),
    )
    best: tuple[int, float, dict[int, FloatArray]] | None = None
    tried = 0
    for attempt in range(RETRIES):
        tried += 1
        fixed: dict[int, FloatArray] = {}
        failures: list[int] = []
        for rank, i in enumerate(order):
            parked = [j for j in order[rank + 1 :]]
            horizon = max([_finish(ctx, j, x) for j, x in fixed.items()] + [float(solo_time.max())])
            horizon = 2.0 * horizon + ctx.encodings[i].delay_max
            traffic = _traffic(ctx, [i], fixed, parked, horizon)
            fc = ctx.fleet_cost([i], traffic)
            initial = _seeds(solo_x[i], ctx.encodings[i].delay_max, settings.particles // 2)
            x, cost = ctx.run_swarm(fc, f"vehicle {rank + 1}/{n} ({ids[i]})", initial, settings)
            fixed[i] = x
            if cost >= 1e3:
                failures.append(i)
            if ctx.should_stop():
                for j in order[rank + 1 :]:
                    fixed[j] = solo_x[j]
                    failures.append(j)
                break
        makespan = max(_finish(ctx, j, x) for j, x in fixed.items())
        score = (len(failures), makespan)
        if best is None or score < best[:2]:
            best = (len(failures), makespan, dict(fixed))
        if not failures or ctx.should_stop():
            break
        # Retry with the failed vehicles first, the rest in their previous order.
        order = failures + [j for j in order if j not in failures]
    assert best is not None
    ctx.stages["prioritized_orders_tried"] = tried
    ctx.stages["prioritized_failures"] = best[0]
    xs = best[2]
    if best[0] == 0:
        xs = refine(ctx, xs)
    return [xs[i] for i in range(n)]


def refine(ctx: SearchContext, xs: dict[int, FloatArray]) -> dict[int, FloatArray]:
    """Joint swarm steps on the vehicles that determine the makespan, the rest held fixed."""
    n = len(xs)
    improved_rounds = 0
    for _ in range(REFINE_ROUNDS):
        if ctx.should_stop():
            break
        finish = np.array([_finish(ctx, i, xs[i]) for i in range(n)])
        makespan = float(finish.max())
        late = [int(i) for i in np.argsort(-finish) if finish[i] >= 0.98 * makespan][:REFINE_GROUP]
        others = {j: xs[j] for j in range(n) if j not in late}
        traffic = _traffic(ctx, late, others, [], 2.0 * makespan)
        fc: FleetCost = ctx.fleet_cost(late, traffic)
        current = np.concatenate([xs[i] for i in late])
        x, cost = ctx.run_swarm(fc, "refine", current[None])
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
