"""The search's shared context: the budget, the counters, the track cache and swarm runs."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.context import Budget, Counters, SearchContext

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


@pytest.fixture(scope="module")
def paper_ctx() -> SearchContext:
    return SearchContext.start(compile_problem(Scenario.from_file(SCENARIOS / "paper.yaml")), 0)


def test_budget_stops_at_the_deadline_or_when_interrupted() -> None:
    assert not Budget().should_stop() and not Budget().limited
    assert Budget(time.perf_counter() - 1.0).should_stop()
    later = Budget(time.perf_counter() + 60.0)
    assert later.limited and not later.should_stop()
    assert replace(later, interrupted=lambda: True).should_stop()


def test_counters_report_only_what_counted() -> None:
    c = Counters()
    assert c.info() == {}
    c.count("repaired", 0)
    c.count("swapped", 2)
    c.count("swapped", 1)
    c.evaluations += 5
    assert c.info() == {"repaired": 0, "swapped": 3}


def test_track_is_cached_per_encoding_and_vector(paper_ctx: SearchContext) -> None:
    ctx = replace(paper_ctx, counters=Counters())  # the same cache, fresh counters
    enc = ctx.problem.encodings[0]
    x = enc.initial()
    first = ctx.track(0, enc, x)
    assert ctx.track(0, enc, x.copy()) is first  # equal vector: a hit
    assert ctx.track(0, enc, x + 1e-3) is not first
    other = enc.with_timing(True, 2.0)  # another encoding object: a miss
    t = ctx.track(0, other, np.concatenate([x, [0.5, 0.5]]))
    assert t.delay[0] == 0.5 and t.scale[0] == 0.5
    # Finish = departure + duration / speed scale, from the same track.
    finish = ctx.finish(0, other, np.concatenate([x, [0.5, 0.5]]))
    assert finish == pytest.approx(0.5 + t.profile.duration[0] / 0.5)
    assert finish == pytest.approx(float(t.finish[0]))


def test_fleet_cost_takes_the_free_vehicles_rows(paper_ctx: SearchContext) -> None:
    encodings = paper_ctx.problem.encodings
    fc = paper_ctx.fleet_cost(encodings, [2, 0])
    assert [s.id for s in fc.specs] == ["v3", "v1"]
    assert fc.encodings == [encodings[2], encodings[0]]
    np.testing.assert_array_equal(fc.separation, [[0.0, 0.38], [0.38, 0.0]])
    assert fc.dim == encodings[2].dim + encodings[0].dim


def test_run_swarm_counts_evaluations_and_reports_progress(paper_ctx: SearchContext) -> None:
    calls: list[tuple[str, int, int, bool]] = []

    def progress(stage: str, k: int, total: int, best: float, feasible: bool) -> None:
        calls.append((stage, k, total, feasible))

    ctx = replace(paper_ctx, counters=Counters(), progress=progress)
    settings = replace(ctx.swarm, particles=6, iterations=3)
    fc = ctx.solo_cost(0, ctx.problem.encodings[0])
    run = ctx.run_swarm(fc, "alone v1", fc.initial()[None], settings)
    assert ctx.counters.evaluations == 6 * 4 == fc.evaluations
    assert [c[:3] for c in calls] == [("alone v1", k, 3) for k in (1, 2, 3)]
    assert run.feasible and run.cost == pytest.approx(float(fc(run.x[None])[0]))
