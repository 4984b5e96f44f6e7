"""A search context set up as the planner sets it up: problem compiled, every vehicle alone,
timing on (shared by the search tests)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.solo import solo_optimum


@dataclass(frozen=True)
class Setup:
    """A scenario, its search context, every vehicle's path alone leaving at once (with
    timing) and its time alone (s)."""

    scenario: Scenario
    ctx: SearchContext
    start: Candidate
    solo_time: np.ndarray


def timed_setup(sc: Scenario, seed: int = 0) -> Setup:
    """The context and start of :func:`fleetplan.planner.plan` for ``sc`` (no time limit)."""
    ctx = SearchContext.start(compile_problem(sc), seed)
    solo = solo_optimum(ctx)
    start = solo.best.with_timing(float(max(np.max(solo.times), 1.0)))
    return Setup(sc, ctx, start, solo.times)
