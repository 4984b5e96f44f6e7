"""``fleetplan batch`` (many scenarios x seeds x settings on Dask, into a CSV), ``fleetplan
bench-suite`` (a benchmark folder, summarised per set) and ``fleetplan summary`` (a batch CSV
per set, optionally plotted).

Exit codes: 0 success; 1 some batch task failed (its row says why); 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fleetplan.batch.inputs import BatchError, parse_seeds
from fleetplan.batch.runner import run_batch
from fleetplan.batch.store import read_rows
from fleetplan.batch.summary import save_summary_plot, summarise_rows, summary_table
from fleetplan.cli.errors import EXIT_INFEASIBLE, EXIT_OK, InputError
from fleetplan.cli.inputs import console

__all__ = ["cmd_batch", "cmd_bench_suite", "cmd_summary"]


def cmd_batch(args: argparse.Namespace) -> int:
    return _run_batch_command(args, args.paths, args.time_limit)


def cmd_bench_suite(args: argparse.Namespace) -> int:
    if not Path(args.dir).is_dir():
        raise InputError(f"{args.dir}: not a directory")
    return _run_batch_command(args, [args.dir], args.time_limit)


def _run_batch_command(args: argparse.Namespace, paths: list[str], time_limit: float | None) -> int:
    if args.results_dir is not None and Path(args.results_dir).is_file():
        raise InputError(f"--results-dir {args.results_dir}: is a file, expected a directory")
    workers = None if args.scheduler else args.workers
    try:
        seeds = parse_seeds(args.seeds)
        rows = run_batch(
            paths,
            args.out,
            seeds=seeds,
            settings=args.settings or ["default"],
            workers=workers,
            scheduler=args.scheduler,
            time_limit=time_limit,
            results_dir=args.results_dir,
            progress=not args.quiet and sys.stdout.isatty(),
            task_timeout=args.task_timeout,
        )
    except BatchError as exc:
        raise InputError(str(exc)) from None
    failed = sum(1 for r in rows if r["error"])
    if not args.quiet:
        out = console()
        out.print(summary_table(summarise_rows(rows), title=f"{args.out}: {len(rows)} tasks"))
        if failed:
            out.print(f"{failed} task(s) failed; see the error column of {args.out}")
    return EXIT_INFEASIBLE if failed else EXIT_OK


def cmd_summary(args: argparse.Namespace) -> int:
    try:
        rows = read_rows(args.csv)
        if args.plot:
            if Path(args.plot).is_dir():
                raise InputError(f"--plot {args.plot}: is a directory, expected a PNG file path")
            png = save_summary_plot(args.csv, args.plot)
    except BatchError as exc:
        raise InputError(str(exc)) from None
    if not args.quiet:
        out = console()
        out.print(summary_table(summarise_rows(rows), title=f"{args.csv}: {len(rows)} rows"))
        if args.plot:
            out.print(f"wrote {png}")
    return EXIT_OK
