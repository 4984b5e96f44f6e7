"""Planning a fleet: compile the problem, every vehicle alone, a fleet strategy, the final plan.

``plan(scenario)``:

1. :func:`compile_problem`: the scenario's vehicles, limits, obstacles, separation and settings
   as one frozen :class:`~fleetplan.search.problem.Problem`, the only thing the search reads.
2. :func:`~fleetplan.search.solo.solo_optimum`: every vehicle's best path alone; its time is
   the vehicle's lower bound and its path the fleet search's warm start.
3. A strategy: ``joint`` (the paper, Section III-D; :mod:`fleetplan.search.joint`) or
   ``prioritized`` (:mod:`fleetplan.search.prioritized`); ``auto``: joint up to ``JOINT_MAX``
   vehicles.
4. :func:`~fleetplan.search.build.build_plan`: fine profiles on one common time grid, checked
   again from the samples. When only small misses remain, the search asks for more room and
   runs again (up to ``MARGIN_RETRIES`` times).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.routing.via import boxed_in
from fleetplan.search.build import BuiltPlan, build_plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import Budget, ProgressFn, SearchContext
from fleetplan.search.joint import joint_strategy
from fleetplan.search.prioritized.rounds import prioritized_strategy
from fleetplan.search.problem import BodySetup, Problem
from fleetplan.search.record import Outcome, StageRecord
from fleetplan.search.solo import solo_optimum

__all__ = ["METHODS", "ProgressFn", "compile_problem", "plan"]

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

JOINT_MAX = 3
MARGIN_RETRIES = 2
REPAIRABLE = ("separation", "obstacle", "workspace", "curvature")
#: A final-check violation smaller than this (m, or relative curvature) is a miss of the fine
#: profiles' timing off the search grid's, repaired with a larger search margin.
SMALL_MISS = 0.25
METHODS = ("auto", "joint", "prioritized")
#: With a time limit, the search ends early enough for the final plan to be built within it:
#: fine profiles, sampling on the common grid and the final check took 8e-6 s per vehicle and
#: result sample alone (50 vehicles, 6200 samples: 2.5 s), and up to twice that in a batch
#: beside another worker; for a makespan guessed at 2 x the longest time alone, at most
#: ``BUILD_RESERVE_MAX`` of the limit. A build that needs more than its reserve gives up fine
#: grids to end by the limit all the same (:mod:`fleetplan.search.pacing`).
BUILD_SECONDS_PER_SAMPLE = 1.6e-5
BUILD_RESERVE_MAX = 0.3

Strategy = Callable[[SearchContext, Candidate, FloatArray, Sequence[int]], Outcome]
STRATEGIES: dict[str, Strategy] = {"joint": joint_strategy, "prioritized": prioritized_strategy}


def compile_problem(scenario: Scenario) -> Problem:
    """The :class:`~fleetplan.search.problem.Problem` of ``scenario`` (compiled once)."""
    n = len(scenario.vehicles)
    return Problem.from_model(
        name=scenario.name,
        vehicles=scenario.vehicles,
        limits=[scenario.vehicle_limits(i) for i in range(n)],
        obstacles=scenario.obstacles,
        workspace=scenario.workspace,
        separation=scenario.separation_matrix(),
        config=scenario.planner,
        bodies=BodySetup(
            tuple(scenario.vehicle_footprint(i) for i in range(n)),
            scenario.min_clearance,
            bool(scenario.min_separation),
        ),
    )


def plan(
    scenario: Scenario,
    *,
    seed: int | None = None,
    dt: float = 0.01,
    method: str | None = None,
    time_limit: float | None = None,
    progress: ProgressFn | None = None,
    interrupted: Callable[[], bool] | None = None,
    output_s_per_sample: float = 0.0,
) -> Plan:
    """Plan every vehicle of ``scenario``; returns a frozen :class:`fleetplan.model.result.Plan`.

    ``seed`` overrides ``scenario.planner.seed``; ``dt`` (s) is the spacing of the result's
    common time grid (at most; it is shrunk so the grid ends exactly at the makespan);
    ``method`` overrides ``scenario.planner.method``; ``time_limit`` (s) ends the search with the
    best plan so far; ``interrupted()`` returning True does the same (Ctrl-C in the CLI).
    The plan is then returned by the limit (or within about 0.8 s of the interrupt), sampled
    more coarsely than ``dt`` if time is short (``planner["build_paced"]``), counting
    ``output_s_per_sample`` (s) per vehicle and sample that the caller spends on it after.
    """
    start_clock = time.perf_counter()
    cfg = scenario.planner
    seed = cfg.seed if seed is None else int(seed)
    method = cfg.method if method is None else method
    _check_options(method, dt, output_s_per_sample)
    limit = time_limit if time_limit is not None else cfg.time_limit
    problem = compile_problem(scenario)
    if method == "auto":
        method = "joint" if problem.size <= JOINT_MAX else "prioritized"
    deadline = start_clock + (limit if limit is not None else np.inf)
    budget = Budget(deadline, interrupted, end=deadline, output_s_per_sample=output_s_per_sample)
    ctx = SearchContext.start(problem, seed, budget, progress)
    solo = solo_optimum(ctx)
    ctx, record = _reserve_build_time(ctx, limit, solo.times, dt)
    record = replace(record, boxed_in=_warn_boxed_in(problem))
    start = solo.best
    if problem.timing:
        # Departure delays and speed scales: some conflicts cannot be solved by path shape
        # alone (a head-on swap has every control point on one line).
        start = start.with_timing(float(max(np.max(solo.times), 1.0)))
    ctx, final, built, found = _search_and_build(ctx, STRATEGIES[method], start, solo.times, dt)
    record = record.merged(found)
    shapes = dict(zip(problem.ids, final.route_shapes))
    stages = {**replace(record, route_shapes=shapes).info(), **ctx.counters.info()}
    wall = time.perf_counter() - start_clock
    info = {
        "seed": seed,
        "method": method,
        "cost": cfg.cost,
        "particles": cfg.particles,
        "iterations": cfg.iterations,
        "evaluations": ctx.counters.evaluations,
        "wall_time_s": wall,
        **_run_facts(scenario, problem, ctx),
        **_bounds(problem, solo.times, built.plan.makespan),
        **stages,
    }
    return replace(built.plan, planner=info)


def _run_facts(scenario: Scenario, problem: Problem, ctx: SearchContext) -> dict[str, Any]:
    """Whether timing was searched and the search stopped early, and what the conversion of
    the scenario adjusted (obstacles shrunk, map edges moved to fit the start and goal bodies)."""
    facts: dict[str, Any] = {"timing": problem.timing, "stopped_early": ctx.should_stop()}
    if scenario.adjustments:
        facts["adjustments"] = [a.to_dict() for a in scenario.adjustments]
    return facts


def _check_options(method: str, dt: float, output_s_per_sample: float) -> None:
    if method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
    if not (np.isfinite(output_s_per_sample) and output_s_per_sample >= 0):
        raise ValueError(f"output_s_per_sample: must be >= 0 s, got {output_s_per_sample!r}")


def _reserve_build_time(
    ctx: SearchContext, limit: float | None, solo_time: FloatArray, dt: float
) -> tuple[SearchContext, StageRecord]:
    """With a time ``limit`` (s), the context whose search ends early enough to build the
    final plan within it (see ``BUILD_SECONDS_PER_SAMPLE``), and the reserve recorded."""
    if limit is None:
        return ctx, StageRecord()
    samples = 2.0 * float(np.max(solo_time)) / dt
    reserve = min(BUILD_SECONDS_PER_SAMPLE * ctx.problem.size * samples, BUILD_RESERVE_MAX * limit)
    budget = replace(ctx.budget, deadline=ctx.budget.deadline - reserve)
    return replace(ctx, budget=budget), StageRecord(build_reserve_s=reserve)


def _search_and_build(
    ctx: SearchContext, strategy: Strategy, start: Candidate, solo_time: FloatArray, dt: float
) -> tuple[SearchContext, Candidate, BuiltPlan, StageRecord]:
    """The strategy from ``start``, then the final plan; again with a larger margin while the
    final check finds only small misses (the fine final profiles run a little off the search
    grid's timing, and that alone can bring a pair too close, or graze an obstacle or the
    curvature limit). Returns the context last used, the candidate built, the plan and the
    stages' record."""
    record = StageRecord()
    involved: list[int] = []
    ids = ctx.problem.ids
    for attempt in range(MARGIN_RETRIES + 1):
        if ctx.should_stop():  # out of time already: the paths alone are the best so far
            outcome = Outcome(start, StageRecord())
        else:
            outcome = strategy(ctx, start, solo_time, involved)
        record = record.merged(outcome.record)
        built = build_plan(ctx, outcome.candidate, dt, record.prioritized_failures or 0)
        record = replace(record, final_timing=built.timing, build_paced=built.paced)
        violations = built.plan.violations
        close = [v for v in violations if v.kind in REPAIRABLE and v.amount < SMALL_MISS]
        if built.plan.feasible or len(close) != len(violations) or ctx.should_stop():
            break
        if attempt == MARGIN_RETRIES:
            break
        worst = max((v.amount for v in close if v.kind != "curvature"), default=0.0)
        cost = replace(
            ctx.cost,
            margin=max(2.0 * ctx.cost.margin, 2.0 * worst + ctx.cost.margin),
            curvature_margin=min(2.0 * ctx.cost.curvature_margin, 0.2),
        )
        ctx = replace(ctx, cost=cost)
        record = replace(record, margin_retries=attempt + 1, search_margin_m=cost.margin)
        start = outcome.candidate
        involved = sorted({ids.index(v) for c in close for v in c.vehicles if v in ids})
    return ctx, outcome.candidate, built, record


def _warn_boxed_in(problem: Problem) -> dict[str, dict[str, float]] | None:
    """The vehicles whose start or goal is boxed in (see routing.via.boxed_in), warned about;
    None when there are none."""
    boxed = boxed_in(problem.vehicles, problem.limits, problem.obstacles)
    # Such a vehicle's only way out is a shuffle route (many short back-and-forth pieces,
    # routing.via.candidate_encodings); where the search's lattice finds none, nothing gets
    # it out: say so rather than only failing.
    for vid, where in boxed.items():
        for name, m in where.items():
            log.warning(
                "%s's %s is boxed in: it can drive only %.2f m from it along any arc "
                "(only a route of short back-and-forth pieces can get it out)",
                vid,
                name,
                m,
            )
    return boxed or None


def _bounds(problem: Problem, solo_time: FloatArray, makespan: float) -> dict[str, object]:
    """Each vehicle's time alone, the largest (a lower bound of the makespan) and the ratio."""
    lower = float(np.max(solo_time))
    return {
        "lower_bounds": {vid: float(t) for vid, t in zip(problem.ids, solo_time)},
        "lower_bound": lower,
        "makespan_ratio": makespan / lower if lower > 0 else float("nan"),
    }
