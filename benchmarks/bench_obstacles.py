"""Benchmark: planning among static obstacles (the example scenes with circles and polygons).

For round-obstacle, shelf-aisle and mixed-yard (``examples/scenarios``) and seeds 0 .. K-1
(default 5), plans with the scene's own settings, verifies every plan independently, and prints
per scene the success rate (feasible and verified), the median plan time, the median number of
cost evaluations (particles evaluated) and the median evaluations per second of the whole plan.
Single-threaded: BLAS and OpenMP are pinned to one thread before numpy is imported.

    .venv/bin/python benchmarks/bench_obstacles.py [--seeds K] [--scenes NAME ...]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "examples" / "scenarios"
SCENES = ("round-obstacle", "shelf-aisle", "mixed-yard")


def run_scene(name: str, seeds: list[int]) -> list[dict]:
    from fleetplan.model.scenario import Scenario
    from fleetplan.planner import plan
    from fleetplan.verification.judge import verify

    sc = Scenario.from_file(SCENARIOS / f"{name}.yaml")
    runs = []
    for seed in seeds:
        t0 = time.perf_counter()
        result = plan(sc, seed=seed)
        wall = time.perf_counter() - t0
        report = verify(sc, result)
        evaluations = int(result.planner.get("evaluations", 0))
        runs.append(
            {
                "seed": seed,
                "wall": wall,
                "evaluations": evaluations,
                "eval_per_s": evaluations / wall,
                "makespan": result.makespan,
                "ratio": result.planner.get("makespan_ratio", float("nan")),
                "verified": bool(result.feasible and report.ok),
                "method": result.planner.get("method", ""),
            }
        )
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0 .. K-1 (default 5)")
    parser.add_argument("--scenes", nargs="+", default=list(SCENES), choices=SCENES)
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")

    print(f"obstacle scenes, seeds 0..{args.seeds - 1}, threads: 1")
    header = (
        f"{'scene':<16} {'method':<11} {'success':>8} {'median plan s':>14} {'median evals':>13} "
        f"{'evals/s':>9} {'median makespan s':>18} {'median ratio':>13}"
    )
    lines = []
    for name in args.scenes:
        runs = run_scene(name, list(range(args.seeds)))
        for r in runs:
            print(
                f"  {name:<16} seed {r['seed']}: plan {r['wall']:6.2f} s, {r['evaluations']} evals, "
                f"makespan {r['makespan']:.3f} s, verified {r['verified']}",
                flush=True,
            )
        lines.append(
            f"{name:<16} {runs[0]['method']:<11} "
            f"{sum(r['verified'] for r in runs) / len(runs):>8.0%} "
            f"{statistics.median(r['wall'] for r in runs):>14.2f} "
            f"{statistics.median(r['evaluations'] for r in runs):>13.0f} "
            f"{statistics.median(r['eval_per_s'] for r in runs):>9.0f} "
            f"{statistics.median(r['makespan'] for r in runs):>18.3f} "
            f"{statistics.median(r['ratio'] for r in runs):>13.3f}"
        )
    print()
    print(header)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
