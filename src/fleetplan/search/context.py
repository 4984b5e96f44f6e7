"""What one planning run's strategies share, one floor below all of them.

A :class:`SearchContext` holds the compiled :class:`~fleetplan.search.problem.Problem`, the
cost settings in force (the planner widens their margin between attempts), the random
generator, the time budget, the progress callback, the counters and a typed cache of search-grid
tracks. It is frozen: a changed budget or cost is a new context (:func:`dataclasses.replace`)
sharing the same generator, counters and cache. Strategies read it; they return what they found
(a :class:`~fleetplan.search.candidate.Candidate` and their records) instead of writing it here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.search.cost import CostSettings, FleetCost, Track, Traffic
from fleetplan.search.problem import Problem
from fleetplan.search.swarm import SwarmSettings, minimise

FloatArray = NDArray[np.float64]

#: progress(stage, iteration, total, best_makespan, feasible)
ProgressFn = Callable[[str, int, int, float, bool], None]
#: A swarm's best cost at or above this is an infeasible plan (see search.cost.INFEASIBLE).
FEASIBLE_BELOW = 1e3


@dataclass(frozen=True)
class Budget:
    """When the search stops: at ``deadline`` (``time.perf_counter`` seconds; inf: never) or
    as soon as ``interrupted()`` returns True. ``end`` (s, the same clock) is when the final
    plan must be built: the time limit; the search's deadline is earlier by the build's
    reserve. ``output_s_per_sample``: what the caller spends per vehicle and sample of the
    plan after it is returned (writing it), counted in the build's time."""

    deadline: float = float("inf")
    interrupted: Callable[[], bool] | None = None
    end: float = float("inf")
    output_s_per_sample: float = 0.0

    @property
    def limited(self) -> bool:
        return bool(np.isfinite(self.deadline))

    def should_stop(self) -> bool:
        if self.interrupted is not None and self.interrupted():
            return True
        return time.perf_counter() > self.deadline


@dataclass
class Counters:
    """Counts of one planning run. ``repaired`` (vehicles a repair made feasible),
    ``swapped`` (swaps that let a failed vehicle pass) and ``mended`` (vehicles re-planned
    after a final check's small miss) stay None until their policy first counts."""

    evaluations: int = 0
    repaired: int | None = None
    swapped: int | None = None
    mended: int | None = None

    def count(self, name: Literal["repaired", "swapped", "mended"], k: int) -> None:
        """Add ``k`` to the counter ``name`` (one of the fields)."""
        setattr(self, name, (getattr(self, name) or 0) + k)

    def info(self) -> dict[str, int]:
        """The counters that counted, by name (evaluations is reported on its own)."""
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name != "evaluations" and getattr(self, f.name) is not None
        }


@dataclass(frozen=True, eq=False)
class _CachedTrack:
    encoding: VehicleEncoding
    key: bytes
    track: Track


@dataclass
class TrackCache:
    """Per vehicle the last search-grid :class:`Track` asked for: planned vehicles are profiled
    once, not again for every vehicle planned after them. An entry holds for the same encoding
    object and the same decision vector."""

    entries: dict[int, _CachedTrack] = field(default_factory=dict)

    def get(self, i: int, encoding: VehicleEncoding, x: FloatArray) -> Track | None:
        hit = self.entries.get(i)
        if hit is not None and hit.encoding is encoding and hit.key == x.tobytes():
            return hit.track
        return None

    def put(self, i: int, encoding: VehicleEncoding, x: FloatArray, track: Track) -> None:
        self.entries[i] = _CachedTrack(encoding, x.tobytes(), track)


@dataclass(frozen=True)
class SwarmRun:
    """A swarm's best decision vector ``x`` ``(dim,)`` and its cost."""

    x: FloatArray
    cost: float

    @property
    def feasible(self) -> bool:
        return self.cost < FEASIBLE_BELOW


@dataclass(frozen=True, eq=False)
class SearchContext:
    """The shared state of one planning run (see the module docstring)."""

    problem: Problem
    cost: CostSettings
    rng: np.random.Generator
    budget: Budget = field(default_factory=Budget)
    progress: ProgressFn | None = None
    counters: Counters = field(default_factory=Counters)
    tracks: TrackCache = field(default_factory=TrackCache)

    @classmethod
    def start(
        cls,
        problem: Problem,
        seed: int,
        budget: Budget | None = None,
        progress: ProgressFn | None = None,
    ) -> SearchContext:
        """A fresh context: the problem's cost settings, a generator seeded with ``seed``."""
        return cls(problem, problem.cost, np.random.default_rng(seed), budget or Budget(), progress)

    @property
    def swarm(self) -> SwarmSettings:
        return self.problem.swarm

    def should_stop(self) -> bool:
        return self.budget.should_stop()

    def fleet_cost(
        self,
        encodings: Sequence[VehicleEncoding],
        free: Sequence[int],
        traffic: Traffic | None = None,
    ) -> FleetCost:
        """The cost of vehicles ``free`` (with route shapes ``encodings``, one per vehicle of
        the problem) against ``traffic``."""
        free = list(free)
        return FleetCost(
            [self.problem.specs[i] for i in free],
            [encodings[i] for i in free],
            self.problem.separation[np.ix_(free, free)],
            self.problem.obstacles,
            self.cost,
            traffic,
            [self.problem.bodies[i] for i in free] if self.problem.bodies else None,
            (self.problem.min_clearance, self.problem.pose_rule),
        )

    def solo_cost(
        self, i: int, encoding: VehicleEncoding, traffic: Traffic | None = None
    ) -> FleetCost:
        """The cost of vehicle i alone on route shape ``encoding`` (against ``traffic``)."""
        spec = self.problem.specs[i]
        bodies = [self.problem.bodies[i]] if self.problem.bodies else None
        return FleetCost(
            [spec],
            [encoding],
            np.zeros((1, 1)),
            self.problem.obstacles,
            self.cost,
            traffic,
            bodies,
            (self.problem.min_clearance, self.problem.pose_rule),
        )

    def track(self, i: int, encoding: VehicleEncoding, x: FloatArray) -> Track:
        """Vehicle i's search-grid track (one particle) for decision vector ``x`` ``(dim,)``."""
        x = np.asarray(x, dtype=float)
        hit = self.tracks.get(i, encoding, x)
        if hit is not None:
            return hit
        track = self.solo_cost(i, encoding).profiles(x[None])[0]
        self.tracks.put(i, encoding, x, track)
        return track

    def finish(self, i: int, encoding: VehicleEncoding, x: FloatArray) -> float:
        """Vehicle i's finish time (s) on the search grid: departure + duration / speed scale."""
        t = self.track(i, encoding, x)
        return float(t.delay[0] + t.profile.duration[0] / t.scale[0])

    def run_swarm(
        self,
        fc: FleetCost,
        stage: str,
        initial: FloatArray | None,
        settings: SwarmSettings | None = None,
    ) -> SwarmRun:
        """One swarm on ``fc`` from the rows ``initial`` ``(n0, dim)``, reported as ``stage``."""
        settings = settings or self.swarm
        total = settings.iterations
        progress = self.progress

        def report(k: int, best: float) -> None:
            if progress is not None:
                feasible = best < FEASIBLE_BELOW
                progress(stage, k, total, best if feasible else float("nan"), feasible)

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
        self.counters.evaluations += fc.evaluations
        return SwarmRun(result.best_x, result.best_cost)
