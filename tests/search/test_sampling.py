"""Many profiles sampled at once are sampled exactly as one at a time, and the build after an
interrupt (the search's grid and timing, all vehicles in batches) is whole and judged right."""

from __future__ import annotations

import numpy as np
import pytest

import fleetplan
from fleetplan.model.generate import random_scene
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search import build
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import Budget, SearchContext
from fleetplan.search.sampling import BATCH_SAMPLES_MAX, sample_profiles

FIELDS = ("s", "points", "heading", "v", "a_t", "a_r")


@pytest.fixture(scope="module")
def scene() -> tuple[Scenario, SearchContext, Candidate]:
    sc = Scenario.from_dict(random_scene(12, seed=5))
    problem = compile_problem(sc)
    ctx = SearchContext.start(problem, 0)
    cand = Candidate.of(problem.encodings, [e.initial() for e in problem.encodings])
    return sc, ctx, cand


@pytest.mark.parametrize("timing", ["track", "fine"])
def test_batched_samples_equal_one_at_a_time(scene, timing: str) -> None:
    _, ctx, cand = scene
    if timing == "track":
        plans = build.track_plans(ctx, cand)
    else:
        plans = build.vehicle_plans(ctx, cand)
    rng = np.random.default_rng(1)
    delay, scale = rng.uniform(0.0, 2.0, len(plans)), rng.uniform(0.5, 1.0, len(plans))
    end = max(vp.finish for vp in plans) / 0.5 + 2.0
    t = np.linspace(-0.5, end, BATCH_SAMPLES_MAX)
    batched = sample_profiles([vp.profile for vp in plans], t, delay, scale)
    for vp, d, f, got in zip(plans, delay, scale, batched):
        want = vp.profile.sample(t, delay=d, scale=f)
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


def test_track_plans_time_as_the_search_grid_profile(scene) -> None:
    """The batched profiles time as :func:`search_grid_profile`, vehicle by vehicle."""
    _, ctx, cand = scene
    nodes = ctx.cost.nodes_per_piece
    for vp, enc, x, lim in zip(build.track_plans(ctx, cand), cand.encodings, cand.xs,
                               ctx.problem.limits):  # fmt: skip
        alone = build.vehicle_plan(enc, x, lim, nodes, "search", ds=build.GEOMETRY_DS_M)
        np.testing.assert_allclose(vp.profile.t, alone.profile.t, rtol=1e-12, atol=1e-12)
        assert vp.profile.geometry.s[-1] == vp.profile.grid.s[-1]  # matched to the timing


def test_an_interrupted_build_is_whole_capped_and_judged_right(scene, monkeypatch) -> None:
    sc, ctx, cand = scene
    monkeypatch.setattr(build, "TRACK_PLANS_MIN", 2)
    monkeypatch.setattr(build, "REPORTED_MAX", 1)
    stopped = SearchContext.start(ctx.problem, 0, Budget(interrupted=lambda: True))
    built = build.build_plan(stopped, cand, 0.01)
    p = built.plan
    assert [v.id for v in p.vehicles] == [v.id for v in sc.vehicles]
    assert built.paced is not None and built.paced["dt_s"] == p.dt
    report = fleetplan.verify(sc, p)
    assert report.ok == p.feasible, report.summary()
    separation = [v for v in p.violations if v.kind == "separation"]
    assert len(separation) <= 1
    if built.timing == "search":  # the quick build kept: it lists the worst miss only
        assert not p.feasible
        dropped = built.paced.get("violations_dropped", 0.0)
        assert dropped >= 0 and (separation or not dropped)
