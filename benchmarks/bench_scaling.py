"""Benchmark: how planning scales with the fleet size on random scenes.

For every size N (default 5, 10, 20, 50, 100) and seed s (default 0 .. 9) plans
``generate("random", N, seed=s)`` with the scenario's own planner settings (method auto, so
prioritised planning beyond three vehicles) and a per-plan time limit, verifies every plan
independently, and reports per size: the success rate (feasible and verified), the median plan
time and the median makespan ratio (makespan / largest time alone) of the successful plans.

Writes one row per plan to ``benchmarks/results/scaling_YYYY-MM-DD.csv`` (today's date) and a
log-log figure of plan time against N with a reference slope-2 (quadratic) line to
``docs/scaling.png``. Single-threaded: BLAS and OpenMP are pinned to one thread before numpy is
imported.

    .venv/bin/python benchmarks/bench_scaling.py [--seeds K] [--sizes 5 10 20] [--time-limit S]
        [--seeds-for 100:3] [--limit-for 100:300]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import csv
import math
import statistics
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: Result files are named by what they measure and the day they were measured.
CSV_PATH = ROOT / "benchmarks" / "results" / f"scaling_{date.today():%Y-%m-%d}.csv"
PLOT_PATH = ROOT / "docs" / "scaling.png"
FIELDS = (
    "n_vehicles",
    "seed",
    "feasible",
    "verified",
    "plan_time_s",
    "verify_time_s",
    "makespan_s",
    "lower_bound_s",
    "makespan_ratio",
    "evaluations",
    "stopped_early",
    "method",
)


def run_one(n: int, seed: int, time_limit: float) -> dict:
    """Plan and verify one random scene; returns one CSV row."""
    from fleetplan.model.generate import generate
    from fleetplan.model.scenario import Scenario
    from fleetplan.planner import plan
    from fleetplan.verification.judge import verify

    sc = Scenario.from_dict(generate("random", n, seed=seed))
    t0 = time.perf_counter()
    result = plan(sc, time_limit=time_limit)
    plan_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    report = verify(sc, result)
    verify_s = time.perf_counter() - t0
    info = result.planner
    return {
        "n_vehicles": n,
        "seed": seed,
        "feasible": bool(result.feasible),
        "verified": bool(result.feasible and report.ok),
        "plan_time_s": plan_s,
        "verify_time_s": verify_s,
        "makespan_s": float(result.makespan),
        "lower_bound_s": float(info.get("lower_bound", math.nan)),
        "makespan_ratio": float(info.get("makespan_ratio", math.nan)),
        "evaluations": int(info.get("evaluations", 0)),
        "stopped_early": bool(info.get("stopped_early", False)),
        "method": str(info.get("method", "")),
    }


def summarise(rows: list[dict]) -> list[dict]:
    """Per size: runs, success rate, median plan time (all runs), median ratio (successful)."""
    out = []
    for n in sorted({r["n_vehicles"] for r in rows}):
        runs = [r for r in rows if r["n_vehicles"] == n]
        ok = [r for r in runs if r["verified"]]
        out.append(
            {
                "n": n,
                "runs": len(runs),
                "success": len(ok) / len(runs),
                "plan_s": statistics.median(r["plan_time_s"] for r in runs),
                "max_plan_s": max(r["plan_time_s"] for r in runs),
                "ratio": statistics.median(r["makespan_ratio"] for r in ok) if ok else math.nan,
                "stopped": sum(r["stopped_early"] for r in runs),
            }
        )
    return out


def fitted_slope(summary: list[dict]) -> float:
    """Least-squares slope of log(median plan time) against log(N)."""
    if len(summary) < 2:
        return math.nan
    x = np.log([s["n"] for s in summary])
    y = np.log([s["plan_s"] for s in summary])
    return float(np.polyfit(x, y, 1)[0])


def write_csv(rows: list[dict], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def plot(rows: list[dict], summary: list[dict], path: Path, ax=None):
    """Log-log plan time against N: every run, the medians, and a slope-2 reference line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=120)
    ok = [r for r in rows if r["verified"]]
    bad = [r for r in rows if not r["verified"]]
    ax.scatter(
        [r["n_vehicles"] for r in ok],
        [r["plan_time_s"] for r in ok],
        s=14,
        alpha=0.5,
        color="tab:blue",
        label="plan (verified)",
    )
    if bad:
        ax.scatter(
            [r["n_vehicles"] for r in bad],
            [r["plan_time_s"] for r in bad],
            s=22,
            marker="x",
            color="tab:red",
            label="plan (not verified)",
        )
    ns = np.array([s["n"] for s in summary], dtype=float)
    med = np.array([s["plan_s"] for s in summary])
    ax.plot(ns, med, "o-", color="tab:blue", label=f"median (slope {fitted_slope(summary):.2f})")
    ref = med[0] * (ns / ns[0]) ** 2
    ax.plot(ns, ref, "--", color="0.4", label="reference: slope 2 (quadratic)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("vehicles N")
    ax.set_ylabel("plan time (s, one thread)")
    ax.set_title("fleetplan: random scenes, plan time against fleet size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if own:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return ax


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line; ``seeds_for`` and ``limit_for`` become dicts by fleet size."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seeds", type=int, default=10, help="seeds 0 .. K-1 per size (default 10)"
    )
    parser.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=[5, 10, 20, 50, 100],
        help="fleet sizes (default 5 10 20 50 100)",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        default=120.0,
        help="wall-clock limit per plan in s (default 120)",
    )
    parser.add_argument(
        "--csv", type=Path, default=CSV_PATH, help=f"default {CSV_PATH.relative_to(ROOT)}"
    )
    parser.add_argument(
        "--plot", type=Path, default=PLOT_PATH, help=f"default {PLOT_PATH.relative_to(ROOT)}"
    )
    parser.add_argument(
        "--seeds-for",
        action="append",
        default=[],
        metavar="N:K",
        help="seeds 0 .. K-1 for size N instead (e.g. 100:3); repeatable",
    )
    parser.add_argument(
        "--limit-for",
        action="append",
        default=[],
        metavar="N:S",
        help="time limit S for size N instead (e.g. 100:300); repeatable",
    )
    args = parser.parse_args(argv)
    if args.seeds < 1 or any(n < 1 for n in args.sizes) or not args.time_limit > 0:
        parser.error("--seeds and --sizes must be >= 1, --time-limit > 0")
    try:
        seeds_for = {int(a): int(b) for a, b in (x.split(":") for x in args.seeds_for)}
        limit_for = {int(a): float(b) for a, b in (x.split(":") for x in args.limit_for)}
    except ValueError:
        parser.error("--seeds-for and --limit-for take N:K")
    args.seeds_for, args.limit_for = seeds_for, limit_for
    return args


def print_summary(summary: list[dict]) -> None:
    """Per size: runs, success rate, median and slowest plan time, median makespan ratio."""
    print()
    print(
        f"{'N':>5} {'runs':>5} {'success':>8} {'median plan s':>14} {'max plan s':>11} "
        f"{'median ratio':>13} {'hit limit':>9}"
    )
    for s in summary:
        print(
            f"{s['n']:>5} {s['runs']:>5} {s['success']:>8.0%} {s['plan_s']:>14.2f} "
            f"{s['max_plan_s']:>11.2f} {s['ratio']:>13.3f} {s['stopped']:>9}"
        )
    print(f"\nlog-log slope of median plan time against N: {fitted_slope(summary):.2f}")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    seeds_for, limit_for = args.seeds_for, args.limit_for
    print(
        f"random scenes, sizes {args.sizes}, seeds 0..{args.seeds - 1}, "
        f"time limit {args.time_limit:g} s per plan, threads: 1"
    )
    rows = []
    for n in args.sizes:
        for seed in range(seeds_for.get(n, args.seeds)):
            r = run_one(n, seed, limit_for.get(n, args.time_limit))
            rows.append(r)
            print(
                f"  N={n:<4} seed={seed:<3} plan {r['plan_time_s']:8.2f} s  "
                f"verified {r['verified']!s:5}  ratio {r['makespan_ratio']:.3f}"
                f"{'  (stopped at the time limit)' if r['stopped_early'] else ''}",
                flush=True,
            )
        write_csv(rows, args.csv)  # after every size: a long run leaves partial results

    summary = summarise(rows)
    print_summary(summary)
    write_csv(rows, args.csv)
    plot(rows, summary, args.plot)
    print(f"wrote {args.csv} and {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
