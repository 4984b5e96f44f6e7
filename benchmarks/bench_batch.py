"""Benchmark: batch throughput (tasks per minute) on 1 and 2 local Dask workers.

Runs ``fleetplan.batch.runner.run_batch`` over the first ``--limit`` instances of a folder (default: the
CL-CBS set map50by50/agents10/empty when it is present), each with ``--time-limit`` seconds,
once per worker count. The cluster is started before the clock starts, so the figure is the
throughput of the batch itself, not of process start-up. Prints, per worker count, tasks per
minute and the median plan time and makespan of the tasks (over all tasks and over the
successful ones).

    .venv/bin/python benchmarks/bench_batch.py [DIR] [--workers 1,2] [--limit N]
        [--time-limit S] [--seeds 0]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_DIR = Path("/work/shared/benchmarks/cl-cbs/map50by50/agents10/empty")


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2f}" if values else "-"


def bench(paths: list[Path], workers: int, seeds: tuple[int, ...], time_limit: float) -> None:
    import distributed

    from fleetplan.batch.runner import run_batch

    with (
        distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
        ) as cluster,
        tempfile.TemporaryDirectory() as tmp,
    ):
        started = time.perf_counter()
        rows = run_batch(
            paths,
            Path(tmp) / "bench.csv",
            seeds=seeds,
            scheduler=cluster.scheduler_address,
            time_limit=time_limit,
            progress=False,
        )
        wall = time.perf_counter() - started
    good = [r for r in rows if r["feasible"] and r["verified"]]
    plan_times = [r["plan_time_s"] for r in rows if r["plan_time_s"] is not None]
    makespans = [r["makespan"] for r in good if r["makespan"] is not None]
    failed = sum(1 for r in rows if r["error"])
    print(
        f"workers {workers}: {len(rows)} tasks in {wall:.1f} s = "
        f"{60.0 * len(rows) / wall:.1f} tasks/min; success {len(good)}/{len(rows)}, "
        f"errors {failed}; median plan time {_median(plan_times)} s, "
        f"median makespan (successful) {_median(makespans)} s"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", nargs="?", type=Path, default=DEFAULT_DIR)
    parser.add_argument("--workers", default="1,2", help="worker counts to compare (default 1,2)")
    parser.add_argument("--limit", type=int, default=4, help="instances to use (default 4)")
    parser.add_argument("--time-limit", type=float, default=10.0, help="per task, s (default 10)")
    parser.add_argument("--seeds", default="0", help="seeds, e.g. 0-1 (default 0)")
    args = parser.parse_args(argv)

    from fleetplan.batch.inputs import expand_paths, parse_seeds

    if not args.dir.is_dir():
        print(f"{args.dir}: not a folder (pass one with scenario files)", file=sys.stderr)
        return 2
    paths = expand_paths([args.dir])[: max(1, args.limit)]
    seeds = parse_seeds(args.seeds)
    counts = [int(w) for w in args.workers.split(",")]
    print(
        f"{len(paths)} instances from {args.dir} x {len(seeds)} seed(s), "
        f"time limit {args.time_limit:g} s per task"
    )
    for workers in counts:
        bench(paths, workers, seeds, args.time_limit)
    return 0


if __name__ == "__main__":  # the guard also keeps spawned worker processes from re-running it
    sys.exit(main())
