"""Benchmark: write the issue's 4-vehicle, 12 s plan as an HTML player and as a GIF.

The plan: ``fleetplan.model.generate.swap(4, radius_m=11.0)`` (4 vehicles on a circle of radius
11 m swap to the opposite point; ``fleetplan generate swap -n 4`` with the radius raised from
2 m) planned with seed 0: makespan about 12 s, verified before anything is drawn. Each format is
written ``--repeat`` times (default 3) with ``animate``'s defaults (20 fps, 100 dpi); prints the
median wall time and the file size and writes ``benchmarks/results/animation_<YYYY-MM-DD>.csv``.
The issue measured 43 s / 10.5 MB (HTML) and 53 s (GIF) before the player and blitting.
Single-threaded: BLAS and OpenMP are pinned to one thread before numpy is imported.

    .venv/bin/python benchmarks/bench_animation.py [--repeat N] [--fps F]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import csv
import datetime
import statistics
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import fleetplan
from fleetplan.model.generate import swap
from fleetplan.model.scenario import Scenario
from fleetplan.viz.animate import animate, frame_count

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
#: What the issue asks for: (seconds, bytes) at most, per format.
TARGETS = {".html": (2.0, 1_000_000), ".gif": (10.0, None)}


def issue_plan() -> tuple[Scenario, fleetplan.Plan]:
    scenario = Scenario.from_dict(swap(4, radius_m=11.0))
    plan = fleetplan.plan(scenario, seed=0)
    report = fleetplan.verify(scenario, plan)
    if not (plan.feasible and report.ok):
        raise SystemExit("the benchmark plan is not feasible and verified; nothing to time")
    return scenario, plan


def time_format(
    scenario: Scenario, plan: fleetplan.Plan, suffix: str, repeat: int, fps: float
) -> dict[str, object]:
    times, size = [], 0
    with tempfile.TemporaryDirectory() as work:
        for _ in range(repeat):
            start = time.perf_counter()
            out = animate(scenario, plan, Path(work, "plan" + suffix), fps=fps)
            times.append(time.perf_counter() - start)
            size = out.stat().st_size
    limit_s, limit_bytes = TARGETS[suffix]
    return {
        "format": suffix.lstrip("."),
        "vehicles": len(plan.vehicles),
        "makespan_s": round(plan.makespan, 3),
        "fps": fps,
        "frames": frame_count(plan, fps),
        "median_s": round(statistics.median(times), 3),
        "min_s": round(min(times), 3),
        "size_bytes": size,
        "target_s": limit_s,
        "target_bytes": limit_bytes if limit_bytes is not None else "",
        "meets_target": statistics.median(times) < limit_s
        and (limit_bytes is None or size < limit_bytes),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fps", type=float, default=20.0)
    args = parser.parse_args()
    scenario, plan = issue_plan()
    print(f"plan: {scenario.name}, {len(plan.vehicles)} vehicles, makespan {plan.makespan:.2f} s")
    animate(scenario, plan, Path(tempfile.gettempdir(), "warm-up.html"), fps=args.fps)
    rows = [time_format(scenario, plan, s, args.repeat, args.fps) for s in (".html", ".gif")]
    print(f"{'format':<7}{'frames':>7}{'median s':>10}{'min s':>8}{'size kB':>10}  target")
    for row in rows:
        target = f"< {row['target_s']:g} s" + (
            f", < {int(row['target_bytes']) // 1000} kB" if row["target_bytes"] else ""
        )
        verdict = "met" if row["meets_target"] else "MISSED"
        print(
            f"{row['format']:<7}{row['frames']:>7}{row['median_s']:>10.2f}{row['min_s']:>8.2f}"
            f"{int(row['size_bytes']) / 1000:>10.1f}  {target} ({verdict})"
        )
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"animation_{datetime.date.today().isoformat()}.csv"
    with open(out, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
