"""How long the final plan may take to build, and what the build gives up when time is short.

Without a time limit or an interrupt the build is never paced: fine profiles (about 2 mm
apart) sampled every ``dt``. With one, the plan must be ready by the limit (the budget's
``end``), or ``INTERRUPT_GRACE_S`` after an interrupt is first seen. The profiles get a share
of the time left (``PROFILE_SHARE``); when the ones built so far say the rest will not fit,
the rest are built on coarser grids (``PROFILE_DS_M``). Sampling and the final check get the
remainder: their cost per sample is measured on the first vehicle (plus what the caller says
it spends per sample on the returned plan: writing it), and when all of them would not fit,
the common time grid is made coarser than ``dt`` (at least ``MIN_STEPS`` steps).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fleetplan.motion.profile import DEFAULT_DS, VelocityProfile
from fleetplan.search.context import Budget

__all__ = [
    "INTERRUPT_GRACE_S",
    "PROFILE_DS_M",
    "BuildClock",
    "ProfilePacer",
    "affordable_steps",
]

#: After an interrupt, the final plan is built within this many seconds (and written soon
#: after: the caller's cost per sample counts in it), so that a Ctrl-C is answered by a written
#: plan within 2 s even at 1000 vehicles (benchmarks/bench_large.py).
INTERRUPT_GRACE_S = 0.8
#: Arc-length spacings (m) of the profile grid, finest first; the search's own is about 0.1 m.
PROFILE_DS_M = (DEFAULT_DS, 0.02, 0.2)
#: Share of the build's time left for the profiles; the rest is for sampling and checking.
PROFILE_SHARE = 0.4
#: Sampling, the clearance and separation checks and assembling the plan cost about this many
#: times sampling the profiles alone (measured: 300 vehicles, 7200 samples, 2.8 s of sampling,
#: 2.7 s of checks).
CHECK_FACTOR = 3.0
#: Of the time left, the share the sampling and checking are planned to fill (the rest absorbs
#: the error of the estimate).
FILL = 0.7
#: The coarsest common time grid a paced build falls back to.
MIN_STEPS = 50
#: Samples timed on the first vehicle to estimate the cost of a sample.
PROBE_SAMPLES = 2000


@dataclass
class BuildClock:
    """When the final plan must be ready: ``end`` (``time.perf_counter`` s; inf: no limit),
    or ``INTERRUPT_GRACE_S`` after ``interrupted()`` is first seen True; the caller's cost
    per vehicle and sample after that (``output_s_per_sample``, s) is counted too."""

    end: float = float("inf")
    interrupted: Callable[[], bool] | None = None
    output_s_per_sample: float = 0.0

    @classmethod
    def of(cls, budget: Budget) -> BuildClock:
        return cls(budget.end, budget.interrupted, budget.output_s_per_sample)

    def left(self) -> float:
        """Seconds left (inf: the build is not paced)."""
        now = time.perf_counter()
        if self.interrupted is not None and self.interrupted():
            self.end = min(self.end, now + INTERRUPT_GRACE_S)
        return self.end - now


@dataclass
class ProfilePacer:
    """The profile grid spacing for each next vehicle of ``total``: the finest while the
    profiles built so far say the rest fit in their share of ``clock``'s time."""

    clock: BuildClock
    total: int
    level: int = 0
    done: int = 0
    started: float = 0.0
    share: float = float("inf")

    def __post_init__(self) -> None:
        self.started = time.perf_counter()
        self.share = PROFILE_SHARE * self.clock.left()

    @property
    def ds(self) -> float:
        return PROFILE_DS_M[self.level]

    def built(self) -> None:
        """One more profile built: coarser from now on when the rest would not fit."""
        self.done += 1
        spent = time.perf_counter() - self.started
        left = self.clock.left()  # an interrupt shortens the share
        self.share = min(self.share, spent + PROFILE_SHARE * left)
        projected = spent / self.done * (self.total - self.done)
        if spent + projected > self.share and self.level + 1 < len(PROFILE_DS_M):
            self.level += 1
            self.done, self.started = 0, time.perf_counter()
            self.share -= spent


def affordable_steps(clock: BuildClock, steps: int, vehicles: int, probe: VelocityProfile) -> int:
    """Steps of the common time grid that sampling and checking ``vehicles`` can afford in the
    time ``clock`` has left: ``steps`` (those of ``dt``) when they fit, fewer (at least
    ``MIN_STEPS``) when not; ``probe`` is a profile whose sampling is timed."""
    left = clock.left()
    if not np.isfinite(left):
        return steps
    n = min(steps + 1, PROBE_SAMPLES)
    t0 = time.perf_counter()
    probe.sample(np.linspace(0.0, probe.duration if np.isfinite(probe.duration) else 1.0, n))
    per_sample = (time.perf_counter() - t0) / n
    needed = (CHECK_FACTOR * per_sample + clock.output_s_per_sample) * vehicles * (steps + 1)
    budget = FILL * (left - (time.perf_counter() - t0))
    if needed <= budget:
        return steps
    affordable = np.floor((steps + 1) * max(budget, 0.0) / needed)
    return int(min(steps, max(MIN_STEPS, affordable)))
