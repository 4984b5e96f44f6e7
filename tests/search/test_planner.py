"""The planner on the paper's scenario: targets, determinism, the paper's cost, time limits,
batched swarm evaluation, and the result file.

Every plan made here goes through the independent verifier (:func:`fleetplan.verification.judge.verify`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pytest

from fleetplan.model.result import SAMPLE_FIELDS, load_result
from fleetplan.model.scenario import Scenario
from fleetplan.planner import BUILD_RESERVE_MAX, BUILD_SECONDS_PER_SAMPLE, compile_problem, plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import CostSettings, FleetCost
from fleetplan.verification.judge import verify

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"

#: The best single cubic for vehicle 1 alone takes 2.25 s (a lower bound of the makespan).
V1_ALONE_S = 2.25
#: Target makespan of the paper scenario with the default (makespan) cost.
MAKESPAN_TARGET_S = 2.35


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return Scenario.from_file(SCENARIOS / "paper.yaml")


@pytest.fixture(scope="module")
def paper_plans(paper: Scenario) -> dict[int, object]:
    """Default-cost plans of the paper scenario for seeds 0-4 (made once for the module)."""
    return {seed: plan(paper, seed=seed) for seed in range(5)}


def assert_verified(sc: Scenario, p) -> None:
    report = verify(sc, p)
    assert p.feasible, [v.message for v in p.violations]
    assert report.ok, report.summary()


# -- the paper's scenario, default cost ------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
def test_paper_scenario_meets_targets(paper: Scenario, paper_plans, seed: int) -> None:
    p = paper_plans[seed]
    assert_verified(paper, p)
    assert p.makespan <= MAKESPAN_TARGET_S
    assert p.makespan >= V1_ALONE_S * 0.999
    # The closest approach of any pair, from the samples themselves.
    pos = np.stack([v.samples.positions for v in p.vehicles])  # (V, K, 2)
    closest = min(
        float(np.linalg.norm(pos[i] - pos[j], axis=-1).min())
        for i in range(len(pos))
        for j in range(i + 1, len(pos))
    )
    assert closest >= 0.38
    assert p.min_separation == pytest.approx(closest, abs=1e-9)
    # The makespan is the latest finish, and no finish beats the vehicle's own time alone.
    assert p.makespan == pytest.approx(max(v.finish_time for v in p.vehicles), rel=1e-12)
    bounds = p.planner["lower_bounds"]
    assert p.planner["lower_bound"] == pytest.approx(max(bounds.values()))
    assert bounds["v1"] >= V1_ALONE_S * 0.999
    assert p.planner["makespan_ratio"] == pytest.approx(p.makespan / p.planner["lower_bound"])
    assert p.planner["method"] == "joint"
    assert p.planner["evaluations"] > 0


# -- seeded determinism -----------------------------------------------------------------------------
def test_same_seed_gives_identical_plan(paper: Scenario, paper_plans) -> None:
    again = plan(paper, seed=3)
    first = paper_plans[3]
    assert_verified(paper, again)
    assert again.makespan == first.makespan
    for a, b in zip(first.vehicles, again.vehicles):
        for name in SAMPLE_FIELDS:
            assert np.array_equal(getattr(a.samples, name), getattr(b.samples, name)), name
        assert np.array_equal(a.segments, b.segments)


def test_seed_argument_equals_scenario_seed() -> None:
    """``plan(sc, seed=0)`` is the plan of the same scenario with ``planner.seed: 0``.

    On the round obstacle with a small swarm the result depends on the seed (checked), so the
    equality below is not a coincidence of a seed-independent search.
    """
    sc = Scenario.from_file(SCENARIOS / "round-obstacle.yaml").with_planner(
        particles=12, iterations=10
    )
    by_argument = plan(sc.with_planner(seed=7), seed=0)
    by_scenario = plan(sc.with_planner(seed=0))
    other_seed = plan(sc.with_planner(seed=1))
    for p in (by_argument, by_scenario, other_seed):
        assert_verified(sc, p)
    assert by_argument.planner["seed"] == by_scenario.planner["seed"] == 0
    assert by_argument.makespan == by_scenario.makespan
    for a, b in zip(by_argument.vehicles, by_scenario.vehicles):
        assert np.array_equal(a.samples.positions, b.samples.positions)
    assert not np.array_equal(by_argument.vehicles[0].segments, other_seed.vehicles[0].segments)


# -- the paper's own cost (eq. 1) -----------------------------------------------------------------
def test_paper_cost_plans_and_is_no_faster(paper: Scenario, paper_plans) -> None:
    sc = paper.with_planner(cost="paper")
    p = plan(sc, seed=0)
    assert p.planner["cost"] == "paper"
    report = verify(sc, p)
    if p.feasible:
        assert report.ok, report.summary()
    else:
        assert p.violations, "an infeasible plan must say why"
    # The makespan cost minimises the makespan; eq. (1) trades time for distance, so it is never
    # faster (up to float noise of the fine re-profile).
    assert p.makespan >= paper_plans[0].makespan - 1e-9
    assert p.makespan >= V1_ALONE_S * 0.999


# -- time limit -----------------------------------------------------------------------------------
def test_tiny_time_limit_returns_a_plan_quickly(paper: Scenario) -> None:
    sc = paper.with_planner(iterations=100_000)
    t0 = time.perf_counter()
    p = plan(sc, seed=0, time_limit=0.05)
    wall = time.perf_counter() - t0
    assert p.planner["stopped_early"] is True
    assert wall < 5.0, f"a 0.05 s limit took {wall:.2f} s"
    assert p.planner["wall_time_s"] <= wall
    assert len(p.vehicles) == 3
    report = verify(sc, p)
    if p.feasible:
        assert report.ok, report.summary()
    else:
        assert p.violations


def test_time_limit_leaves_time_to_build_the_final_plan(paper: Scenario) -> None:
    """With a time limit the search ends early by the build reserve (BUILD_SECONDS_PER_SAMPLE
    per vehicle and result sample, for twice the longest time alone; at most a fifth of the
    limit), so that the final plan is built and checked within the limit."""
    sc = paper.with_planner(iterations=100_000)
    limit, dt = 1.5, 0.001
    p = plan(sc, seed=0, time_limit=limit, dt=dt)
    longest = max(p.planner["lower_bounds"].values())
    expected = min(BUILD_SECONDS_PER_SAMPLE * 3 * 2.0 * longest / dt, BUILD_RESERVE_MAX * limit)
    assert p.planner["build_reserve_s"] == pytest.approx(expected)
    assert 0.0 < p.planner["build_reserve_s"] < BUILD_RESERVE_MAX * limit
    assert p.planner["stopped_early"] is True
    assert p.planner["wall_time_s"] < limit + 1.0
    assert p.feasible
    report = verify(sc, p)
    assert report.ok, report.summary()
    assert "build_reserve_s" not in plan(paper, seed=0).planner


# -- vectorised swarm evaluation -------------------------------------------------------------------
def joint_cost(sc: Scenario, timing: bool = True) -> FleetCost:
    """The joint search's FleetCost, built as :func:`fleetplan.planner.plan` builds it (with the
    scenario's own time step, not the widened search step)."""
    cfg = sc.planner
    problem = compile_problem(sc)
    start = Candidate.of(problem.encodings, [e.initial() for e in problem.encodings])
    if timing:
        start = start.with_timing(2.5)
    settings = CostSettings(
        kind=cfg.cost,
        nodes_per_piece=cfg.nodes_per_piece,
        dt_check=cfg.dt_check,
        k_t=cfg.k_t,
        k_nd_restricted=cfg.k_nd_restricted,
        k_nd_safe=cfg.k_nd_safe,
    )
    ctx = SearchContext(problem, settings, np.random.default_rng(0))
    return ctx.fleet_cost(start.encodings, range(problem.size))


@pytest.mark.parametrize("cost", ["makespan", "paper"])
@pytest.mark.parametrize("name", ["paper.yaml", "mixed-yard.yaml"])
def test_batch_cost_equals_row_by_row(name: str, cost: str) -> None:
    sc = Scenario.from_file(SCENARIOS / name).with_planner(cost=cost)
    fc = joint_cost(sc)
    rng = np.random.default_rng(42)
    batch = rng.uniform(fc.lower, fc.upper, size=(30, fc.dim))
    batch[0] = np.clip(fc.initial(), fc.lower, fc.upper)
    together = fc(batch)
    assert together.shape == (30,)
    one_by_one = np.array([fc(row[None])[0] for row in batch])
    assert np.allclose(together, one_by_one, rtol=1e-9, atol=1e-9)
    assert np.unique(together).size == together.size
    if name == "paper.yaml":
        # Both feasible and infeasible rows occur, so both branches of the cost were compared.
        assert np.any(together < 1e3) and np.any(together >= 1e3)


# -- result file ----------------------------------------------------------------------------------
def test_result_json_round_trip_and_time_grid(paper: Scenario, paper_plans, tmp_path: Path) -> None:
    p = paper_plans[0]
    path = p.to_json(tmp_path / "result.json")
    back = load_result(path)
    for f in dataclasses.fields(p):
        if f.name in ("vehicles", "violations", "planner"):
            continue
        assert getattr(back, f.name) == getattr(p, f.name), f.name
    assert back.planner == p.planner
    assert back.violations == p.violations
    assert len(back.vehicles) == len(p.vehicles)
    for a, b in zip(p.vehicles, back.vehicles):
        assert (a.id, a.finish_time, a.directions, a.departure, a.speed_scale, a.path_length) == (
            b.id,
            b.finish_time,
            b.directions,
            b.departure,
            b.speed_scale,
            b.path_length,
        )
        assert np.array_equal(a.segments, b.segments)
        for name in SAMPLE_FIELDS:
            assert np.array_equal(getattr(a.samples, name), getattr(b.samples, name)), name
    report = verify(paper, back)
    assert report.ok, report.summary()

    # One time grid for everybody, uniform from 0 to the makespan, at most 0.01 s apart.
    t = p.vehicles[0].samples.t
    for v in p.vehicles:
        assert np.array_equal(v.samples.t, t)
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(p.makespan, rel=1e-12, abs=1e-12)
    steps = np.diff(t)
    assert np.all(steps > 0)
    assert np.allclose(steps, p.dt, rtol=1e-9, atol=0.0)
    assert p.dt <= 0.01 + 1e-15
    assert math.ceil(p.makespan / 0.01 - 1e-9) == steps.size
