"""``fleetplan batch`` (many scenarios x seeds x settings on Dask, into a CSV or an SQLite
database), ``fleetplan bench-suite`` (a benchmark folder, summarised per set) and ``fleetplan
summary`` (a batch output per set, optionally plotted; ``--json``: one JSON document).

The output's kind follows its suffix (``.sqlite``, ``.sqlite3``, ``.db``: SQLite; anything else:
CSV), and rows record each instance relative to the folder holding every path given on the
command line (:func:`batch_root`), so the output travels with the instances. Two batches on one
output cannot interleave: the second is refused, naming the process that holds the lock.

Exit codes: 0 success; 1 some batch task failed (its row says why); 2 bad input (including an
output locked by another batch).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fleetplan.batch.inputs import BatchError, parse_seeds
from fleetplan.batch.runner import run_batch
from fleetplan.batch.store import read_rows
from fleetplan.batch.summary import save_summary_plot, summarise_rows, summary_table
from fleetplan.cli.errors import EXIT_INFEASIBLE, EXIT_OK, InputError
from fleetplan.cli.inputs import console
from fleetplan.cli.parser import clcbs_kwargs
from fleetplan.cli.verify import print_json

__all__ = ["batch_root", "cmd_batch", "cmd_bench_suite", "cmd_summary", "summary_document"]


def cmd_batch(args: argparse.Namespace) -> int:
    return _run_batch_command(args, args.paths, args.time_limit)


def cmd_bench_suite(args: argparse.Namespace) -> int:
    if not Path(args.dir).is_dir():
        raise InputError(f"{args.dir}: not a directory")
    return _run_batch_command(args, [args.dir], args.time_limit)


def batch_root(paths: Sequence[str]) -> Path:
    """The folder the rows record instances relative to: the deepest folder holding every path
    given (a folder itself, a file's parent), e.g. ``benchmarks/clcbs`` for ``bench-suite
    benchmarks/clcbs`` or ``examples`` for ``batch examples/a.yaml examples/sub``."""
    folders = [p if p.is_dir() else p.parent for p in (Path(x).resolve() for x in paths)]
    if not folders:
        raise InputError("batch: no scenario or folder given")
    return Path(os.path.commonpath([str(f) for f in folders]))


def _run_batch_command(args: argparse.Namespace, paths: list[str], time_limit: float | None) -> int:
    if args.results_dir is not None and Path(args.results_dir).is_file():
        raise InputError(f"--results-dir {args.results_dir}: is a file, expected a directory")
    workers = None if args.scheduler else args.workers
    # Only when given: the rows of a batch without CL-CBS options keep their setting names.
    conversion = {"clcbs_options": options} if (options := clcbs_kwargs(args)) else {}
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
            root=batch_root(paths),
            **conversion,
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
    if args.json:
        print_json(summary_document(args.csv, rows, png if args.plot else None))
    elif not args.quiet:
        out = console()
        out.print(summary_table(summarise_rows(rows), title=f"{args.csv}: {len(rows)} rows"))
        if args.plot:
            out.print(f"wrote {png}")
    return EXIT_OK


def summary_document(source: str, rows: list[dict[str, Any]], plot: Path | None) -> dict[str, Any]:
    """What ``summary`` prints as a table, as one JSON object: the file, its row count, one
    object per (set, setting) as :func:`~fleetplan.batch.summary.summarise_rows` gives it (NaN,
    where there is nothing to take a quantile of, becomes null), and the plot written if any."""
    groups = [
        {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in s.items()}
        for s in summarise_rows(rows)
    ]
    return {"file": source, "rows": len(rows), "groups": groups, "plot": plot and str(plot)}
