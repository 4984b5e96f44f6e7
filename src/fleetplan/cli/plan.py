"""``fleetplan plan``: plan a scenario (or a CL-CBS instance), write the result, print a table.

Every output path is checked before the search: bad input must not cost a search, nor write. A
first Ctrl-C stops the search, which returns its best plan so far; that plan is still written
(exit code 130).
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from fleetplan import planner
from fleetplan.cli.clcbs import scenario_from_args
from fleetplan.cli.errors import EXIT_INFEASIBLE, EXIT_INTERRUPTED, EXIT_OK, InputError
from fleetplan.cli.inputs import check_writable, console, need_matplotlib, same_file
from fleetplan.cli.tables import num, plan_table, violation_table
from fleetplan.io.export import write_csv
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.viz.plot import save_figures

__all__ = ["cmd_plan", "progress_reporter", "sigint_sets_flag"]

log = logging.getLogger("fleetplan.cli")

ProgressReport = Callable[[str, int, int, float, bool], None]


def cmd_plan(args: argparse.Namespace) -> int:
    _check_outputs(args)
    # A CL-CBS instance is converted with the --radius ... options; any other file as it is.
    sc = scenario_from_args(args.scenario, args, {"method": args.method})
    log.info(
        "planning: method %s, seed %s, %d particles x %d iterations",
        sc.planner.method,
        sc.planner.seed if args.seed is None else args.seed,
        sc.planner.particles,
        sc.planner.iterations,
    )
    with sigint_sets_flag() as flag:
        result = _search(sc, args, lambda: flag["stop"])
        interrupted = flag["stop"]
        log.info(
            "plan: makespan %s s, %s, %d violations%s",
            num(result.makespan),
            "feasible" if result.feasible else "NOT feasible",
            len(result.violations),
            " (interrupted)" if interrupted else "",
        )
        # Still inside: a Ctrl-C now must not lose the plan that was just found.
        out = _write_result(result, args)
    if args.plots:
        for path in save_figures(sc, result, args.plots):
            log.info("wrote %s", path)
    if not args.quiet:
        _print_summary(result, out)
    if interrupted:
        print("interrupted: wrote the best plan found so far", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse unwritable outputs, outputs that overwrite each other or the scenario, and figures
    without matplotlib."""
    check_writable(args.out, "--out")
    if args.csv is not None:
        check_writable(args.csv, "--csv")
        if same_file(args.csv, args.out):
            raise InputError(f"--csv {args.csv}: is the same file as --out")
    if args.plots is not None:
        check_writable(args.plots, "--plots", directory=True)
        need_matplotlib()
    for path, what in ((args.out, "--out"), (args.csv, "--csv")):
        if path is not None and same_file(path, args.scenario):
            raise InputError(f"{what} {path}: is the scenario file; choose another output path")


def _search(sc: Scenario, args: argparse.Namespace, interrupted: Callable[[], bool]) -> Plan:
    """:func:`fleetplan.planner.plan` with the command's options, under a live progress bar when
    stdout is a terminal (and ``--quiet`` is off)."""
    kwargs: dict[str, Any] = {
        "seed": args.seed,
        "dt": args.dt,
        "time_limit": args.time_limit,
        "interrupted": interrupted,
    }
    progress, report = progress_reporter(not args.quiet and sys.stdout.isatty())
    if progress is None:
        return planner.plan(sc, **kwargs)
    with progress:
        return planner.plan(sc, progress=report, **kwargs)


def _write_result(result: Plan, args: argparse.Namespace) -> Path:
    """The result JSON (and the CSV if asked for); returns the JSON's path."""
    out = result.to_json(args.out)
    log.info("wrote %s", out)
    if args.csv:
        log.info("wrote %s", write_csv(result, args.csv))
    return out


def _print_summary(result: Plan, out: Path) -> None:
    """The vehicle table, the broken constraints, the search's figures, where the result went."""
    out_console = console()
    out_console.print(plan_table(result))
    if result.violations:
        out_console.print(violation_table(result))
    info = result.planner
    out_console.print(
        f"method {info.get('method')}, seed {info.get('seed')}, "
        f"{info.get('evaluations')} evaluations in {num(info.get('wall_time_s'), 2)} s; "
        f"makespan / best alone = {num(info.get('makespan_ratio'))}; "
        f"closest approach {num(result.min_separation)} m"
    )
    out_console.print(f"wrote {out}")


def progress_reporter(enabled: bool) -> tuple[Progress | None, ProgressReport | None]:
    """A rich progress bar showing stage, iteration, best makespan and feasibility, and the
    ``progress`` callback that feeds it; ``(None, None)`` when not ``enabled``."""
    if not enabled:
        return None, None
    progress = Progress(
        TextColumn("[bold]{task.fields[stage]}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("best {task.fields[best]}"),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=console(),
        transient=True,
    )
    tasks: dict[str, Any] = {}

    def report(stage: str, k: int, total: int, best: float, feasible: bool) -> None:
        if stage not in tasks:
            tasks[stage] = progress.add_task("", total=total, stage=stage, best="-", status="")
        progress.update(
            tasks[stage],
            completed=k,
            best=f"{best:.3f} s" if math.isfinite(best) else "-",
            status="[green]feasible" if feasible else "[yellow]not feasible yet",
        )

    return progress, report


@contextmanager
def sigint_sets_flag() -> Iterator[dict[str, bool]]:
    """While active, a first Ctrl-C only sets ``flag["stop"]`` (the search polls it and returns
    its best plan so far); a second one raises KeyboardInterrupt at once."""
    flag = {"stop": False}

    def on_sigint(signum: int, frame: Any) -> None:
        if flag["stop"]:
            raise KeyboardInterrupt
        flag["stop"] = True
        log.info("Ctrl-C: stopping the search (press again to abort)")

    try:
        previous = signal.signal(signal.SIGINT, on_sigint)
    except ValueError:  # not the main thread (main() called from a worker): no handler
        previous = None
    try:
        yield flag
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
