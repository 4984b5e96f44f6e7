"""``fleetplan plan``: plan a scenario (or a CL-CBS instance), write the result, print a table.

Every output path is checked before the search: bad input must not cost a search, nor write.

Ctrl-C: the first one prints "stopping, writing the best plan so far" on stderr (unless ``-q``)
and stops the search, which returns its best plan so far; that plan is written and the exit code
is 130. A second one during the search aborts at once (the old files stay, exit 130). Once the
writing has begun, a second one is only acknowledged (the write finishes: a complete new file,
exit 130) and a third aborts it (the old file stays whole: every file is written to a temporary
and renamed). With ``--csv`` the JSON and the CSV are replaced together
(:mod:`fleetplan.cli.outputs`). With ``--out -`` the result JSON is the only thing on stdout;
the table, the progress bar and every message go to stderr.

A plan that ends infeasible (not interrupted) is followed, on stderr, by one line naming the
binding constraint and the change that quick re-plans found would make it feasible
(:func:`fleetplan.search.diagnose.diagnose`), e.g. "binding constraint: separation (...);
feasible with min_separation 0.9".
"""

from __future__ import annotations

import argparse
import gc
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
from fleetplan.cli.outputs import STDOUT, write_result
from fleetplan.cli.tables import num, plan_table, print_table, violation_table
from fleetplan.io.results import is_gzip_path
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.search.diagnose import DIAGNOSE_SECONDS, diagnose
from fleetplan.viz.plot import save_figures

__all__ = [
    "LARGE_RESULT_BYTES",
    "Interrupts",
    "cmd_plan",
    "coarser_dt",
    "explain_infeasible",
    "progress_reporter",
    "sigint_sets_flag",
    "warn_if_large",
]

log = logging.getLogger("fleetplan.cli")

ProgressReport = Callable[[str, int, int, float, bool], None]

#: A result file past this size (bytes) is slow to read, verify and plot: a warning says so.
LARGE_RESULT_BYTES = 100 * 10**6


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
    with sigint_sets_flag(quiet=args.quiet) as flag:
        result = _search(sc, args, lambda: flag.stop)
        log.info(
            "plan: makespan %s s, %s, %d violations%s",
            num(result.makespan),
            "feasible" if result.feasible else "NOT feasible",
            len(result.violations),
            " (interrupted)" if flag.stop else "",
        )
        # Still inside: a Ctrl-C now must not lose the plan that was just found.
        flag.writing = True
        out = write_result(result, args.out, args.csv)
        log.info("wrote %s%s", out, f" and {args.csv}" if args.csv else "")
        warn_if_large(args.out, result.dt)
        interrupted = flag.stop
    if args.plots:
        for path in save_figures(sc, result, args.plots):
            log.info("wrote %s", path)
    if not args.quiet:
        _print_summary(result, out, stderr=args.out == STDOUT)
        if not result.feasible and not interrupted:
            print(explain_infeasible(sc, result, args), file=sys.stderr)
    # Everything is written: the objects left are the process's last. Frozen, the cyclic
    # collector skips them, and the interpreter's exit takes 0.05 s instead of 0.3 s after a
    # large plan (part of the 2 s a Ctrl-C may take); their memory is freed all the same. Only
    # for large plans: an in-process caller keeps the cycles frozen with them.
    if sum(len(v.samples.t) for v in result.vehicles) >= FREEZE_FROM_SAMPLES:
        gc.freeze()
    if interrupted:
        print("interrupted: wrote the best plan found so far", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse unwritable outputs, outputs that overwrite each other or the scenario, and figures
    without matplotlib."""
    if args.out != STDOUT:
        check_writable(args.out, "--out")
    if args.csv == STDOUT:
        raise InputError("--csv -: only --out can go to stdout; give the CSV a file path")
    if args.csv is not None:
        check_writable(args.csv, "--csv")
        if same_file(args.csv, args.out):
            raise InputError(f"--csv {args.csv}: is the same file as --out")
    if args.plots is not None:
        check_writable(args.plots, "--plots", directory=True)
        need_matplotlib()
    for path, what in ((args.out, "--out"), (args.csv, "--csv")):
        if path not in (None, STDOUT) and same_file(path, args.scenario):
            raise InputError(f"{what} {path}: is the scenario file; choose another output path")


#: Measured cost of writing one vehicle-sample (s): the JSON writer 0.73 us (2 us with the
#: compact columns of 1000 vehicles x 200 samples), the CSV 5.9 us, each rounded up so that
#: the write fits in what the time limit (or the grace after a Ctrl-C) keeps back for it.
#: Vehicle-samples from which the collector is spared the plan at exit (see cmd_plan).
FREEZE_FROM_SAMPLES = 100_000
JSON_S_PER_SAMPLE = 2.0e-6
CSV_S_PER_SAMPLE = 6.0e-6


def _search(sc: Scenario, args: argparse.Namespace, interrupted: Callable[[], bool]) -> Plan:
    """:func:`fleetplan.planner.plan` with the command's options, under a live progress bar when
    the output it shares (stdout, or stderr with ``--out -``) is a terminal and ``--quiet`` is
    off."""
    kwargs: dict[str, Any] = {
        "seed": args.seed,
        "dt": args.dt,
        "time_limit": args.time_limit,
        "interrupted": interrupted,
        # --time-limit covers writing the files too: the planner keeps this much per sample back
        "output_s_per_sample": JSON_S_PER_SAMPLE + (CSV_S_PER_SAMPLE if args.csv else 0.0),
    }
    stderr = args.out == STDOUT
    shown = not args.quiet and (sys.stderr if stderr else sys.stdout).isatty()
    progress, report = progress_reporter(shown, stderr=stderr)
    if progress is None:
        return planner.plan(sc, **kwargs)
    with progress:
        return planner.plan(sc, progress=report, **kwargs)


def warn_if_large(out: str, dt: float) -> None:
    """Warn (shown at the default verbosity) when the result file ``out``, sampled every
    ``dt`` seconds, is larger than :data:`LARGE_RESULT_BYTES`: its size and a ``--dt`` that
    would bring it under (and ``.json.gz``, unless it is one already)."""
    if out == STDOUT:
        return
    size = Path(out).stat().st_size
    if size <= LARGE_RESULT_BYTES:
        return
    # The samples are nearly all of the file: its size goes as 1 / dt.
    better = coarser_dt(dt * size / LARGE_RESULT_BYTES)
    gz = "" if is_gzip_path(out) else f", or write {Path(out).name}.gz (gzip, about 4x smaller)"
    log.warning(
        "%s is %.0f MB (over %.0f MB): slow to read, verify and plot; sample it more coarsely "
        "with --dt %g (now %.3g s: about %.0f MB)%s",
        out,
        size / 1e6,
        LARGE_RESULT_BYTES / 1e6,
        better,
        dt,
        size * dt / better / 1e6,
        gz,
    )


def coarser_dt(dt: float) -> float:
    """The smallest of 1, 2 and 5 times a power of ten that is at least ``dt`` (s)."""
    power = 10.0 ** math.floor(math.log10(dt))
    for step in (1.0, 2.0, 5.0, 10.0):
        if step * power >= dt * (1.0 - 1e-12):
            return float(f"{step * power:.12g}")
    return 10.0 * power


def explain_infeasible(sc: Scenario, result: Plan, args: argparse.Namespace) -> str:
    """What binds an infeasible plan and the change a quick re-plan (each at most
    :data:`~fleetplan.search.diagnose.DIAGNOSE_SECONDS`, or ``--time-limit`` if shorter) shows
    would make it feasible, as one line: "binding constraint: separation (...); feasible with
    min_separation 0.9"."""
    seconds = min(DIAGNOSE_SECONDS, args.time_limit or DIAGNOSE_SECONDS)
    log.info("infeasible: re-planning with each constraint relaxed (at most %g s each)", seconds)

    def replan(relaxed: Scenario, limit: float) -> Plan:
        return planner.plan(relaxed, seed=args.seed, dt=args.dt, time_limit=limit)

    return diagnose(sc, result, replan, seconds=seconds).summary()


def _print_summary(result: Plan, out: str, stderr: bool) -> None:
    """The vehicle table, the broken constraints, the search's figures, where the result went
    (on stdout, or on ``stderr``)."""
    out_console = console(stderr=stderr)
    print_table(out_console, plan_table(result))
    if result.violations:
        print_table(out_console, violation_table(result))
    info = result.planner
    out_console.print(
        f"method {info.get('method')}, seed {info.get('seed')}, "
        f"{info.get('evaluations')} evaluations in {num(info.get('wall_time_s'), 2)} s; "
        f"makespan / best alone = {num(info.get('makespan_ratio'))}; "
        f"closest approach {num(result.min_separation)} m"
    )
    out_console.print(f"wrote {out}")


def progress_reporter(
    enabled: bool, stderr: bool = False
) -> tuple[Progress | None, ProgressReport | None]:
    """A rich progress bar (on stdout, or ``stderr``) showing stage, iteration, best makespan
    and feasibility, and the ``progress`` callback that feeds it; ``(None, None)`` when not
    ``enabled``.

    The search reports one stage name for several swarms in turn (the rounds of 8, 20 and 40
    iterations of ``alone <id>``), so every report sets the total as well as the count: a bar
    never shows more done than its total.
    """
    if not enabled:
        return None, None
    progress = Progress(
        TextColumn("[bold]{task.fields[stage]}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("best {task.fields[best]}"),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=console(stderr=stderr),
        transient=True,
    )
    tasks: dict[str, Any] = {}

    def report(stage: str, k: int, total: int, best: float, feasible: bool) -> None:
        if stage not in tasks:
            tasks[stage] = progress.add_task("", total=total, stage=stage, best="-", status="")
        progress.update(
            tasks[stage],
            total=max(total, k),
            completed=k,
            best=f"{best:.3f} s" if math.isfinite(best) else "-",
            status="[green]feasible" if feasible else "[yellow]not feasible yet",
        )

    return progress, report


class Interrupts:
    """The SIGINT handler of ``plan`` and what it has seen (see the module docstring).

    ``stop``: a Ctrl-C came (the search polls it and returns its best plan so far);
    ``writing``: set once the result is being written, after which a Ctrl-C is acknowledged and
    only the second one aborts. Messages go to stderr unless ``quiet``.
    """

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.presses = 0
        self.presses_writing = 0
        self.writing = False

    @property
    def stop(self) -> bool:
        return self.presses > 0

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, file=sys.stderr, flush=True)

    def __call__(self, signum: int, frame: Any) -> None:
        self.presses += 1
        if self.writing:
            self.presses_writing += 1
            if self.presses_writing > 1:
                raise KeyboardInterrupt
            self.say("still writing the plan; Ctrl-C once more aborts it (the old file stays)")
        elif self.presses == 1:
            self.say("stopping, writing the best plan so far (Ctrl-C again aborts without it)")
        else:
            raise KeyboardInterrupt


@contextmanager
def sigint_sets_flag(quiet: bool = False) -> Iterator[Interrupts]:
    """While active, Ctrl-C goes to an :class:`Interrupts` (yielded): a first one only sets its
    ``stop``, a second one raises KeyboardInterrupt (once ``writing``: the third)."""
    flag = Interrupts(quiet)
    try:
        previous = signal.signal(signal.SIGINT, flag)
    except ValueError:  # not the main thread (main() called from a worker): no handler
        previous = None
    try:
        yield flag
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
