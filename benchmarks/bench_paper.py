"""Benchmark: plan the paper's three-vehicle scenario (Pamosoaji & Hong 2011, Section IV).

Prints the median wall time of a whole ``fleetplan.planner.plan`` over seeds 0-4 (each run
``--repeat`` times), the median time of one swarm evaluation (the joint search's FleetCost on a
(particles, dim) batch) and swarm evaluations per second. Single-threaded: BLAS and OpenMP are
pinned to one thread before numpy is imported, so figures compare across machines.

    .venv/bin/python benchmarks/bench_paper.py [--repeat N] [--scenario FILE]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem, plan
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import FleetCost

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIO = ROOT / "examples" / "scenarios" / "paper.yaml"

#: The paper's scenario, used when examples/scenarios/paper.yaml is not there.
PAPER = {
    "name": "paper-three-vehicles",
    "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
    "min_separation": 0.38,
    "vehicles": [
        {"id": "v1", "start": [0.5, 0.0, 0.0], "goal": [2.0, 2.0, 0.0]},
        {"id": "v2", "start": [1.2, 1.5, math.pi / 2], "goal": [2.0, 0.5, math.pi]},
        {"id": "v3", "start": [1.5, 2.0, math.pi / 2], "goal": [0.7, 1.5, math.pi]},
    ],
    "planner": {"seed": 0, "particles": 30, "iterations": 50},
}


def load(path: Path | None) -> tuple[Scenario, str]:
    if path is not None:
        return Scenario.from_file(path), str(path)
    if DEFAULT_SCENARIO.exists():
        return Scenario.from_file(DEFAULT_SCENARIO), str(DEFAULT_SCENARIO.relative_to(ROOT))
    return Scenario.from_dict(PAPER), "built-in dict (paper.yaml not found)"


def joint_fleet_cost(scenario: Scenario) -> FleetCost:
    """The FleetCost of the joint search, built as ``planner.plan`` builds it."""
    problem = compile_problem(scenario)
    ctx = SearchContext.start(problem, scenario.planner.seed)
    encodings = problem.encodings
    if problem.timing:  # plan() then searches delays and speed scales too
        encodings = tuple(e.with_timing(True, 1.0) for e in encodings)
    return ctx.fleet_cost(encodings, range(problem.size))


def time_plans(scenario: Scenario, seeds: list[int], repeat: int) -> list[dict]:
    runs = []
    for seed in seeds:
        for _ in range(repeat):
            t0 = time.perf_counter()
            result = plan(scenario, seed=seed)
            wall = time.perf_counter() - t0
            runs.append(
                {
                    "seed": seed,
                    "wall": wall,
                    "makespan": result.makespan,
                    "feasible": result.feasible,
                    "min_separation": result.min_separation,
                    "evaluations": result.planner.get("evaluations", 0),
                }
            )
    return runs


def time_evaluations(scenario: Scenario, repeat: int) -> tuple[float, int, int]:
    fc = joint_fleet_cost(scenario)
    particles = scenario.planner.particles
    rng = np.random.default_rng(0)
    batches = [fc.lower + rng.random((particles, fc.dim)) * (fc.upper - fc.lower) for _ in range(5)]
    fc(batches[0])  # warm-up
    times = []
    for _ in range(max(20, 10 * repeat)):
        for x in batches:
            t0 = time.perf_counter()
            fc(x)
            times.append(time.perf_counter() - t0)
    return statistics.median(times), particles, fc.dim


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs per seed (default 1)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 (default 5)")
    parser.add_argument("--scenario", type=Path, default=None, help="scenario file")
    args = parser.parse_args(argv)
    if args.repeat < 1 or args.seeds < 1:
        parser.error("--repeat and --seeds must be >= 1")

    scenario, source = load(args.scenario)
    cfg = scenario.planner
    print(f"scenario: {scenario.name} ({source})")
    print(
        f"vehicles: {len(scenario.vehicles)}, particles: {cfg.particles}, "
        f"iterations: {cfg.iterations}, threads: 1"
    )

    runs = time_plans(scenario, list(range(args.seeds)), args.repeat)
    print()
    print(
        f"{'seed':>4} {'wall s':>8} {'makespan s':>11} {'feasible':>8} {'min sep m':>10} {'evals':>7}"
    )
    for r in runs:
        print(
            f"{r['seed']:>4} {r['wall']:>8.3f} {r['makespan']:>11.3f} {r['feasible']!s:>8} "
            f"{r['min_separation']:>10.3f} {r['evaluations']:>7}"
        )

    eval_s, particles, dim = time_evaluations(scenario, args.repeat)
    print()
    plan_s = statistics.median(r["wall"] for r in runs)
    print(f"{'plan, median wall time:':<42}{plan_s:10.3f} s  ({len(runs)} runs)")
    print(f"{f'swarm evaluation ({particles} x {dim}), median:':<42}{eval_s * 1e3:10.3f} ms")
    print(
        f"{'swarm evaluations per second:':<42}{1.0 / eval_s:10.1f}    "
        f"({particles / eval_s:.0f} particles/s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
