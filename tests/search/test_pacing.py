"""A build short of time: it ends by its clock, giving up fine grids first, and the plan it
gives up to is still whole and judged by the independent verifier."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

import fleetplan
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.model.scenario import Scenario
from fleetplan.motion.profile import time_optimal_profile
from fleetplan.planner import compile_problem
from fleetplan.search.build import build_plan, vehicle_plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import Budget, SearchContext
from fleetplan.search.pacing import (
    INTERRUPT_GRACE_S,
    MIN_STEPS,
    PROFILE_DS_M,
    BuildClock,
    ProfilePacer,
    affordable_steps,
)

LANES = {
    "name": "lanes",
    "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
    "vehicles": [
        {"id": f"v{k}", "start": [0.0, 3.0 * k, 0.0], "goal": [40.0, 3.0 * k, 0.0]}
        for k in range(4)
    ],
}


def straight(problem) -> Candidate:
    encodings = [VehicleEncoding.direct(e.start, e.goal) for e in problem.encodings]
    return Candidate.of(encodings, [e.initial() for e in encodings])


def test_an_unpaced_clock_never_runs_out() -> None:
    clock = BuildClock()
    assert clock.left() == np.inf
    assert BuildClock(interrupted=lambda: False).left() == np.inf


def test_an_interrupt_leaves_the_grace_period() -> None:
    clock = BuildClock(interrupted=lambda: True)
    left = clock.left()
    assert 0.0 < left <= INTERRUPT_GRACE_S + 1e-9  # end - now, rounded
    time.sleep(0.05)
    assert clock.left() <= left - 0.04  # counted from the first time it was seen


def test_affordable_steps() -> None:
    sc = Scenario.from_dict(LANES)
    problem = compile_problem(sc)
    path_plan = vehicle_plan(straight(problem).encodings[0], straight(problem).xs[0],
                             problem.limits[0], 48)  # fmt: skip
    steps = 2200
    assert affordable_steps(BuildClock(), steps, 4, path_plan.profile) == steps
    spent = BuildClock(end=time.perf_counter())  # no time left at all
    assert affordable_steps(spent, steps, 4, path_plan.profile) == MIN_STEPS
    assert affordable_steps(spent, 20, 4, path_plan.profile) == 20  # never finer than dt
    ample = BuildClock(end=time.perf_counter() + 60.0)
    assert affordable_steps(ample, steps, 4, path_plan.profile) == steps


def test_a_pacer_out_of_time_coarsens_after_one_profile() -> None:
    pacer = ProfilePacer(BuildClock(end=time.perf_counter()), total=10)
    assert pacer.ds == PROFILE_DS_M[0]
    pacer.built()
    assert pacer.ds > PROFILE_DS_M[0]
    unpaced = ProfilePacer(BuildClock(), total=10)
    for _ in range(10):
        unpaced.built()
    assert unpaced.ds == PROFILE_DS_M[0]


@pytest.mark.parametrize("ds", PROFILE_DS_M)
def test_coarse_profiles_reach_the_goal_at_rest(ds: float) -> None:
    """A coarser profile grid still drives the path from rest to rest within the limits (a
    straight 40 m at 2 m/s and 2 m/s^2: 1 s up, 19 s cruising, 1 s down)."""
    sc = Scenario.from_dict(LANES)
    problem = compile_problem(sc)
    cand = straight(problem)
    vp = vehicle_plan(cand.encodings[0], cand.xs[0], problem.limits[0], 48, ds=ds)
    assert vp.finish == pytest.approx(21.0, rel=2e-3)
    assert vp.profile.length == pytest.approx(40.0, rel=1e-6)
    fine = time_optimal_profile(vp.path, problem.limits[0])
    assert vp.profile.duration >= fine.duration * (1 - 1e-3)


def test_a_build_out_of_time_is_coarse_whole_and_verified() -> None:
    sc = Scenario.from_dict(LANES)
    problem = compile_problem(sc)
    now = time.perf_counter()
    ctx = SearchContext.start(problem, 0, Budget(deadline=now, end=now))
    started = time.perf_counter()
    built = build_plan(ctx, straight(problem), 0.01)
    assert time.perf_counter() - started < 5.0  # a small fleet; loose for a loaded machine
    p = built.plan
    assert built.paced is not None and built.paced["dt_s"] == p.dt
    assert p.dt > 0.01 and p.vehicles[0].samples.t.size == MIN_STEPS + 1
    assert [v.id for v in p.vehicles] == ["v0", "v1", "v2", "v3"]
    assert p.feasible and fleetplan.verify(sc, p).ok
    # The same candidate with time: the dt asked for, nothing given up.
    full = build_plan(replace(ctx, budget=Budget()), straight(problem), 0.01)
    assert full.paced is None and full.plan.dt <= 0.01
    assert full.plan.makespan == pytest.approx(p.makespan, rel=2e-3)


def test_the_callers_cost_per_sample_is_counted() -> None:
    """1 ms per vehicle and sample after the build, 2 s left: 4 vehicles can have at most
    about 2 / (4 x 1e-3) = 500 samples, fewer with the build's own cost."""
    sc = Scenario.from_dict(LANES)
    problem = compile_problem(sc)
    cand = straight(problem)
    profile = vehicle_plan(cand.encodings[0], cand.xs[0], problem.limits[0], 48).profile
    clock = BuildClock(end=time.perf_counter() + 2.0, output_s_per_sample=1e-3)
    steps = affordable_steps(clock, 2100, 4, profile)
    assert MIN_STEPS <= steps < 500
    assert affordable_steps(replace(clock, output_s_per_sample=0.0), 2100, 4, profile) == 2100


def test_plan_refuses_a_negative_output_cost() -> None:
    with pytest.raises(ValueError, match="output_s_per_sample"):
        fleetplan.plan(Scenario.from_dict(LANES), output_s_per_sample=-1.0)
