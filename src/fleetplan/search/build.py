"""The final trajectory of a candidate plan: fine profiles, one common time grid, the check.

The best candidate is re-profiled on a fine arc-length grid, sampled exactly on one uniform time
grid shared by all vehicles, and checked again from those samples (separation in continuous
time, clearance, curvature); any violation is reported with the vehicles, time and place.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.bezier import BezierPath, PathGrid, discretise
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.footprint import (
    WORKSPACE_TOLERANCE_M,
    StepClearance,
    SweptBodies,
    obstacle_clearances,
    pair_clearances,
)
from fleetplan.model.limits import Limits
from fleetplan.model.result import Plan, Samples, VehicleTrajectory, Violation
from fleetplan.motion.profile import (
    DEFAULT_DS,
    TrajectorySample,
    VelocityProfile,
    fine_nodes_per_piece,
    grid_profile,
    profile_on_grid,
    time_optimal_profile,
)
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import search_nodes
from fleetplan.search.pacing import BuildClock, ProfilePacer, affordable_steps
from fleetplan.search.proximity import proximity
from fleetplan.search.sampling import sample_profiles

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]
TIMINGS = ("fine", "search")
#: After an interrupt, fleets of this many vehicles or more are built on the search's grid and
#: timing (:func:`track_plans`): fine profiles one at a time (about 0.7 ms each at the
#: coarsest) would overrun the grace. Smaller fleets are built as under a time limit.
TRACK_PLANS_MIN = 200
#: After an interrupt, at most this many separation misses are listed (the worst first).
REPORTED_MAX = 200
#: After an interrupt, the spacing (m) of the grid mapping arc length onto each curve (the
#: cubic Hermite u(s) between its nodes is accurate to O(h^4)).
GEOMETRY_DS_M = 0.5


@dataclass(frozen=True)
class VehiclePlan:
    """One vehicle's final path, its velocity profile, departure delay (s) and speed scale."""

    path: BezierPath
    profile: VelocityProfile
    delay: float
    scale: float

    @property
    def finish(self) -> float:
        return self.delay + self.profile.duration / self.scale


@dataclass(frozen=True)
class BuiltPlan:
    """The final plan and the timing it drives: ``"fine"`` or ``"search"`` (see build_plan);
    ``paced``: what a build short of time gave up (the coarsest profile grid spacing, m, and
    the common time grid's spacing, s), None when it gave up nothing."""

    plan: Plan
    timing: str
    paced: dict[str, float] | None = None


def vehicle_plan(
    encoding: VehicleEncoding,
    x: FloatArray,
    limits: Limits,
    nodes_per_piece: int,
    timing: str = "fine",
    ds: float = DEFAULT_DS,
) -> VehiclePlan:
    """The path and profile of decision vector ``x`` ``(dim,)`` on route shape ``encoding``.

    ``timing="fine"``: the minimum-time profile on the fine final grid (about ``ds`` = 2 mm).
    ``"search"``: the search grid's profile (:func:`search_grid_profile`: the same timing the
    search checked for separation, except where a curvature peak fell between its samples),
    mapped onto the curve through a fine grid; ``nodes_per_piece`` is the search's (see
    search.cost.search_nodes).
    """
    if timing not in TIMINGS:
        raise ValueError(f"timing: must be one of {', '.join(TIMINGS)}, got {timing!r}")
    cp, delay, scale = encoding.decode(np.asarray(x)[None])
    path = BezierPath(cp[0], encoding.directions)
    if timing == "search":
        prof = search_grid_profile(path, limits, search_nodes(nodes_per_piece, path.pieces), ds)
    else:
        prof = time_optimal_profile(path, limits, ds=ds)
    return VehiclePlan(path, prof, float(delay[0]), float(scale[0]))


def vehicle_plans(
    ctx: SearchContext, cand: Candidate, timing: str = "fine", pacer: ProfilePacer | None = None
) -> list[VehiclePlan]:
    """:func:`vehicle_plan` of every vehicle of ``cand``; paced by ``pacer`` (see
    :mod:`fleetplan.search.pacing`: coarser profile grids when time is short)."""
    nodes = ctx.cost.nodes_per_piece
    pacer = pacer or ProfilePacer(BuildClock(), ctx.problem.size)
    plans = []
    for enc, x, lim in zip(cand.encodings, cand.xs, ctx.problem.limits):
        plans.append(vehicle_plan(enc, x, lim, nodes, timing, pacer.ds))
        pacer.built()
    return plans


def track_plans(ctx: SearchContext, cand: Candidate) -> list[VehiclePlan]:
    """Every vehicle of ``cand`` with the search grid's timing (:func:`search_grid_profile`),
    the vehicles of one route shape and yaw rule profiled in one batch: what a build after an
    interrupt affords. One profile at a time costs about 0.7 ms a vehicle even on a coarse
    grid; at 1000 vehicles that alone would overrun the grace after a Ctrl-C. Arc length maps
    onto the curve through a grid about ``GEOMETRY_DS_M`` apart (:func:`_matched_geometry`)."""
    paths, delays, scales = [], [], []
    for enc, x in zip(cand.encodings, cand.xs):
        cp, delay, scale = enc.decode(np.asarray(x)[None])
        paths.append(BezierPath(cp[0], enc.directions))
        delays.append(float(delay[0]))
        scales.append(float(scale[0]))
    limits = ctx.problem.limits
    groups: dict[tuple[tuple[int, ...], bool], list[int]] = {}
    for i, (path, lim) in enumerate(zip(paths, limits)):
        groups.setdefault((path.directions, lim.yaw_rate_max is not None), []).append(i)
    profiles: dict[int, VelocityProfile] = {}
    for (_, yaw), members in groups.items():
        group = _search_grid_profiles(
            [paths[i] for i in members], [limits[i] for i in members], ctx.cost.nodes_per_piece, yaw
        )
        profiles.update(zip(members, group))
    return [VehiclePlan(paths[i], profiles[i], delays[i], scales[i]) for i in range(len(paths))]


def _search_grid_profiles(
    paths: list[BezierPath], limits: list[Limits], nodes_per_piece: int, yaw: bool
) -> list[VelocityProfile]:
    """:func:`search_grid_profile` of ``paths`` (one route shape, one yaw rule) in one batch,
    mapped onto the curves through grids of about ``GEOMETRY_DS_M`` (:func:`_geometries`)."""
    cps = np.stack([p.segments for p in paths])  # (G, pieces, 4, 2)
    directions = paths[0].directions
    nodes = search_nodes(nodes_per_piece, len(directions))
    coarse = discretise(cps, nodes, directions, yaw=yaw, extra_samples=29)
    lim = np.array(
        [
            [
                m.v_max,
                m.a_t_max,
                m.a_r_max,
                np.inf if m.yaw_rate_max is None else m.yaw_rate_max,
                np.inf if m.curvature_max is None else m.curvature_max,
            ]
            for m in limits
        ]
    )
    prof = grid_profile(
        coarse,
        lim[:, 0],
        lim[:, 1],
        lim[:, 2],
        friction_ellipse=np.array([bool(m.friction_ellipse) for m in limits]),
        yaw_rate_max=lim[:, 3],
        curvature_max=lim[:, 4],
    )
    grids = [_first_row(coarse, g) for g in range(len(paths))]
    out = []
    geos = _geometries(cps, directions, grids, yaw)
    for g, (path, grid, geo) in enumerate(zip(paths, grids, geos)):
        ok = bool(geo.kappa_max <= lim[g, 4])
        out.append(VelocityProfile(path, grid, prof.v[g], prof.t[g], prof.a[g], ok, geometry=geo))
    return out


def _geometries(
    cps: FloatArray,
    directions: tuple[int, ...],
    coarse: list[PathGrid],
    yaw: bool,
) -> list[PathGrid]:
    """Per path of ``cps`` ``(G, pieces, 4, 2)`` its geometry grid, matched to its search grid
    ``coarse[g]``: about ``GEOMETRY_DS_M`` apart on its longest piece (the timing is the
    search grid's: a short acceleration phase needs no finer geometry), nodes per piece rounded
    up to 64 times a power of two so that paths of like length share a batch."""
    pieces = cps.shape[1]
    buckets: dict[int, list[int]] = {}
    for g, grid in enumerate(coarse):
        per_piece = (grid.s.size - 1) // pieces
        longest = float(np.max(np.diff(grid.s[::per_piece])))
        need = max(longest / GEOMETRY_DS_M, 64.0)
        nodes = int(min(64 * 2 ** int(np.ceil(np.log2(need / 64.0))), 4096)) + 1
        buckets.setdefault(nodes, []).append(g)
    out: dict[int, PathGrid] = {}
    for nodes, members in buckets.items():
        fine = discretise(cps[members], nodes, directions, yaw=yaw)
        for k, g in enumerate(members):
            out[g] = _matched_geometry(_first_row(fine, k), coarse[g])
    return [out[g] for g in range(len(coarse))]


def _first_row(grid: PathGrid, row: int = 0) -> PathGrid:
    """Batch row ``row`` of a batch of grids as the grid of one path."""
    rows = {
        name: value if name in PathGrid.SHARED_FIELDS else value[row]
        for name, value in vars(grid).items()
    }
    return PathGrid(**rows)


def search_grid_profile(
    path: BezierPath, limits: Limits, nodes_per_piece: int, ds: float = DEFAULT_DS
) -> VelocityProfile:
    """The search grid's profile of ``path``, made safe between its samples, on the curve.

    The grid is the search's (``nodes_per_piece`` nodes per piece, the same arc lengths), with
    32 curvature samples per interval instead of 3 for the rule of
    :func:`fleetplan.geometry.bezier.discretise`: where a curvature peak fell between the search's
    samples, the profile is slower there than the search's, elsewhere it is identical. Arc length
    is mapped onto the curve through the fine grid (:func:`_matched_geometry`).
    """
    yaw = limits.yaw_rate_max is not None
    coarse = discretise(path.segments, nodes_per_piece, path.directions, yaw=yaw, extra_samples=29)
    fine = _matched_geometry(path.grid(fine_nodes_per_piece(path, limits, ds), yaw=yaw), coarse)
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


def build_plan(ctx: SearchContext, cand: Candidate, dt: float, failures: int = 0) -> BuiltPlan:
    """The final plan of ``cand``: profiles, one common time grid, the final check.

    The fine profiles are a little faster than the search grid's, and so run a little off the
    timing the search checked: after 30 s of driving that can be decimetres. When that breaks
    the plan, the search-grid profiles (see :func:`vehicle_plan`) are used instead, whose timing
    is the checked one. ``failures``: vehicles the search found no feasible plan for. With a
    time limit or an interrupt the build is paced (:mod:`fleetplan.search.pacing`): it ends by
    the limit, giving up fine grids first, and tries the search's timing only if time is left.
    After an interrupt a fleet of ``TRACK_PLANS_MIN`` or more is built at once on the search's
    grid and timing (:func:`_interrupted_build`), unless that plan would claim feasibility.
    """
    clock = BuildClock.of(ctx.budget)
    interrupted = clock.interrupted is not None and clock.interrupted()
    if interrupted and ctx.problem.size >= TRACK_PLANS_MIN:
        quick = _interrupted_build(ctx, cand, dt, clock)
        # The search grid's timing can stray past a_t_max between its nodes, which the final
        # check (separation, clearance, curvature) would not see: a plan claimed feasible is
        # built the usual way, so the claim holds (rare at this size after an interrupt).
        if not quick.plan.feasible:
            return quick
    started = time.perf_counter()
    pacer = ProfilePacer(clock, ctx.problem.size)
    result, _ = assemble_plan(ctx, vehicle_plans(ctx, cand, pacer=pacer), dt, clock)
    first = BuiltPlan(result, "fine", _paced(pacer, result, dt))
    if result.feasible:
        return first
    # Out of time with vehicles the search found no feasible plan for: the search's timing
    # cannot make the plan feasible either, and building it would overrun the time limit.
    if ctx.should_stop() and failures > 0:
        return first
    if clock.left() < 1.5 * (time.perf_counter() - started):
        return first  # no time for a second build
    pacer = ProfilePacer(clock, ctx.problem.size)
    alt, _ = assemble_plan(ctx, vehicle_plans(ctx, cand, "search", pacer), dt, clock)
    if alt.feasible or _total_violation(alt) < _total_violation(result):
        return BuiltPlan(alt, "search", _paced(pacer, alt, dt))
    return first


def _interrupted_build(
    ctx: SearchContext, cand: Candidate, dt: float, clock: BuildClock
) -> BuiltPlan:
    """The plan of ``cand`` after an interrupt: the search's own grid and timing
    (:func:`track_plans`), sampled as finely as the grace allows, only the worst
    ``REPORTED_MAX`` separation misses reported (a coarse grid can flag tens of thousands,
    and listing them cost as much as the rest of the build); ``paced`` records it all."""
    clock.left()  # the grace counts from here: the profiles are part of the build
    plans = track_plans(ctx, cand)
    result, dropped = assemble_plan(ctx, plans, dt, clock, reported=REPORTED_MAX, batch=True)
    spacing = max(float(np.max(np.diff(vp.profile.grid.s), initial=0.0)) for vp in plans)
    paced = {"profile_ds_m": spacing, "dt_s": result.dt}
    if dropped:
        paced["violations_dropped"] = float(dropped)
    return BuiltPlan(result, "search", paced)


def _paced(pacer: ProfilePacer, plan: Plan, dt: float) -> dict[str, float] | None:
    """What the build of ``plan`` gave up for time (see :class:`BuiltPlan`), or None."""
    if pacer.level == 0 and plan.dt <= dt * (1.0 + 1e-9):
        return None
    return {"profile_ds_m": pacer.ds, "dt_s": plan.dt}


def _total_violation(plan: Plan) -> float:
    return float(sum(v.amount if np.isfinite(v.amount) else 1e9 for v in plan.violations))


def assemble_plan(
    ctx: SearchContext,
    plans: list[VehiclePlan],
    dt: float,
    clock: BuildClock | None = None,
    reported: int | None = None,
    batch: bool = False,
) -> tuple[Plan, int]:
    """Sample ``plans`` on one common time grid and run the planner's own final check; the
    grid is coarser than ``dt`` only when ``clock`` has not the time for it. Returns the plan
    and how many separation misses were left out of it (at most ``reported`` are listed;
    None: all). ``batch``: all vehicles sampled at once (:mod:`fleetplan.search.sampling`)."""
    finish = np.array([vp.finish for vp in plans])
    makespan = float(finish.max()) if np.all(np.isfinite(finish)) else float("inf")
    horizon = makespan if np.isfinite(makespan) else 0.0
    steps = max(1, int(np.ceil(horizon / dt - 1e-9)))
    if clock is not None:
        fits = affordable_steps(clock, steps, len(plans), plans[0].profile)
        if fits < steps:
            log.warning(
                "out of time: the plan is sampled every %.3g s instead of every %.3g s (dt)",
                horizon / fits,
                dt,
            )
            steps = fits
    t = np.linspace(0.0, horizon, steps + 1)
    if batch:
        delay, scale = (np.array([getattr(vp, f) for vp in plans]) for f in ("delay", "scale"))
        sampled = sample_profiles([vp.profile for vp in plans], t, delay, scale)
    else:
        sampled = [vp.profile.sample(t, delay=vp.delay, scale=vp.scale) for vp in plans]
    trajectories = [_trajectory(i, vp, smp) for i, vp, smp in zip(ctx.problem.ids, plans, sampled)]
    violations, closest, dropped = final_check(ctx, trajectories, plans, t, reported)
    plan = Plan(
        scenario=ctx.problem.name,
        feasible=not violations and np.isfinite(makespan),
        makespan=makespan,
        min_separation=closest,
        dt=float(t[1] - t[0]) if t.size > 1 else float(dt),
        vehicles=tuple(trajectories),
        violations=tuple(violations),
    )
    return plan, dropped


def _trajectory(vehicle_id: str, vp: VehiclePlan, smp: TrajectorySample) -> VehicleTrajectory:
    """Vehicle ``vehicle_id``'s plan ``vp`` and its samples ``smp`` at the common times."""
    samples = Samples(
        t=smp.t,
        x=smp.points[:, 0],
        y=smp.points[:, 1],
        heading=smp.heading,
        v=smp.v,
        a_t=smp.a_t,
        a_r=smp.a_r,
    )
    return VehicleTrajectory(
        id=vehicle_id,
        finish_time=vp.finish,
        segments=vp.path.segments,
        samples=samples,
        directions=vp.path.directions,
        departure=vp.delay,
        speed_scale=vp.scale,
        path_length=vp.profile.length,
    )


def final_check(
    ctx: SearchContext,
    trajs: list[VehicleTrajectory],
    plans: list[VehiclePlan],
    t: FloatArray,
    reported: int | None = None,
) -> tuple[list[Violation], float, int]:
    """The planner's own check of the sampled plan; returns violations, the closest approach
    of two poses (m; inf for a single vehicle) and the separation misses left out (see
    :func:`separation_violations`). Vehicles with a footprint are checked as rectangles in
    continuous time against each other (:func:`body_violations`), the obstacles and the
    workspace (:func:`fleetplan.geometry.footprint.obstacle_clearances`)."""
    pos = np.stack([tr.samples.positions for tr in trajs])  # (V, K, 2)
    violations, closest, dropped = separation_violations(ctx, trajs, pos, t, reported)
    bodies = swept_bodies(ctx, trajs, pos, t)
    swept: StepClearance | None = None
    rectangles = np.flatnonzero([s.footprint is not None for s in ctx.problem.specs])
    if bodies is not None:
        body, left_out = body_violations(ctx, trajs, bodies, t, reported)
        violations += body
        dropped += left_out
        if not ctx.problem.obstacles.empty:
            swept = obstacle_clearances(ctx.problem.obstacles, bodies, rectangles)
    rows = {int(v): r for r, v in enumerate(rectangles)}
    for i, (tr, vp) in enumerate(zip(trajs, plans)):
        own = None if swept is None or i not in rows else _row(swept, rows[i])
        violations += vehicle_violations(ctx, i, tr, vp, pos[i], t, own)
    if len(trajs) < 2:
        closest = float("inf")
    return violations, closest, dropped


def _row(swept: StepClearance, r: int) -> StepClearance:
    """Row ``r`` of ``swept``: one vehicle's steps ``(S,)``."""
    return StepClearance(swept.obstacle[r], swept.which[r], swept.workspace[r])


def swept_bodies(
    ctx: SearchContext, trajs: list[VehicleTrajectory], pos: FloatArray, t: FloatArray
) -> SweptBodies | None:
    """The fleet's bodies over every step of ``t`` (eq. B1 of
    :mod:`fleetplan.geometry.footprint`) from the samples ``pos`` ``(V, K, 2)`` and their
    headings; None when every vehicle is a disc (their checks are the pose rule's)."""
    specs = ctx.problem.specs
    if all(s.footprint is None for s in specs):
        return None
    headings = np.stack([tr.samples.heading for tr in trajs])  # (V, K)
    return SweptBodies.of(
        pos,
        headings,
        t,
        np.array([s.a_bound for s in specs]),
        [s.footprint for s in specs],
        np.array([s.radius for s in specs]),
    )


def separation_violations(
    ctx: SearchContext,
    trajs: list[VehicleTrajectory],
    pos: FloatArray,
    t: FloatArray,
    reported: int | None = None,
) -> tuple[list[Violation], float, int]:
    """Pairs closer than their separation between samples ``pos`` ``(V, K, 2)`` (each vehicle
    along its chord, minus the bound a dt^2 / 8 on its distance from it), the closest sampled
    approach (m) and how many pairs were left out: only the ``reported`` worst are listed
    (None: all). Pairs far apart are skipped by bounding boxes (see
    :mod:`fleetplan.search.proximity`). A pair with a rectangle has a pose rule only where its
    separation is positive (``min_separation``); its bodies are :func:`body_violations`'."""
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    dev = np.array([s.a_bound for s in ctx.problem.specs]) * dt * dt / 8.0
    sep = ctx.problem.separation
    near = proximity(pos, sep, dev)
    disc = np.array([s.footprint is None for s in ctx.problem.specs])
    posed = (disc[:, None] & disc[None, :]) | (sep > 0.0)
    found = tuple(m for m in near.misses if posed[m.i, m.j])
    misses = _worst(found, [m.gap for m in found], reported)
    violations = []
    for miss in misses:
        i, j, k = miss.i, miss.j, miss.k
        a, b = trajs[i].id, trajs[j].id
        mid = 0.5 * (pos[i, k] + pos[j, k])
        violations.append(
            Violation(
                "separation",
                (a, b),
                float(t[k]),
                (float(mid[0]), float(mid[1])),
                -miss.gap,
                f"{a} and {b} come {miss.distance:.3f} m apart at "
                f"t = {t[k]:.2f} s (need {sep[i, j]:.3f} m)",
            )
        )
    return violations, near.closest, len(found) - len(misses)


_Item = TypeVar("_Item")


def _worst(items: tuple[_Item, ...], gaps: list[float], reported: int | None) -> tuple[_Item, ...]:
    """The ``reported`` items of least gap (None: all), in their order."""
    if reported is None or len(items) <= reported:
        return items
    worst = np.argsort(gaps, kind="stable")[:reported]
    return tuple(items[k] for k in np.sort(worst))


def body_violations(
    ctx: SearchContext,
    trajs: list[VehicleTrajectory],
    bodies: SweptBodies,
    t: FloatArray,
    reported: int | None = None,
) -> tuple[list[Violation], int]:
    """Pairs with a rectangle whose bodies may come closer than ``min_clearance`` over a step
    (exact for the rigid mid-heading shapes on their chords, less the bound eq. B1: see
    :func:`fleetplan.geometry.footprint.pair_clearances`), one per pair at its least step; only
    the ``reported`` worst are listed (None: all). Returns them and how many were left out."""
    need = ctx.problem.min_clearance
    rect = np.array([s.footprint is not None for s in ctx.problem.specs])
    found = pair_clearances(bodies, rect[:, None] | rect[None, :], need)
    pairs = tuple(range(found.i.size))
    listed = _worst(pairs, list(found.distance - need), reported)
    out = []
    for m in listed:
        i, j, k, dist = int(found.i[m]), int(found.j[m]), int(found.k[m]), found.distance[m]
        a, b = trajs[i].id, trajs[j].id
        mid = 0.5 * (bodies.positions[i, k] + bodies.positions[j, k])
        how = f"overlap by {-dist:.3f} m" if dist < 0.0 else f"come {dist:.3f} m apart"
        out.append(
            Violation(
                "separation",
                (a, b),
                float(t[min(k, t.size - 1)]),
                (float(mid[0]), float(mid[1])),
                float(need - dist),
                f"{a} and {b} bodies {how} at t = {t[min(k, t.size - 1)]:.2f} s "
                f"(need {need:.3f} m apart)",
            )
        )
    return out, len(pairs) - len(listed)


def vehicle_violations(
    ctx: SearchContext,
    i: int,
    tr: VehicleTrajectory,
    vp: VehiclePlan,
    pos: FloatArray,
    t: FloatArray,
    swept: StepClearance | None = None,
) -> list[Violation]:
    """Vehicle i's own violations: its path's curvature, and clearance from the obstacles and
    the workspace's walls: of its samples ``pos`` ``(K, 2)`` for a disc, of its body over every
    step (``swept``, ``(S,)`` each, see :func:`body_environment_violations`) for a rectangle."""
    spec = ctx.problem.specs[i]
    out: list[Violation] = []
    if not vp.profile.curvature_ok:
        geo = vp.profile.grid if vp.profile.geometry is None else vp.profile.geometry
        kmax = float(geo.kappa_max)
        out.append(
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
    field = ctx.problem.obstacles
    if field.empty:
        return out
    if spec.footprint is not None:
        return out + body_environment_violations(ctx, tr, pos, t, swept)
    clr = field.clearance(pos[None], spec.radius)
    hit_poly = bool(field.polygon_hits(pos[None], spec.radius)[0])
    if clr.worst[0] < -1e-9 or hit_poly:
        k = int(clr.worst_node[0])
        code = int(clr.worst_obstacle[0])
        where = "the workspace" if code == -1 else f"obstacles[{field.scenario_index(code)}]"
        depth = float(max(-clr.worst[0], 0.0))
        out.append(
            Violation(
                "workspace" if code == -1 else "obstacle",
                (tr.id,),
                float(t[k]),
                (float(pos[k, 0]), float(pos[k, 1])),
                depth,
                f"{tr.id} hits {where} at ({pos[k, 0]:.2f}, {pos[k, 1]:.2f}) m, "
                f"t = {t[k]:.2f} s, by {max(-clr.worst[0], 0.0):.3f} m",
            )
        )
    return out


def body_environment_violations(
    ctx: SearchContext,
    tr: VehicleTrajectory,
    pos: FloatArray,
    t: FloatArray,
    swept: StepClearance | None,
) -> list[Violation]:
    """A rectangle vehicle's body against the obstacles and the workspace over every step:
    ``swept`` ``(S,)`` each (:func:`fleetplan.geometry.footprint.obstacle_clearances`); the
    deepest obstacle step and the farthest step outside the workspace (beyond
    ``WORKSPACE_TOLERANCE_M``) are reported, at the step's first sample ``pos[k]``."""
    if swept is None:
        return []
    field = ctx.problem.obstacles
    out = []
    worst = {
        "obstacle": (swept.obstacle, -1e-9),
        "workspace": (swept.workspace, -WORKSPACE_TOLERANCE_M),
    }
    for kind, (clearance, floor) in worst.items():
        if not clearance.size or not clearance.min() < floor:
            continue
        k = int(np.argmin(clearance))
        depth = float(-clearance[k])
        where = (
            "the workspace"
            if kind == "workspace"
            else f"obstacles[{field.scenario_index(int(swept.which[k]))}]"
        )
        out.append(
            Violation(
                kind,
                (tr.id,),
                float(t[k]),
                (float(pos[k, 0]), float(pos[k, 1])),
                depth,
                f"{tr.id}'s body hits {where} at ({pos[k, 0]:.2f}, {pos[k, 1]:.2f}) m, "
                f"t = {t[k]:.2f} s, by {depth:.3f} m",
            )
        )
    return out
