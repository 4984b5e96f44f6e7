"""The cost the swarm minimises: finish times, separation, clearance (paper eq. 1 and ours).

One call evaluates a whole swarm ``(P, dim)``: every particle's paths for every free vehicle are
discretised and profiled in one batch, sampled on a common time grid, and checked against each
other, against already planned vehicles (``Traffic``) and against the obstacles.

Two costs:

* ``makespan`` (default): the latest finish time, with separation, clearance, the workspace and
  curvature_max as hard constraints. Infeasible particles cost ``INFEASIBLE`` plus their total
  violation, so every feasible particle ranks above every infeasible one and infeasible ones rank
  by how much they violate (Deb's feasibility rules). A tie-breaker of 1e-3 x the mean finish
  time prefers, among plans of equal makespan, the one where the others are also early.
* ``paper``: eq. (1) as we read it. The extraction lost the fraction bar, so we read
  f = k_t max_i T_f,i + k_nd / min_{i != j, t} ||O_b,i(t) - O_b,j(t)||, with k_nd = 1000 when
  some pair comes closer than the required distance ("restricted area") and 10 otherwise ("safe
  area"). This is the only reading in which the switch works as the text says: the cost jumps up
  when a particle enters the restricted area (1000/d > 10/d), so particles are pushed out of it.
  Obstacle clearance is still added as a penalty. It rewards distance over time in the safe area,
  which is why the paper's plan is slow (8.2 s).

Separation between samples is checked in continuous time: between two samples each vehicle is
taken to move along the chord, and the minimum of the relative motion over the interval is a
closed form; a vehicle's true position is within a_max dt^2 / 8 of its chord, and the sampled
polyline within the grid's sagitta K ds^2 / 8 of the curve, both subtracted from the distance.

The profiles are those of a coarse grid (``nodes_per_piece``) whose node curvatures are raised
where an interval needs it (:func:`fleetplan.geometry.bezier.discretise`), so the limits hold between
nodes too: the final plan can drive this very timing, and what the search checked for
separation is then what the vehicles do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from fleetplan import kernels
from fleetplan.geometry.bezier import PathGrid, discretise
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.limits import Limits
from fleetplan.model.vehicle import Footprint, Vehicle
from fleetplan.motion.profile import GridProfile, grid_profile, sample_grid_track
from fleetplan.search.bodies import (
    Body,
    BodyTrack,
    body_tracks,
    cover_nodes,
    cover_positions,
    required_matrix,
    sample_headings,
)

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]
_Batch = TypeVar("_Batch")

INFEASIBLE = 1.0e3
#: Smallest |B'(u)| of a piece, relative to its control-polygon length, that the search accepts.
#: Below it a piece has a near-cusp: the minimum-time profile then crawls through a turn of
#: millimetre radius, legal under the limits but useless to a vehicle and unresolvable by any
#: sampled check. Straight pieces have 3 (|B'| = 3 x legs / 3 x ...), start pivots >= 0.06.
MIN_REGULARITY = 0.05
#: Extra separation the search asks for (m) by default. The final plan either keeps the search
#: grid's timing (then it is exactly what was checked, up to the polyline sagitta, which the
#: check subtracts) or takes the fine grid's slightly faster timing when that passes too (see
#: ``fleetplan.search.build.build_plan``); the margin absorbs rounding, and the planner raises it
#: and searches again if the final check still finds a pair too close.
SEARCH_MARGIN = 1.0e-2


#: Windows by which the planned vehicles' cached samples grow (see FleetCost._against_traffic).
TRAFFIC_BLOCK = 64

#: Fewest grid nodes per piece a path of many pieces gets in the search (see search_nodes).
MIN_NODES_PER_PIECE = 16


def search_nodes(nodes_per_piece: int, pieces: int) -> int:
    """Grid nodes per piece in the search for a path of ``pieces`` pieces.

    ``nodes_per_piece`` for one or two pieces; a path of more pieces (a car route of many short
    arcs) shares about twice that over all of them, at least ``MIN_NODES_PER_PIECE`` each: its
    pieces are short, and the profile's cost grows with the number of nodes.
    """
    if pieces <= 2:
        return int(nodes_per_piece)
    return max(
        MIN_NODES_PER_PIECE, min(int(nodes_per_piece), int(np.ceil(2 * nodes_per_piece / pieces)))
    )


@dataclass(frozen=True)
class VehicleSpec:
    """What the cost needs to know of one vehicle (limits as floats; inf = no limit); ``radius``
    is its disc's (0 for a rectangle vehicle, whose ``footprint`` is given)."""

    id: str
    radius: float
    v_max: float
    a_t_max: float
    a_r_max: float
    friction_ellipse: bool
    yaw_rate_max: float
    curvature_max: float
    footprint: tuple[float, float, float] | None = None  # (front, rear, width) m; None: a disc

    @property
    def a_bound(self) -> float:
        """Upper bound on |acceleration| (m/s^2), for the chord-deviation term."""
        return float(np.hypot(self.a_t_max, self.a_r_max))

    @classmethod
    def from_model(
        cls, vehicle: Vehicle, lim: Limits, footprint: Footprint | None = None
    ) -> VehicleSpec:
        """The spec of ``vehicle`` under its limits ``lim`` (the defaults with its override),
        with its ``footprint`` (None: a disc of its radius)."""
        return cls(
            vehicle.id,
            0.0 if footprint is not None else float(vehicle.radius),
            float(lim.v_max),
            float(lim.a_t_max),
            float(lim.a_r_max),
            bool(lim.friction_ellipse),
            np.inf if lim.yaw_rate_max is None else float(lim.yaw_rate_max),
            np.inf if lim.curvature_max is None else float(lim.curvature_max),
            None
            if footprint is None
            else (float(footprint.front), float(footprint.rear), float(footprint.width)),
        )


@dataclass(frozen=True)
class CostSettings:
    kind: str = "makespan"  # "makespan" | "paper"
    nodes_per_piece: int = 48
    dt_check: float = 0.02
    k_t: float = 1.0
    k_nd_restricted: float = 1000.0
    k_nd_safe: float = 10.0
    window: int = 16  # samples per broad-phase window against traffic
    margin: float = SEARCH_MARGIN  # extra separation and clearance asked for in the search (m)
    curvature_margin: float = 0.02  # the search keeps curvature below (1 - this) x curvature_max


@dataclass(frozen=True)
class Traffic:
    """Vehicles already planned, sampled every ``dt`` from t = 0: ``positions`` ``(G, K, 2)``.

    After its last sample a vehicle stays where it is (at its goal). ``a_bound`` ``(G,)`` bounds
    each one's acceleration; ``separation`` ``(F, G)`` is the pose distance each free vehicle
    must keep from each of them (see :mod:`fleetplan.search.bodies`); ``deviation`` ``(G, K)`` (m, default 0) how far each sample may be from
    the true position on the curve (from :func:`fleetplan.motion.profile.sample_grid_track`);
    ``until`` ``(G,)`` (default: never) the sample index from which each one is out of the
    picture: intervals from it on are not checked. A vehicle that leaves the picture keeps its
    last position rather than jumping away, because a jump would be read as a straight drive
    across the map within one interval. ``bodies`` ``(G,)`` (default: discs of no radius, whose
    separation says it all) with, when some are rectangles, their body heading ``units``
    ``(G, K, 2)`` and angle bounds ``unit_err`` ``(G, K)`` (rad).
    """

    positions: FloatArray
    a_bound: FloatArray
    separation: FloatArray
    dt: float
    deviation: FloatArray | None = None
    until: FloatArray | None = None
    bodies: tuple[Body, ...] | None = None
    units: FloatArray | None = None
    unit_err: FloatArray | None = None

    @property
    def rectangles(self) -> bool:
        """Whether some planned vehicle has a rectangle body (then ``units`` are given)."""
        return self.bodies is not None and any(b.rectangle for b in self.bodies)

    def padded_units(self, k: int) -> tuple[FloatArray, FloatArray]:
        """Heading units ``(G, k, 2)`` and their angle bounds ``(G, k)``, holding the last."""
        assert self.units is not None and self.unit_err is not None
        u, e = self.units, self.unit_err
        g, n, _ = u.shape
        if k <= n:
            return u[:, :k], e[:, :k]
        tail = np.broadcast_to(u[:, -1:], (g, k - n, 2))
        return np.concatenate([u, tail], axis=1), np.concatenate([e, np.zeros((g, k - n))], 1)

    def __post_init__(self) -> None:
        if self.deviation is None:
            object.__setattr__(self, "deviation", np.zeros(self.positions.shape[:2]))
        if self.until is None:
            object.__setattr__(self, "until", np.full(self.positions.shape[0], np.inf))

    def padded_deviation(self, k: int) -> FloatArray:
        """``deviation`` on ``k`` samples ``(G, k)``; held vehicles are at a node (0)."""
        dev = np.asarray(self.deviation)
        g, n = dev.shape
        if k <= n:
            return dev[:, :k]
        return np.concatenate([dev, np.zeros((g, k - n))], axis=1)

    @property
    def horizon(self) -> float:
        return (self.positions.shape[1] - 1) * self.dt

    def padded(self, k: int) -> FloatArray:
        """Positions on ``k`` samples, holding the last one: ``(G, k, 2)``."""
        g, n, _ = self.positions.shape
        if k <= n:
            return self.positions[:, :k]
        tail = np.broadcast_to(self.positions[:, -1:], (g, k - n, 2))
        return np.concatenate([self.positions, tail], axis=1)


def interval_min_distance(rel: FloatArray) -> FloatArray:
    """Minimum over each sample interval of |rel(t)| with rel linear in between.

    ``rel`` ``(..., K, 2)`` relative positions -> ``(..., K-1)``.
    """
    r0 = rel[..., :-1, :]
    d = rel[..., 1:, :] - r0
    dd = (d * d).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(dd > 0, -(r0 * d).sum(axis=-1) / dd, 0.0)
    tau = np.clip(tau, 0.0, 1.0)
    return np.linalg.norm(r0 + tau[..., None] * d, axis=-1)


@dataclass(frozen=True)
class Evaluation:
    """One swarm's evaluation, ``P`` particles and ``F`` free vehicles.

    ``finish`` ``(P, F)`` s; ``makespan`` ``(P,)``; ``closest`` ``(P,)`` the smallest (continuous)
    distance minus required separation over all pairs (m, negative = too close);
    ``min_distance`` ``(P,)`` the smallest distance itself; ``violation`` ``(P,)`` total constraint
    violation (0 = feasible); ``cost`` ``(P,)``.
    """

    finish: FloatArray
    makespan: FloatArray
    closest: FloatArray
    min_distance: FloatArray
    violation: FloatArray
    cost: FloatArray

    @property
    def feasible(self) -> NDArray[np.bool_]:
        return self.violation <= 0.0


@dataclass(frozen=True)
class Track:
    """One vehicle's search-grid timing for ``P`` particles: its path ``grid`` (``points``
    ``(P, M, 2)``), minimum-time ``profile`` on it, departure ``delay`` ``(P,)`` s and speed
    ``scale`` ``(P,)``."""

    grid: PathGrid
    profile: GridProfile
    delay: FloatArray
    scale: FloatArray

    @property
    def finish(self) -> FloatArray:
        """Finish times ``(P,)`` s: departure + duration / speed scale."""
        return self.delay + self.profile.duration / self.scale


@dataclass(frozen=True)
class _TrafficWindows:
    """The planned vehicles' samples padded to ``cap`` samples, computed once per FleetCost:
    ``positions`` ``(G, cap, 2)``, interval deviation bounds ``deviation`` ``(G, cap-1)`` and
    their running maximum ``running`` ``(G, cap-1)``, window ``boxes`` ``(G, n_cap, 4)`` and
    ``present`` ``(G, n_cap)`` (the window starts before the vehicle leaves the picture),
    ``until`` ``(G,)`` and the distances ``required`` ``(F', G)`` of the free tracks. With
    rectangles, G counts the planned vehicles' body tracks rather than the vehicles."""

    positions: FloatArray
    deviation: FloatArray
    running: FloatArray
    boxes: FloatArray
    present: BoolArray
    until: FloatArray
    required: FloatArray


class FleetCost:
    """Evaluates particles of the free vehicles' decision variables (see module docstring).

    ``specs`` and ``encodings``: one per free vehicle (F); ``separation`` ``(F, F)`` required
    centre distances; ``traffic``: already planned vehicles or None.
    """

    def __init__(
        self,
        specs: list[VehicleSpec],
        encodings: list[VehicleEncoding],
        separation: FloatArray,
        obstacles: ObstacleField,
        settings: CostSettings,
        traffic: Traffic | None = None,
        bodies: Sequence[Body] | None = None,
        rules: tuple[float, bool] = (0.0, False),
    ) -> None:
        self.specs = specs
        self.encodings = encodings
        self.separation = np.asarray(separation, dtype=float)
        self.obstacles = obstacles
        self.settings = settings
        self.traffic = traffic
        ends = np.cumsum([e.dim for e in encodings])
        self.slices = [slice(int(b - e.dim), int(b)) for b, e in zip(ends, encodings)]
        self.dim = int(ends[-1]) if len(ends) else 0
        self.evaluations = 0
        self._traffic_cache: _TrafficWindows | None = None  # see _traffic_windows
        self._a_bound = np.array([s.a_bound for s in specs])
        self._limits = np.array(
            [
                [
                    s.v_max,
                    s.a_t_max,
                    s.a_r_max,
                    float(s.friction_ellipse),
                    s.yaw_rate_max,
                    s.curvature_max,
                ]
                for s in specs
            ]
        ).reshape(-1, 6)
        lo, hi = zip(*(e.bounds() for e in encodings))
        self.lower = np.concatenate(lo)
        self.upper = np.concatenate(hi)
        self._setup_bodies(bodies, rules)

    def _setup_bodies(self, bodies: Sequence[Body] | None, rules: tuple[float, bool]) -> None:
        """The free vehicles' bodies (default: their discs) and the tracks the checks use."""
        self.bodies = (
            list(bodies) if bodies is not None else [Body.disc(s.radius) for s in self.specs]
        )
        self.clearance, self.pose_rule = float(rules[0]), bool(rules[1])
        self.tracks: list[BodyTrack] = [
            t for i, b in enumerate(self.bodies) for t in body_tracks(i, b, self.pose_rule)
        ]
        # Discs only: one track per vehicle at its pose, and the separation says it all.
        self.rectangles = any(b.rectangle for b in self.bodies) or bool(
            self.traffic is not None and self.traffic.rectangles
        )
        self._required = (
            required_matrix(self.tracks, self.tracks, self.separation, self.clearance)
            if self.rectangles
            else self.separation
        )

    def initial(self) -> FloatArray:
        return np.concatenate([e.initial() for e in self.encodings])

    # -- pieces of one evaluation ------------------------------------------------------------
    def decode(self, x: FloatArray) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
        """Per free vehicle: control points ``(P, pieces, 4, 2)``, delay ``(P,)``, scale ``(P,)``."""
        return [enc.decode(x[:, sl]) for enc, sl in zip(self.encodings, self.slices)]

    def profiles(
        self, x: FloatArray, decoded: list[tuple[FloatArray, FloatArray, FloatArray]] | None = None
    ) -> list[Track]:
        """Per free vehicle: its :class:`Track` for particles ``x`` ``(P, dim)``.

        Vehicles whose paths have the same pieces and directions are discretised and profiled
        together in one batch of P x (group size) rows. ``decoded`` is :meth:`decode` of ``x``
        when the caller has it already.
        """
        p = x.shape[0]
        decoded_all = self.decode(x) if decoded is None else decoded
        groups: dict[tuple[int, ...], list[int]] = {}
        for i, enc in enumerate(self.encodings):
            groups.setdefault(enc.directions, []).append(i)
        out: list[Track | None] = [None] * len(self.encodings)
        for directions, members in groups.items():
            decoded = [decoded_all[i] for i in members]
            cp = np.concatenate([d[0] for d in decoded])  # (G*P, pieces, 4, 2), vehicle-major
            lim = self._limits[members]  # (G, 6)
            yaw = bool(np.isfinite(lim[:, 4]).any())
            nodes = search_nodes(self.settings.nodes_per_piece, len(directions))
            # Conservative curvature: the final plan can then follow this very timing (see
            # fleetplan.search.build.build_plan), so what the search checked is what is driven.
            grid = discretise(cp, nodes, directions, yaw=yaw)
            rows = np.repeat(lim, p, axis=0)
            prof = grid_profile(
                grid,
                rows[:, 0],
                rows[:, 1],
                rows[:, 2],
                friction_ellipse=rows[:, 3] > 0,
                yaw_rate_max=rows[:, 4],
                curvature_max=rows[:, 5],
            )
            for g, i in enumerate(members):
                sl = slice(g * p, (g + 1) * p)
                out[i] = Track(_take(grid, sl), _take(prof, sl), decoded[g][1], decoded[g][2])
        return [t for t in out if t is not None]

    def evaluate(self, x: FloatArray) -> Evaluation:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        p = x.shape[0]
        self.evaluations += p
        decoded = self.decode(x)
        parts = self.profiles(x, decoded)
        finish = np.stack([t.delay + t.profile.duration / t.scale for t in parts], axis=1)  # (P, F)
        violation = np.zeros(p)
        cps = [d[0] for d in decoded]
        for k, (track, spec) in enumerate(zip(parts, self.specs)):
            grid, prof = track.grid, track.profile
            # The fine final grid sees curvature peaks between the search nodes: keep a margin.
            kmax = spec.curvature_max * (1.0 - self.settings.curvature_margin)
            bad_curv = grid.kappa_max > kmax
            if np.any(bad_curv):
                excess = (grid.kappa_max - kmax) / kmax
                violation += np.where(bad_curv, np.nan_to_num(excess, posinf=INFEASIBLE), 0.0)
            violation += np.where(np.isfinite(prof.duration), 0.0, INFEASIBLE)
            violation += 10.0 * np.clip(MIN_REGULARITY - grid.regularity, 0.0, None)
            if not self.obstacles.empty:
                violation += self._obstacle_violation(k, track, cps[k])
        finite = np.where(np.isfinite(finish), finish, np.nan)
        makespan = finish.max(axis=1)
        horizon = float(np.nanmax(finite)) if np.any(np.isfinite(finite)) else 0.0
        if self.traffic is not None:
            horizon = max(horizon, self.traffic.horizon)
        closest, min_dist, sep_violation = self._separation(parts, horizon, p)
        violation += sep_violation
        if self.settings.kind == "paper":
            s = self.settings
            restricted = closest < 0.0
            k_nd = np.where(restricted, s.k_nd_restricted, s.k_nd_safe)
            with np.errstate(divide="ignore"):
                term = np.where(np.isfinite(min_dist), k_nd / np.maximum(min_dist, 1e-6), 0.0)
            other = violation - sep_violation  # obstacles, curvature: still penalised
            cost = s.k_t * makespan + term + np.where(other > 0, INFEASIBLE + other, 0.0)
        else:
            tie = 1e-3 * finish.mean(axis=1)
            cost = np.where(violation > 0, INFEASIBLE + violation, makespan + tie)
        cost = np.where(np.isfinite(cost), cost, 10 * INFEASIBLE)
        return Evaluation(finish, makespan, closest, min_dist, violation, cost)

    def __call__(self, x: FloatArray) -> FloatArray:
        return self.evaluate(x).cost

    def _obstacle_violation(self, k: int, track: Track, cps: FloatArray) -> FloatArray:
        """Free vehicle k's obstacle and workspace violation ``(P,)``, disc by disc of its body.

        The search polyline cuts curves by up to K ds^2 / 8 between its nodes, the final samples
        do not: each segment's bulge, and the margin everywhere. A covering disc off the pose
        strays further (:func:`fleetplan.search.bodies.cover_nodes`), and its path leaves the
        pieces' control hulls, so it is measured against every obstacle.
        """
        body, grid = self.bodies[k], track.grid
        grow = body.radius + self.settings.margin
        if not body.rectangle:
            return self.obstacles.clearance(grid.points, grow, cps, bulge=grid.sagitta).violation
        total = np.zeros(grid.points.shape[0])
        for offset in body.offsets:
            pts, bulge = cover_nodes(grid, self.encodings[k].directions, offset)
            total += self.obstacles.clearance(pts, grow, None, bulge=bulge).violation
        return total

    def _separation(
        self, parts: list[Track], horizon: float, p: int
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Closest approach minus separation, closest distance, and violation, each ``(P,)``."""
        dt = self.settings.dt_check
        closest = np.full(p, np.inf)
        min_dist = np.full(p, np.inf)
        violation = np.zeros(p)
        f = len(self.specs)
        if (f < 2 and self.traffic is None) or horizon <= 0.0:
            return closest, min_dist, violation
        k = int(np.ceil(horizon / dt)) + 2
        times = np.arange(k) * dt
        tracks = [
            sample_grid_track(t.profile, t.grid.points, t.grid.sagitta, times, t.delay, t.scale)
            for t in parts
        ]
        pos = [p_ for p_, _ in tracks]  # F x (P, K, 2)
        sample_dev = [e for _, e in tracks]  # F x (P, K)
        owners = list(range(f))
        if self.rectangles:
            pos, sample_dev = self._disc_samples(parts, pos, sample_dev, times)
            owners = [t.owner for t in self.tracks]
        chords = [float(self._a_bound[i] * dt * dt / 8.0) for i in owners]
        if f >= 2:
            self._free_pairs(pos, sample_dev, chords, owners, (closest, min_dist, violation))
        if self.traffic is not None:
            self._against_traffic(pos, sample_dev, chords, k, dt, closest, min_dist, violation)
        return closest, min_dist, violation

    def _free_pairs(
        self,
        pos: list[FloatArray],
        sample_dev: list[FloatArray],
        chords: list[float],
        owners: list[int],
        out: tuple[FloatArray, FloatArray, FloatArray],
    ) -> None:
        """Every pair of the free vehicles' tracks ``pos`` ``(P, K, 2)`` of different owners."""
        dt = self.settings.dt_check
        # The chord deviation between time samples, a dt^2 / 8, and the polyline's deviation
        # from the curve at either end sample.
        dev = [c + np.maximum(e[:, :-1], e[:, 1:]) for c, e in zip(chords, sample_dev)]
        n = len(pos)
        for a in range(n):
            for b in range(a + 1, n):
                need = self._required[a, b]
                if owners[a] == owners[b] or not np.isfinite(need):
                    continue
                dmin = interval_min_distance(pos[a] - pos[b]) - dev[a] - dev[b]  # (P, K-1)
                self._accumulate(dmin - need, dmin, dt, self.settings.margin, *out)

    def _disc_samples(
        self,
        parts: list[Track],
        pos: list[FloatArray],
        sample_dev: list[FloatArray],
        times: FloatArray,
    ) -> tuple[list[FloatArray], list[FloatArray]]:
        """The samples of every track of :attr:`tracks`: centres ``(P, K, 2)`` and bounds."""
        headings: dict[int, tuple[FloatArray, FloatArray]] = {}
        out_pos, out_dev = [], []
        for t in self.tracks:
            i = t.owner
            if t.offset == 0.0:
                out_pos.append(pos[i])
                out_dev.append(sample_dev[i])
                continue
            if i not in headings:
                tr, dirs = parts[i], self.encodings[i].directions
                headings[i] = sample_headings(tr.profile, tr.grid, dirs, times, tr.delay, tr.scale)
            c, d = cover_positions(pos[i], sample_dev[i], *headings[i], t.offset)
            out_pos.append(c)
            out_dev.append(d)
        return out_pos, out_dev

    @staticmethod
    def _accumulate(
        gap: FloatArray,
        dmin: FloatArray,
        dt: float,
        margin: float,
        closest: FloatArray,
        min_dist: FloatArray,
        violation: FloatArray,
    ) -> None:
        np.minimum(closest, gap.min(axis=-1), out=closest)
        np.minimum(min_dist, dmin.min(axis=-1), out=min_dist)
        deficit = np.clip(margin - gap, 0.0, None)
        violation += deficit.max(axis=-1) + deficit.sum(axis=-1) * dt

    def _against_traffic(
        self,
        pos: list[FloatArray],
        sample_dev: list[FloatArray],
        chords: list[float],
        k: int,
        dt: float,
        closest: FloatArray,
        min_dist: FloatArray,
        violation: FloatArray,
    ) -> None:
        """Free vehicles' tracks ``pos`` against planned ones, with a broad phase over windows.

        Each window of ``settings.window`` intervals gets a bounding box per trajectory; exact
        interval distances are computed only for (particle, planned track, window) triples whose
        boxes come within the required separation.
        """
        assert self.traffic is not None
        w = self.settings.window
        n_win = int(np.ceil((k - 1) / w))
        need = n_win * w + 1
        windows = self._traffic_windows(need, n_win, dt)
        t_dev_max = np.ascontiguousarray(windows.running[:, need - 2])
        for a, cand in enumerate(pos):
            traffic_intervals(
                cand,
                sample_dev[a],
                chords[a],
                windows,
                windows.until,
                np.ascontiguousarray(windows.required[a], dtype=float),
                t_dev_max,
                SimpleNamespace(margin=self.settings.margin, w=w, n_win=n_win, dt=dt),
                (closest, min_dist, violation),
            )

    def _traffic_windows(self, need: int, n_win: int, dt: float) -> _TrafficWindows:
        """The planned vehicles' padded samples, deviation bounds and window boxes.

        The planned vehicles do not move between swarm iterations: these are computed once, for
        a horizon rounded up (the swarm's horizon changes with every batch), and each batch uses
        their first ``need`` samples. Past its last sample a planned vehicle holds still, so a
        window's box does not depend on how far the padding goes. With rectangles, each planned
        vehicle becomes the tracks of its body (:mod:`fleetplan.search.bodies`).
        """
        assert self.traffic is not None
        cached = self._traffic_cache
        if cached is not None and cached.positions.shape[1] >= need:
            return cached
        w = self.settings.window
        cap = int(np.ceil(n_win / TRAFFIC_BLOCK)) * TRAFFIC_BLOCK * w + 1
        traffic, e, owners, required = self._traffic_tracks(cap)
        a_bound = np.asarray(self.traffic.a_bound, dtype=float)[owners]
        t_dev = a_bound[:, None] * dt * dt / 8.0 + np.maximum(e[:, :-1], e[:, 1:])
        n_cap = (cap - 1) // w
        until = np.asarray(self.traffic.until, dtype=float)[owners]
        # Windows that start at or after a vehicle's ``until`` have nothing to check.
        present = (np.arange(n_cap) * w)[None, :] < until[:, None]
        # Running maximum of the deviation bound: the largest over any first ``need``.
        running = np.maximum.accumulate(t_dev, axis=1)
        boxes = _window_boxes(traffic, w, n_cap)
        cached = _TrafficWindows(traffic, t_dev, running, boxes, present, until, required)
        self._traffic_cache = cached
        return cached

    def _traffic_tracks(self, cap: int) -> tuple[FloatArray, FloatArray, IntArray, FloatArray]:
        """The planned vehicles' tracks on ``cap`` samples: centres ``(T, cap, 2)``, sample
        bounds ``(T, cap)``, owners ``(T,)`` and the distances required ``(F', T)`` of the
        free vehicles' tracks."""
        traffic = self.traffic
        assert traffic is not None
        positions, e = traffic.padded(cap), traffic.padded_deviation(cap)
        g = positions.shape[0]
        if not self.rectangles:
            return positions, e, np.arange(g), np.asarray(traffic.separation, dtype=float)
        bodies = traffic.bodies or tuple(Body.disc(0.0) for _ in range(g))
        tracks = [t for j, b in enumerate(bodies) for t in body_tracks(j, b, self.pose_rule)]
        units, err = traffic.padded_units(cap) if traffic.units is not None else (None, None)
        pos, dev = [], []
        for t in tracks:
            if t.offset == 0.0 or units is None or err is None:
                pos.append(positions[t.owner])
                dev.append(e[t.owner])
                continue
            c, d = cover_positions(
                positions[t.owner], e[t.owner], units[t.owner], err[t.owner], t.offset
            )
            pos.append(c)
            dev.append(d)
        owners = np.array([t.owner for t in tracks], dtype=np.intp)
        required = required_matrix(self.tracks, tracks, traffic.separation, self.clearance)
        return np.stack(pos), np.stack(dev), owners, required


def _traffic_intervals_compiled(
    fast: SimpleNamespace,
    cand: FloatArray,
    cand_dev: FloatArray,
    chord: float,
    windows: _TrafficWindows,
    until: FloatArray,
    separation: FloatArray,
    t_dev_max: FloatArray,
    opts: SimpleNamespace,
    out: tuple[FloatArray, FloatArray, FloatArray],
) -> None:
    """:func:`traffic_intervals` by the compiled kernel (on the whole padded cache)."""
    fast.traffic_intervals(
        np.ascontiguousarray(cand),
        np.ascontiguousarray(cand_dev),
        chord,
        windows.positions,
        windows.deviation,
        windows.boxes,
        windows.present,
        until,
        separation,
        t_dev_max,
        opts.margin,
        opts.w,
        opts.n_win,
        opts.dt,
        *out,
    )


@kernels.dispatch(_traffic_intervals_compiled)
def traffic_intervals(
    cand: FloatArray,
    cand_dev: FloatArray,
    chord: float,
    windows: _TrafficWindows,
    until: FloatArray,
    separation: FloatArray,
    t_dev_max: FloatArray,
    opts: SimpleNamespace,
    out: tuple[FloatArray, FloatArray, FloatArray],
) -> None:
    """One free vehicle's particles ``cand`` ``(P, K, 2)`` against the planned ones.

    ``cand_dev`` ``(P, K)`` each sample's distance bound from the curve, ``chord`` the time-chord
    term a dt^2 / 8; ``separation`` ``(G,)`` and ``t_dev_max`` ``(G,)`` per planned vehicle;
    ``opts``: ``margin`` (m), window width ``w``, windows checked ``n_win``, ``dt`` (s). Adds to
    ``out`` = (closest, min_dist, violation), each ``(P,)``, in place.
    """
    closest, min_dist, violation = out
    w, n_win, dt = opts.w, opts.n_win, opts.dt
    need = n_win * w + 1
    # The whole-array code below takes the planned vehicles cut to this horizon.
    traffic, t_dev = windows.positions[:, :need], windows.deviation[:, : need - 1]
    t_win, present = windows.boxes[:, :n_win], windows.present[:, :n_win]
    c_dev = chord + np.maximum(cand_dev[:, :-1], cand_dev[:, 1:])  # (P, K-1)
    pad = need - cand.shape[1]
    if pad:
        cand = np.concatenate([cand, np.repeat(cand[:, -1:], pad, axis=1)], axis=1)
        # Held at the goal (a node of the path): only the time-chord term remains.
        c_dev = np.concatenate([c_dev, np.full((c_dev.shape[0], pad), chord)], axis=1)
    # The exact test subtracts both deviation bounds, so the boxes must be compared with them
    # added, or windows in that band would be skipped.
    band = opts.margin + c_dev.max(axis=1)[:, None, None] + t_dev_max[None, :, None] + 1e-9
    reach = separation[None, :, None] + band  # (P, G, 1)
    c_win = _window_boxes(cand, w, n_win)  # (P, n_win, 4)
    near = _boxes_near(c_win, t_win, reach) & present[None]  # (P, G, n_win)
    pi, gi, wi = np.nonzero(near)
    if not pi.size:
        return
    steps = wi[:, None] * w + np.arange(w + 1)[None, :]  # (T, w+1)
    rel = cand[pi[:, None], steps] - traffic[gi[:, None], steps]  # (T, w+1, 2)
    ints = steps[:, :-1]
    dmin = interval_min_distance(rel) - c_dev[pi[:, None], ints] - t_dev[gi[:, None], ints]
    # A window that straddles ``until``: its later intervals are not checked.
    dmin[ints >= until[gi][:, None]] = np.inf  # (T, w)
    gap = dmin - separation[gi][:, None]
    deficit = np.clip(opts.margin - gap, 0.0, None)
    np.minimum.at(closest, pi, gap.min(axis=1))
    np.minimum.at(min_dist, pi, dmin.min(axis=1))
    violation += np.bincount(pi, deficit.sum(axis=1) * dt, minlength=violation.size)
    worst = np.zeros(violation.size)
    np.maximum.at(worst, pi, deficit.max(axis=1))
    violation += worst


def _boxes_near(c_win: FloatArray, t_win: FloatArray, reach: FloatArray) -> BoolArray:
    """Which (particle, planned vehicle, window) boxes ``(P, n, 4)`` / ``(G, n, 4)`` come
    closer than ``reach`` ``(P, G, 1)`` along both axes: ``(P, G, n)``."""
    gap_x = np.maximum(
        c_win[:, None, :, 0] - t_win[None, :, :, 2],
        t_win[None, :, :, 0] - c_win[:, None, :, 2],
    )
    gap_y = np.maximum(
        c_win[:, None, :, 1] - t_win[None, :, :, 3],
        t_win[None, :, :, 1] - c_win[:, None, :, 3],
    )
    return (gap_x < reach) & (gap_y < reach)


def _take(obj: _Batch, rows: slice) -> _Batch:
    """The same frozen array container restricted to batch ``rows`` (first axis)."""
    fields = {}
    for name, value in vars(obj).items():
        arr = np.asarray(value)
        per_row = arr.ndim >= 1 and name not in getattr(type(obj), "SHARED_FIELDS", ())
        fields[name] = value[rows] if per_row else value
    return type(obj)(**fields)


def _window_boxes(pos: FloatArray, w: int, n_win: int) -> FloatArray:
    """Bounding boxes (xmin, ymin, xmax, ymax) of windows of ``w`` intervals: ``(R, K, 2)`` -> ``(R, n_win, 4)``.

    Window k spans samples k w .. (k + 1) w; offset j of every window is one strided slice, so
    w + 1 element-wise minima and maxima replace a reduction over a strided axis (4x faster on
    the CL-CBS fleets' 20 x 1600 samples).
    """
    lo = pos[:, 0 : n_win * w : w].copy()  # (R, n_win, 2)
    hi = lo.copy()
    for j in range(1, w + 1):
        s = pos[:, j : n_win * w + 1 : w][:, :n_win]
        np.minimum(lo, s, out=lo)
        np.maximum(hi, s, out=hi)
    return np.concatenate([lo, hi], axis=-1)
