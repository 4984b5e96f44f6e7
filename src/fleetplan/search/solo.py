"""Every vehicle alone: its best route shape and path with no other vehicle about.

A dense grid over (d1, d2) refined by zooming, or a few swarms over several route shapes
(successive halving) when the path has via-points or there are several shapes. The time alone
is the vehicle's lower bound on the makespan and its path the fleet search's warm start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.motion.profile import DEFAULT_DS
from fleetplan.routing.via import candidate_encodings
from fleetplan.search.build import vehicle_plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import FleetCost, Traffic
from fleetplan.search.pacing import PROFILE_DS_M

FloatArray = NDArray[np.float64]

#: With a time limit, the solo stage aims to use at most this share of it (the rest is for
#: the fleet); its swarms are shortened as needed (``effort`` of :func:`successive_halving`).
SOLO_SHARE = 0.3
MIN_SOLO_EFFORT = 0.15
#: Iterations of the rounds of :func:`successive_halving` (times its ``effort``, at least 2).
HALVING_ROUNDS = (8, 20, 40)


@dataclass(frozen=True, eq=False)
class ShapeChoice:
    """The best route shape ``encoding`` found, its decision vector ``x`` and ``cost``."""

    cost: float
    x: FloatArray
    encoding: VehicleEncoding


@dataclass(frozen=True, eq=False)
class SoloResult:
    """Each vehicle alone: its chosen route shape and path (``best``) and ``times`` ``(V,)``,
    its finish time (s) on the fine final grid, the same measure as the plan's finish times."""

    best: Candidate
    times: FloatArray


def solo_optimum(ctx: SearchContext) -> SoloResult:
    """Best route shape, decision vector and finish time of every vehicle alone.

    Each route shape of :func:`fleetplan.routing.via.candidate_encodings` is searched (forward
    only, or with reverse gear also backing out and in) and the best one becomes the vehicle's
    encoding. The search runs on a grid twice as fine as the fleet search (one vehicle is cheap);
    with a time limit, the stage shrinks its swarms to stay within ``SOLO_SHARE`` of it (this
    makes a time-limited search depend on the machine's speed).
    """
    problem = ctx.problem
    n = problem.size
    clock = time.perf_counter()
    stage_end = clock + SOLO_SHARE * (ctx.budget.deadline - clock)
    effort = 1.0
    chosen: list[ShapeChoice] = []
    times = np.zeros(n)
    for i in range(n):
        if ctx.should_stop():
            rest, times[i:] = unsearched(ctx, range(i, n))
            chosen += rest
            break
        best = best_shape(ctx, i, effort)
        now = time.perf_counter()
        if np.isfinite(stage_end) and i + 1 < n:
            share = max(stage_end - now, 0.0) / (n - i - 1)
            effort = float(np.clip(effort * share / max(now - clock, 1e-3), MIN_SOLO_EFFORT, 1.0))
        clock = now
        chosen.append(best)
        nodes = ctx.cost.nodes_per_piece
        if ctx.should_stop():
            # Out of time: the search grid's time (the fleet search profiles it anyway).
            times[i] = ctx.finish(i, best.encoding, best.x)
            continue
        # Behind time, the time alone on a coarser grid (a fine profile costs milliseconds).
        ds = DEFAULT_DS if effort >= 1.0 else PROFILE_DS_M[1]
        times[i] = vehicle_plan(best.encoding, best.x, problem.limits[i], nodes, ds=ds).finish
    best_plan = Candidate.of([c.encoding for c in chosen], [c.x for c in chosen])
    return SoloResult(best_plan, times)


def unsearched(ctx: SearchContext, free: range) -> tuple[list[ShapeChoice], FloatArray]:
    """Out of time: vehicles ``free`` on their initial route shapes, unsearched, and their
    finish times (s) on the search grid, profiled in one batch (one at a time took a quarter
    of a second after a Ctrl-C at 1000 vehicles). Their tracks go to the context's cache."""
    encodings = ctx.problem.encodings
    fc = ctx.fleet_cost(encodings, free)
    x = fc.initial()
    tracks = fc.profiles(x[None])
    choices = []
    for i, track, sl in zip(free, tracks, fc.slices):
        ctx.tracks.put(i, encodings[i], x[sl], track)
        choices.append(ShapeChoice(float("nan"), x[sl], encodings[i]))
    return choices, np.array([float(t.finish[0]) for t in tracks])


def best_shape(ctx: SearchContext, i: int, effort: float = 1.0) -> ShapeChoice:
    """Vehicle i's best route shape alone; the first shape is its initial route (with its
    keep-right via-point for head-on pairs)."""
    problem = ctx.problem
    if ctx.should_stop():  # out of time: the initial route shape, unsearched
        fc = ctx.solo_cost(i, problem.encodings[i])
        return ShapeChoice(float(fc(fc.initial()[None])[0]), fc.initial(), problem.encodings[i])
    extra = candidate_encodings(problem.vehicles[i], problem.limits[i], problem.obstacles)[1:]
    cands = [problem.encodings[i], *extra]
    if len(cands) == 1 and cands[0].dim == 2:
        fc = ctx.solo_cost(i, cands[0])
        # Behind time (effort < 1), a coarser grid and fewer zooms: 2520 evaluations at full
        # effort, 630 at the least.
        n, starts, rounds = (24, 6, 4) if effort >= 1.0 else (12, 2, 3)
        x, cost = zoom_grid(fc, n, starts, rounds)
        ctx.counters.evaluations += fc.evaluations
        return ShapeChoice(cost, x, cands[0])
    return successive_halving(ctx, i, cands, effort=effort)


def successive_halving(
    ctx: SearchContext,
    i: int,
    cands: list[VehicleEncoding],
    traffic: Traffic | None = None,
    effort: float = 1.0,
) -> ShapeChoice:
    """Solo swarms over several route shapes: short runs for all, longer for the better half.

    Rounds of 8, 20 and 40 iterations (times ``effort``, at least 2): after the first only the
    best quarter of the shapes (at least three) go on, after the second the best two; each
    survivor continues from its best particle. ``traffic``: planned vehicles to avoid.
    """
    alive = [(enc, ctx.solo_cost(i, enc, traffic)) for enc in cands]
    starts = [fc.initial() for _, fc in alive]
    results: list[ShapeChoice] = []
    label = f"alone {ctx.problem.specs[i].id}"
    for rnd, iters in enumerate(HALVING_ROUNDS):
        iters = max(2, round(iters * effort))
        swarm = replace(ctx.swarm, particles=max(ctx.swarm.particles, 20), iterations=iters)
        results = []
        for (enc, fc), x0 in zip(alive, starts):
            run = ctx.run_swarm(fc, label, x0[None], swarm)
            results.append(ShapeChoice(run.cost, run.x, enc))
        order = np.argsort([r.cost for r in results], kind="stable")
        survivors = (max(3, (len(order) + 3) // 4), 2, 1)[rnd]
        keep = order[:survivors]
        alive = [alive[k] for k in keep]
        starts = [results[k].x for k in keep]
        results = [results[k] for k in keep]
        if len(alive) == 1 and rnd >= 1 and len(cands) == 1:
            break
    return min(results, key=lambda r: r.cost)


def zoom_grid(
    fc: FleetCost, n: int = 24, starts: int = 6, rounds: int = 4
) -> tuple[FloatArray, float]:
    """Minimise a 2-D cost: a dense n x n grid, then multi-start zooming.

    The ``starts`` best grid points that are local minima of the grid each get a grid of 9 x 9
    shrunk around them, ``rounds`` times, all starts in one batch; paths of two bends have
    several basins, and a single zoom can settle in the wrong one. Returns the best point
    ``(2,)`` and its cost.
    """
    lo, hi = fc.lower, fc.upper
    g0 = np.linspace(lo[0], hi[0], n)
    g1 = np.linspace(lo[1], hi[1], n)
    grid = np.stack(np.meshgrid(g0, g1, indexing="ij"), axis=-1).reshape(-1, 2)
    cost = fc(grid).reshape(n, n)
    order = _local_minima(cost)[:starts]
    centres = grid[order]  # (S, 2)
    best = cost.ravel()[order]
    half = np.broadcast_to((hi - lo) / n, centres.shape).copy()
    offsets = np.stack(np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 9)), axis=-1).reshape(
        -1, 2
    )
    for _ in range(rounds):
        pts = np.clip(centres[:, None, :] + offsets[None] * half[:, None, :], lo, hi)  # (S, 81, 2)
        c = fc(pts.reshape(-1, 2)).reshape(pts.shape[:2])
        k = c.argmin(axis=1)
        improved = c[np.arange(len(k)), k] < best
        centres = np.where(improved[:, None], pts[np.arange(len(k)), k], centres)
        best = np.minimum(best, c[np.arange(len(k)), k])
        half = half / 3.0
    j = int(np.argmin(best))
    return centres[j], float(best[j])


def _local_minima(cost: FloatArray) -> NDArray[np.intp]:
    """Flat indices of the grid points ``(n, n)`` no higher than their 8 neighbours, lowest
    first."""
    n = cost.shape[0]
    padded = np.pad(cost, 1, constant_values=np.inf)
    neighbours = np.min(
        [
            padded[1 + di : n + 1 + di, 1 + dj : n + 1 + dj]
            for di in (-1, 0, 1)
            for dj in (-1, 0, 1)
            if di or dj
        ],
        axis=0,
    )
    local = np.flatnonzero((cost <= neighbours).ravel())
    return local[np.argsort(cost.ravel()[local])]
