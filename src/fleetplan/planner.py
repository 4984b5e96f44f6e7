"""Planning a fleet: the paper's joint swarm, prioritised planning, and the final trajectory.

``plan(scenario)``:

1. For every vehicle alone, the best path (no other vehicles): a dense grid over (d1, d2)
   refined by zooming, or a small swarm when the path has via-points. Its time is the vehicle's
   lower bound and its path the swarm's warm start.
2. ``joint`` (the paper, Section III-D): one swarm over all vehicles' variables, cost of
   :mod:`fleetplan.search.cost`. ``prioritized``: vehicles one at a time against the planned ones
   (see :mod:`fleetplan.search.prioritized`). ``auto``: joint up to ``JOINT_MAX`` vehicles.
3. The best particle is re-profiled on a fine arc-length grid, sampled exactly on one uniform time
   grid shared by all vehicles, and checked again from those samples (separation in continuous
   time, clearance, curvature); any violation is reported with the vehicles, time and place.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.bezier import BezierPath, PathGrid, discretise
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.result import Plan, Samples, VehicleTrajectory, Violation
from fleetplan.motion.profile import (
    VelocityProfile,
    fine_nodes_per_piece,
    profile_on_grid,
    time_optimal_profile,
)
from fleetplan.search.cost import (
    CostSettings,
    FleetCost,
    Traffic,
    VehicleSpec,
    interval_min_distance,
    search_nodes,
)
from fleetplan.search.swarm import SwarmSettings, minimise

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

JOINT_MAX = 3
MARGIN_RETRIES = 2
CHORD_DEVIATION = 2.0e-3  # m, see search_step
REPAIRABLE = ("separation", "obstacle", "workspace", "curvature")
#: A final-check violation smaller than this (m, or relative curvature) is a miss of the fine
#: profiles' timing off the search grid's, repaired with a larger search margin.
SMALL_MISS = 0.25
METHODS = ("auto", "joint", "prioritized")
#: With a time limit, the solo stage aims to use at most this share of it (the rest is for
#: the fleet); its swarms are shortened as needed (``effort`` of :func:`_successive_halving`).
SOLO_SHARE = 0.3
MIN_SOLO_EFFORT = 0.15
#: With a time limit, the search ends early enough for the final plan to be built within it:
#: fine profiles, sampling on the common grid and the final check took 8e-6 s per vehicle and
#: result sample alone (50 vehicles, 6200 samples: 2.5 s), and up to twice that in a batch
#: beside another worker; for a makespan guessed at 2 x the longest time alone, at most
#: ``BUILD_RESERVE_MAX`` of the limit.
BUILD_SECONDS_PER_SAMPLE = 1.6e-5
BUILD_RESERVE_MAX = 0.2

#: progress(stage, iteration, total, best_makespan, feasible)
ProgressFn = Callable[[str, int, int, float, bool], None]


@dataclass
class SearchContext:
    """Everything one planning run shares: the problem, the RNG, the clock, the counters."""

    scenario: Any
    specs: list[VehicleSpec]
    encodings: list[VehicleEncoding]
    obstacles: ObstacleField
    separation: FloatArray
    cost: CostSettings
    swarm: SwarmSettings
    rng: np.random.Generator
    deadline: float
    progress: ProgressFn | None
    interrupted: Callable[[], bool] | None
    evaluations: int = 0
    stages: dict[str, Any] = field(default_factory=dict)
    #: vehicle -> (encoding, variables, its search-grid (grid, profile, delay, scale)): planned
    #: vehicles are profiled once, not again for every vehicle planned after them.
    tracks: dict[int, tuple[Any, bytes, Any]] = field(default_factory=dict)

    def track(self, i: int, x: FloatArray) -> tuple[Any, Any, FloatArray, FloatArray]:
        """Vehicle i's search-grid (grid, profile, delay, scale) for variables ``x`` ``(dim,)``."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        hit = self.tracks.get(i)
        if hit is not None and hit[0] is self.encodings[i] and hit[1] == key:
            return hit[2]
        part = self.fleet_cost([i]).profiles(x[None])[0]
        self.tracks[i] = (self.encodings[i], key, part)
        return part

    @classmethod
    def build(
        cls,
        scenario: Any,
        seed: int,
        deadline: float = np.inf,
        progress: ProgressFn | None = None,
        interrupted: Callable[[], bool] | None = None,
    ) -> SearchContext:
        """The context :func:`plan` searches in: specs, initial routes, cost and swarm settings."""
        from fleetplan.routing.via import initial_encodings  # via-points around obstacles

        cfg = scenario.planner
        obstacles = ObstacleField.from_scenario(scenario)
        specs = [VehicleSpec.from_scenario(scenario, i) for i in range(len(scenario.vehicles))]
        # A turn on the spot needs room: the radius of a full-speed turn, v_max^2 / a_r_max.
        encodings = [
            e.with_scale(s.v_max**2 / s.a_r_max)
            for e, s in zip(initial_encodings(scenario, obstacles), specs)
        ]
        return cls(
            scenario=scenario,
            specs=specs,
            encodings=encodings,
            obstacles=obstacles,
            separation=scenario.separation_matrix(),
            cost=CostSettings(
                kind=cfg.cost,
                nodes_per_piece=cfg.nodes_per_piece,
                dt_check=search_step(cfg.dt_check, specs),
                k_t=cfg.k_t,
                k_nd_restricted=cfg.k_nd_restricted,
                k_nd_safe=cfg.k_nd_safe,
            ),
            swarm=SwarmSettings(
                cfg.particles, cfg.iterations, cfg.c0, cfg.c1, cfg.c2, cfg.velocity_clamp
            ),
            rng=np.random.default_rng(seed),
            deadline=deadline,
            progress=progress,
            interrupted=interrupted,
        )

    def should_stop(self) -> bool:
        if self.interrupted is not None and self.interrupted():
            return True
        return time.perf_counter() > self.deadline

    def fleet_cost(self, free: list[int], traffic: Traffic | None = None) -> FleetCost:
        sep = self.separation[np.ix_(free, free)]
        return FleetCost(
            [self.specs[i] for i in free],
            [self.encodings[i] for i in free],
            sep,
            self.obstacles,
            self.cost,
            traffic,
        )

    def run_swarm(
        self,
        fc: FleetCost,
        stage: str,
        initial: FloatArray | None,
        settings: SwarmSettings | None = None,
    ) -> tuple[FloatArray, float]:
        settings = settings or self.swarm
        total = settings.iterations

        def report(k: int, best: float) -> None:
            if self.progress is not None:
                feasible = best < 1e3
                self.progress(stage, k, total, best if feasible else float("nan"), feasible)

        result = minimise(
            fc,
            fc.lower,
            fc.upper,
            settings,
            self.rng,
            initial=initial,
            on_iteration=report,
            should_stop=self.should_stop,
        )
        self.evaluations += fc.evaluations
        return result.best_x, result.best_cost


def plan(
    scenario: Any,
    *,
    seed: int | None = None,
    dt: float = 0.01,
    method: str | None = None,
    time_limit: float | None = None,
    progress: ProgressFn | None = None,
    interrupted: Callable[[], bool] | None = None,
) -> Plan:
    """Plan every vehicle of ``scenario``; returns a frozen :class:`fleetplan.model.result.Plan`.

    ``seed`` overrides ``scenario.planner.seed``; ``dt`` (s) is the spacing of the result's
    common time grid (at most; it is shrunk so the grid ends exactly at the makespan);
    ``method`` overrides ``scenario.planner.method``; ``time_limit`` (s) ends the search with the
    best plan so far; ``interrupted()`` returning True does the same (Ctrl-C in the CLI).
    """
    start_clock = time.perf_counter()
    cfg = scenario.planner
    seed = cfg.seed if seed is None else int(seed)
    method = cfg.method if method is None else method
    if method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
    limit = time_limit if time_limit is not None else cfg.time_limit
    deadline = start_clock + (limit if limit is not None else np.inf)
    n = len(scenario.vehicles)
    if method == "auto":
        method = "joint" if n <= JOINT_MAX else "prioritized"

    ctx = SearchContext.build(scenario, seed, deadline, progress, interrupted)
    specs = ctx.specs

    solo_x, solo_time = solo_optimum(ctx)
    if limit is not None:
        samples = 2.0 * float(np.max(solo_time)) / dt
        reserve = min(BUILD_SECONDS_PER_SAMPLE * n * samples, BUILD_RESERVE_MAX * limit)
        ctx.deadline = deadline - reserve
        ctx.stages["build_reserve_s"] = reserve
    from fleetplan.routing.via import boxed_in

    boxed = boxed_in(scenario, ctx.obstacles)
    if boxed:
        # Such a vehicle's only way out is a shuffle route (many short back-and-forth pieces,
        # routing.candidate_encodings); where the search's lattice finds none, nothing gets it
        # out: say so rather than only failing.
        ctx.stages["boxed_in"] = boxed
        for vid, where in boxed.items():
            for name, m in where.items():
                log.warning(
                    "%s's %s is boxed in: it can drive only %.2f m from it along any arc "
                    "(only a route of short back-and-forth pieces can get it out)",
                    vid,
                    name,
                    m,
                )
    # Departure delays and speed scales: on unless switched off. Some conflicts cannot be solved
    # by path shape alone (a head-on swap has every control point on one line).
    timing = cfg.timing != "off"
    if timing:
        delay_max = float(max(np.max(solo_time), 1.0))
        ctx.encodings = [e.with_timing(True, delay_max) for e in ctx.encodings]
        solo_x = [np.concatenate([x, [0.0, 1.0]]) for x in solo_x]

    from fleetplan.search.prioritized import mend, prioritized_search

    result = None
    start_x = solo_x
    involved: list[int] = []
    ids = [spec.id for spec in specs]
    for attempt in range(MARGIN_RETRIES + 1):
        mended = mend(ctx, start_x, involved) if attempt and method != "joint" else None
        if mended is not None:
            best = mended
        elif method == "joint":
            best = joint_search(ctx, start_x)
        else:
            best = prioritized_search(ctx, start_x, solo_time)
        result = build_plan(ctx, best, dt)
        # The fine final profiles run a little off the search grid's timing; when that alone
        # brings a pair too close, search again from this plan asking for more room.
        # Small misses of separation, clearance or curvature_max come from the same source.
        close = [v for v in result.violations if v.kind in REPAIRABLE and v.amount < SMALL_MISS]
        if result.feasible or len(close) != len(result.violations) or ctx.should_stop():
            break
        if attempt == MARGIN_RETRIES:
            break
        worst = max((v.amount for v in close if v.kind != "curvature"), default=0.0)
        ctx.cost = replace(
            ctx.cost,
            margin=max(2.0 * ctx.cost.margin, 2.0 * worst + ctx.cost.margin),
            curvature_margin=min(2.0 * ctx.cost.curvature_margin, 0.2),
        )
        ctx.stages["margin_retries"] = attempt + 1
        ctx.stages["search_margin_m"] = ctx.cost.margin
        start_x = best
        involved = sorted({ids.index(v) for c in close for v in c.vehicles if v in ids})
    assert result is not None
    ctx.stages["route_shapes"] = {
        spec.id: "".join("F" if d > 0 else "R" for d in enc.directions)
        for spec, enc in zip(ctx.specs, ctx.encodings)
    }
    wall = time.perf_counter() - start_clock
    lower = float(np.max(solo_time))
    info = {
        "seed": seed,
        "method": method,
        "cost": cfg.cost,
        "particles": cfg.particles,
        "iterations": cfg.iterations,
        "evaluations": ctx.evaluations,
        "wall_time_s": wall,
        "timing": timing,
        "stopped_early": ctx.should_stop(),
        "lower_bounds": {specs[i].id: float(solo_time[i]) for i in range(n)},
        "lower_bound": lower,
        "makespan_ratio": result.makespan / lower if lower > 0 else float("nan"),
        **ctx.stages,
    }
    return replace(result, planner=info)


def search_step(
    dt_check: float, specs: list[VehicleSpec], deviation: float = CHORD_DEVIATION
) -> float:
    """Time step of the search's separation check (s): ``dt_check`` or coarser.

    Between two samples the check takes each vehicle along its chord and subtracts the bound
    a_max dt^2 / 8 on its distance from the chord, so any step is safe; the step is widened as
    long as that bound stays under ``deviation`` (m), because sampling cost grows with 1/dt.
    """
    a_max = max((s.a_bound for s in specs), default=1.0)
    return float(max(dt_check, min(0.1, np.sqrt(8.0 * deviation / a_max))))


# -- step 1: every vehicle alone ---------------------------------------------------------------
def solo_optimum(ctx: SearchContext) -> tuple[list[FloatArray], FloatArray]:
    """Best decision vector and finish time of every vehicle alone (no other vehicles).

    Each route shape of :func:`fleetplan.routing.via.candidate_encodings` is searched (forward
    only, or with reverse gear also backing out and in) and the best one becomes the vehicle's
    encoding. The search runs on a grid twice as fine as the fleet search (one vehicle is cheap);
    the time reported is that of the found path on the fine final grid, the same measure as the
    plan's finish times.
    """
    from fleetplan.routing.via import candidate_encodings

    fine = ctx.cost
    n = len(ctx.specs)
    clock = time.perf_counter()
    # With a time limit, the stage's end: the swarms shrink when the vehicles so far took longer
    # than their share (this makes a time-limited search depend on the machine's speed).
    stage_end = clock + SOLO_SHARE * (ctx.deadline - clock)
    effort = 1.0

    xs: list[FloatArray] = []
    times = np.zeros(n)
    shapes = []
    for i in range(n):
        best: tuple[float, FloatArray, VehicleEncoding] | None = None
        # The first shape is the initial route (with its keep-right via-point for head-on pairs).
        cands = [ctx.encodings[i], *candidate_encodings(ctx.scenario, ctx.obstacles, i)[1:]]
        if ctx.should_stop():  # out of time: the first route shape, unsearched
            fc = FleetCost([ctx.specs[i]], cands[:1], np.zeros((1, 1)), ctx.obstacles, fine)
            best = (float(fc(fc.initial()[None])[0]), fc.initial(), cands[0])
        elif len(cands) == 1 and cands[0].dim == 2:
            fc = FleetCost([ctx.specs[i]], cands, np.zeros((1, 1)), ctx.obstacles, fine)
            x, cost = _zoom_grid(fc)
            ctx.evaluations += fc.evaluations
            best = (cost, x, cands[0])
        else:
            best = _successive_halving(ctx, i, cands, fine, effort=effort)
        assert best is not None
        now = time.perf_counter()
        if np.isfinite(stage_end) and i + 1 < n:
            share = max(stage_end - now, 0.0) / (n - i - 1)
            effort = float(np.clip(effort * share / max(now - clock, 1e-3), MIN_SOLO_EFFORT, 1.0))
        clock = now
        ctx.encodings[i] = best[2]
        shapes.append("".join("F" if d > 0 else "R" for d in best[2].directions))
        xs.append(best[1])
        times[i] = vehicle_plans(ctx, [best[1]], only=[i])[0].finish
    ctx.stages["route_shapes"] = dict(zip((s.id for s in ctx.specs), shapes))
    return xs, times


def _successive_halving(
    ctx: SearchContext,
    i: int,
    cands: list[VehicleEncoding],
    settings: CostSettings,
    traffic: Traffic | None = None,
    effort: float = 1.0,
) -> tuple[float, FloatArray, VehicleEncoding]:
    """Solo swarms over several route shapes: short runs for all, longer for the better half.

    Rounds of 8, 20 and 40 iterations (times ``effort``, at least 2): after the first only the
    best quarter of the shapes (at least three) go on, after the second the best two; each
    survivor continues from its best particle.
    """
    alive = [
        (enc, FleetCost([ctx.specs[i]], [enc], np.zeros((1, 1)), ctx.obstacles, settings, traffic))
        for enc in cands
    ]
    starts = [fc.initial() for _, fc in alive]
    results: list[tuple[float, FloatArray, VehicleEncoding]] = []
    for rnd, iters in enumerate((8, 20, 40)):
        iters = max(2, round(iters * effort))
        swarm = replace(ctx.swarm, particles=max(ctx.swarm.particles, 20), iterations=iters)
        results = []
        for (enc, fc), x0 in zip(alive, starts):
            x, cost = ctx.run_swarm(fc, f"alone {ctx.specs[i].id}", x0[None], swarm)
            results.append((cost, x, enc))
        order = np.argsort([r[0] for r in results], kind="stable")
        survivors = (max(3, (len(order) + 3) // 4), 2, 1)[rnd]
        keep = order[:survivors]
        alive = [alive[k] for k in keep]
        starts = [results[k][1] for k in keep]
        results = [results[k] for k in keep]
        if len(alive) == 1 and rnd >= 1 and len(cands) == 1:
            break
    return min(results, key=lambda r: r[0])


def _zoom_grid(
    fc: FleetCost, n: int = 24, starts: int = 6, rounds: int = 4
) -> tuple[FloatArray, float]:
    """Minimise a 2-D cost: a dense n x n grid, then multi-start zooming.

    The ``starts`` best grid points that are local minima of the grid each get a grid of 9 x 9
    shrunk around them, ``rounds`` times, all starts in one batch; paths of two bends have
    several basins, and a single zoom can settle in the wrong one.
    """
    lo, hi = fc.lower, fc.upper
    g0 = np.linspace(lo[0], hi[0], n)
    g1 = np.linspace(lo[1], hi[1], n)
    grid = np.stack(np.meshgrid(g0, g1, indexing="ij"), axis=-1).reshape(-1, 2)
    cost = fc(grid).reshape(n, n)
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
    order = local[np.argsort(cost.ravel()[local])][:starts]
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


# -- step 2: the paper's joint swarm -----------------------------------------------------------
def joint_search(ctx: SearchContext, solo_x: list[FloatArray]) -> list[FloatArray]:
    free = list(range(len(ctx.specs)))
    fc = ctx.fleet_cost(free)
    warm = np.concatenate(solo_x)
    initial = seeded_population(ctx.rng, warm, fc.lower, fc.upper, ctx.swarm.particles)
    x, cost = ctx.run_swarm(fc, "joint", initial)
    ctx.stages["joint_cost"] = cost
    return [x[sl] for sl in fc.slices]


def seeded_population(
    rng: np.random.Generator, warm: FloatArray, lower: FloatArray, upper: FloatArray, n: int
) -> FloatArray:
    """First rows of a swarm: the warm start, then half the swarm scattered around it.

    The rest of the swarm starts uniformly in the box (done by :func:`fleetplan.search.swarm.minimise`).
    """
    k = max(1, n // 2)
    spread = 0.15 * (upper - lower)
    around = warm[None, :] + rng.normal(size=(k - 1, warm.size)) * spread
    return np.clip(np.vstack([warm[None, :], around]), lower, upper)


# -- step 3: the final trajectory --------------------------------------------------------------
@dataclass(frozen=True)
class VehiclePlan:
    path: BezierPath
    profile: VelocityProfile
    delay: float
    scale: float

    @property
    def finish(self) -> float:
        return self.delay + self.profile.duration / self.scale


def vehicle_plans(
    ctx: SearchContext,
    xs: list[FloatArray],
    only: list[int] | None = None,
    timing: str = "fine",
) -> list[VehiclePlan]:
    """Paths and profiles of vehicles ``only`` (default all) from their variables.

    ``timing="fine"``: the minimum-time profile on the fine final grid (about 2 mm). ``"search"``:
    the search grid's profile (:func:`search_grid_profile`: the same timing the search checked for
    separation, except where a curvature peak fell between its samples), mapped onto the curve
    through a fine grid.
    """
    out = []
    for i, x in zip(only if only is not None else range(len(xs)), xs):
        enc = ctx.encodings[i]
        limits = ctx.scenario.vehicle_limits(i)
        cp, delay, scale = enc.decode(np.asarray(x)[None])
        path = BezierPath(cp[0], enc.directions)
        if timing == "search":
            prof = search_grid_profile(
                path, limits, search_nodes(ctx.cost.nodes_per_piece, path.pieces)
            )
        else:
            prof = time_optimal_profile(path, limits)
        out.append(VehiclePlan(path, prof, float(delay[0]), float(scale[0])))
    return out


def search_grid_profile(path: BezierPath, limits: Any, nodes_per_piece: int) -> VelocityProfile:
    """The search grid's profile of ``path``, made safe between its samples, on the curve.

    The grid is the search's (``nodes_per_piece`` nodes per piece, the same arc lengths), with
    32 curvature samples per interval instead of 3 for the rule of
    :func:`fleetplan.geometry.bezier.discretise`: where a curvature peak fell between the search's
    samples, the profile is slower there than the search's, elsewhere it is identical. Arc length
    is mapped onto the curve through the fine grid (:func:`_matched_geometry`).
    """
    yaw = limits.yaw_rate_max is not None
    coarse = discretise(path.segments, nodes_per_piece, path.directions, yaw=yaw, extra_samples=29)
    fine = _matched_geometry(path.grid(fine_nodes_per_piece(path, limits), yaw=yaw), coarse)
    return profile_on_grid(path, coarse, limits, geometry=fine)


def _matched_geometry(fine: PathGrid, coarse: PathGrid) -> PathGrid:
    """``fine`` with its arc lengths stretched piece by piece to the ``coarse`` grid's.

    Both grids integrate |B'(u)| by quadrature and differ in the last digits; the timing is the
    coarse grid's, so each piece's fine arc lengths are mapped linearly onto the coarse ones, and
    a vehicle at rest at a coarse join or end is exactly at that join or end on the curve.
    """
    pieces = int(fine.piece[-1]) + 1
    nf = (fine.s.size - 1) // pieces
    nc = (coarse.s.size - 1) // pieces
    s = fine.s.copy()
    for k in range(pieces):
        a, b = k * nf, (k + 1) * nf
        f0, f1 = fine.s[a], fine.s[b]
        c0, c1 = coarse.s[k * nc], coarse.s[(k + 1) * nc]
        frac = (fine.s[a : b + 1] - f0) / (f1 - f0) if f1 > f0 else np.linspace(0.0, 1.0, nf + 1)
        s[a : b + 1] = c0 + frac * (c1 - c0)
    return replace(fine, s=s)


def build_plan(ctx: SearchContext, xs: list[FloatArray], dt: float) -> Plan:
    """The final plan of variables ``xs``: profiles, one common time grid, the final check.

    The fine profiles are a little faster than the search grid's, and so run a little off the
    timing the search checked: after 30 s of driving that can be decimetres. When that breaks
    the plan, the search-grid profiles (see :func:`vehicle_plans`) are used instead, whose timing
    is the checked one; the grid actually used is recorded in ``ctx.stages["final_timing"]``.
    """
    result = assemble_plan(ctx, vehicle_plans(ctx, xs), dt)
    ctx.stages["final_timing"] = "fine"
    if result.feasible:
        return result
    # Out of time with vehicles the search found no feasible plan for: the search's timing
    # cannot make the plan feasible either, and building it would overrun the time limit.
    if ctx.should_stop() and ctx.stages.get("prioritized_failures", 0) > 0:
        return result
    alt = assemble_plan(ctx, vehicle_plans(ctx, xs, timing="search"), dt)
    if alt.feasible or _total_violation(alt) < _total_violation(result):
        ctx.stages["final_timing"] = "search"
        return alt
    return result


def _total_violation(plan: Plan) -> float:
    return float(sum(v.amount if np.isfinite(v.amount) else 1e9 for v in plan.violations))


def assemble_plan(ctx: SearchContext, plans: list[VehiclePlan], dt: float) -> Plan:
    """Sample ``plans`` on one common time grid and run the planner's own final check."""
    finish = np.array([vp.finish for vp in plans])
    makespan = float(finish.max()) if np.all(np.isfinite(finish)) else float("inf")
    horizon = makespan if np.isfinite(makespan) else 0.0
    steps = max(1, int(np.ceil(horizon / dt - 1e-9)))
    t = np.linspace(0.0, horizon, steps + 1)
    trajectories = []
    for spec, vp in zip(ctx.specs, plans):
        smp = vp.profile.sample(t, delay=vp.delay, scale=vp.scale)
        samples = Samples(
            t=t,
            x=smp.points[:, 0],
            y=smp.points[:, 1],
            heading=smp.heading,
            v=smp.v,
            a_t=smp.a_t,
            a_r=smp.a_r,
        )
        trajectories.append(
            VehicleTrajectory(
                id=spec.id,
                finish_time=vp.finish,
                segments=vp.path.segments,
                samples=samples,
                directions=vp.path.directions,
                departure=vp.delay,
                speed_scale=vp.scale,
                path_length=vp.profile.length,
            )
        )
    violations, closest = final_check(ctx, trajectories, plans, t)
    return Plan(
        scenario=ctx.scenario.name,
        feasible=not violations and np.isfinite(makespan),
        makespan=makespan,
        min_separation=closest,
        dt=float(t[1] - t[0]) if t.size > 1 else float(dt),
        vehicles=tuple(trajectories),
        violations=tuple(violations),
    )


def final_check(
    ctx: SearchContext, trajs: list[VehicleTrajectory], plans: list[VehiclePlan], t: FloatArray
) -> tuple[list[Violation], float]:
    """The planner's own check of the sampled plan; returns violations and the closest approach."""
    violations: list[Violation] = []
    pos = np.stack([tr.samples.positions for tr in trajs])  # (V, K, 2)
    n = len(trajs)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    dev = np.array([s.a_bound for s in ctx.specs]) * dt * dt / 8.0
    closest = float("inf")
    for i in range(n):
        for j in range(i + 1, n):
            rel = pos[i] - pos[j]
            closest = min(closest, float(np.linalg.norm(rel, axis=-1).min()))
            if rel.shape[0] < 2:
                continue
            dmin = interval_min_distance(rel) - dev[i] - dev[j]
            gap = dmin - ctx.separation[i, j]
            k = int(np.argmin(gap))
            if gap[k] < -1e-9:
                mid = 0.5 * (pos[i, k] + pos[j, k])
                violations.append(
                    Violation(
                        "separation",
                        (trajs[i].id, trajs[j].id),
                        float(t[k]),
                        (float(mid[0]), float(mid[1])),
                        float(-gap[k]),
                        f"{trajs[i].id} and {trajs[j].id} come {dmin[k]:.3f} m apart at "
                        f"t = {t[k]:.2f} s (need {ctx.separation[i, j]:.3f} m)",
                    )
                )
    for i, (tr, vp) in enumerate(zip(trajs, plans)):
        spec = ctx.specs[i]
        if not vp.profile.curvature_ok:
            geo = vp.profile.grid if vp.profile.geometry is None else vp.profile.geometry
            kmax = float(geo.kappa_max)
            violations.append(
                Violation(
                    "curvature",
                    (tr.id,),
                    float("nan"),
                    (float("nan"), float("nan")),
                    kmax - spec.curvature_max,
                    f"{tr.id}: path curvature {kmax:.3f} 1/m exceeds curvature_max "
                    f"{spec.curvature_max:.3f} 1/m",
                )
            )
        if ctx.obstacles.empty:
            continue
        clr = ctx.obstacles.clearance(pos[i][None], spec.radius)
        hit_poly = bool(ctx.obstacles.polygon_hits(pos[i][None], spec.radius)[0])
        if clr.worst[0] < -1e-9 or hit_poly:
            k = int(clr.worst_node[0])
            code = int(clr.worst_obstacle[0])
            where = (
                "the workspace"
                if code == -1
                else f"obstacles[{ctx.obstacles.scenario_index(code)}]"
            )
            kind = "workspace" if code == -1 else "obstacle"
            violations.append(
                Violation(
                    kind,
                    (tr.id,),
                    float(t[k]),
                    (float(pos[i, k, 0]), float(pos[i, k, 1])),
                    float(max(-clr.worst[0], 0.0)),
                    f"{tr.id} hits {where} at ({pos[i, k, 0]:.2f}, {pos[i, k, 1]:.2f}) m, "
                    f"t = {t[k]:.2f} s, by {max(-clr.worst[0], 0.0):.3f} m",
                )
            )
    if n < 2:
        closest = float("inf")
    return violations, closest
