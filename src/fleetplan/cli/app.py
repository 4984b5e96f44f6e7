"""The ``fleetplan`` command: a thin shell over the library, one function per subcommand.

Exit codes: 0 success; 1 no feasible plan found (the best plan is still written) or a verification
failure; 2 bad input (one ``error:`` line on stderr naming the field or file; nothing is written);
3 internal error (a bug: please report it; ``-v`` shows the traceback); 130 interrupted by Ctrl-C
(``plan`` writes the best plan found so far, with ``feasible`` telling whether it is feasible).

Heavy modules are imported inside the commands so that ``fleetplan --help`` is instant. ``-v``
shows the ``fleetplan`` library logger's INFO messages (``-vv`` also DEBUG) on stderr.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

#: Smallest ``--dt`` (s): a finer grid only inflates the result file (and can exhaust memory).
MIN_DT_S = 1e-4

log = logging.getLogger("fleetplan.cli")


class InputError(Exception):
    """Bad input found by the CLI itself (arguments that argparse cannot check)."""


# -- helpers shared by the commands ------------------------------------------------------------
def _console(stderr: bool = False) -> Any:
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def _load_scenario(path: str, overrides: dict[str, Any] | None = None) -> Any:
    from fleetplan.model.scenario import Scenario

    sc = Scenario.from_file(path)
    if overrides:
        sc = sc.with_planner(**{k: v for k, v in overrides.items() if v is not None})
    log.info(
        "scenario %r from %s: %d vehicles, %d obstacles",
        sc.name,
        path,
        len(sc.vehicles),
        len(sc.obstacles),
    )
    return sc


def _load_plan(path: str) -> Any:
    from fleetplan.model.result import load_result

    plan = load_result(path)
    log.info("result %s: scenario %r, %d vehicles", path, plan.scenario, len(plan.vehicles))
    return plan


def _check_matching(sc: Any, plan: Any, result_path: str) -> None:
    """A result drawn against another scenario is bad input, not a crash of the plotting code."""
    ids = [v.id for v in plan.vehicles]
    if sorted(ids) != sorted(sc.ids):
        raise InputError(
            f"{result_path}: vehicles {', '.join(ids) or '(none)'} do not match the scenario's "
            f"{', '.join(sc.ids)}"
        )


def _positive(kind: type = float, minimum: float | None = None) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (value > 0 and value != float("inf")):  # also refuses NaN
            raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum:g}, got {text!r}")
        return value

    return parse


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def _check_writable(path: str, what: str, *, directory: bool = False) -> None:
    """Refuse, before any work, an output path that cannot be written.

    ``directory``: the path is a folder to create or fill (``--plots``), otherwise a file.
    """
    if "\x00" in str(path):
        raise InputError(f"{what} {path!r}: a path cannot contain a NUL character")
    p = Path(path)
    if directory:
        if p.exists() and not p.is_dir():
            raise InputError(f"{what} {path}: is a file, expected a directory")
    elif p.is_dir():
        raise InputError(f"{what} {path}: is a directory, expected a file path")
    # The first existing ancestor must be a folder we may write in (missing ones are created).
    parent = p if directory and p.is_dir() else p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{what} {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{what} {path}: cannot write in {parent} (permission denied)")


def _same_file(a: str, b: str) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError, ValueError):
        return False


def _need_matplotlib() -> None:
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise InputError("figures need matplotlib: pip install 'fleetplan[plot]'")


def _progress_reporter(enabled: bool) -> tuple[Any, Callable[..., None] | None]:
    """A rich progress bar showing stage, iteration, best makespan and feasibility."""
    if not enabled:
        return None, None
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn("[bold]{task.fields[stage]}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("best {task.fields[best]}"),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=_console(),
        transient=True,
    )
    tasks: dict[str, Any] = {}

    def report(stage: str, k: int, total: int, best: float, feasible: bool) -> None:
        if stage not in tasks:
            tasks[stage] = progress.add_task("", total=total, stage=stage, best="-", status="")
        best_txt = f"{best:.3f} s" if math.isfinite(best) else "-"
        progress.update(
            tasks[stage],
            completed=k,
            best=best_txt,
            status="[green]feasible" if feasible else "[yellow]not feasible yet",
        )

    return progress, report


def _num(value: float, digits: int = 3) -> str:
    """A table cell: ``-`` for a value that does not exist (NaN, or inf for a lone vehicle)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return "-"
    if not math.isfinite(value):
        return "-"
    return f"{value:.{digits}f}"


def _plan_table(sc: Any, plan: Any) -> Any:
    import numpy as np
    from rich.table import Table

    lb = plan.planner.get("lower_bounds", {})
    table = Table(
        title=f"{plan.scenario}: makespan {_num(plan.makespan)} s, "
        + ("[green]feasible[/]" if plan.feasible else "[red]NOT feasible[/]"),
    )
    columns = (
        "vehicle",
        "finish s",
        "alone s",
        "length m",
        "peak v m/s",
        "peak |a_t|",
        "peak |a_r|",
        "closest m",
    )
    for col in columns:
        table.add_column(col, justify="right" if col != "vehicle" else "left")
    pos = np.stack([v.samples.positions for v in plan.vehicles])
    for i, v in enumerate(plan.vehicles):
        others = [j for j in range(len(plan.vehicles)) if j != i]
        closest = (
            float(np.linalg.norm(pos[others] - pos[i][None], axis=-1).min())
            if others
            else float("nan")
        )
        smp = v.samples
        table.add_row(
            v.id,
            _num(v.finish_time),
            _num(lb[v.id]) if v.id in lb else "-",
            _num(v.path_length),
            _num(np.abs(smp.v).max()),
            _num(np.abs(smp.a_t).max()),
            _num(np.abs(smp.a_r).max()),
            _num(closest),
        )
    return table


def _violation_table(plan: Any) -> Any:
    from rich.table import Table

    table = Table(title="[red]constraints broken")
    for col in ("kind", "vehicles", "t s", "where (x, y) m", "by", "what"):
        table.add_column(col)
    for v in plan.violations:
        where = (
            f"({v.position[0]:.2f}, {v.position[1]:.2f})" if math.isfinite(v.position[0]) else "-"
        )
        table.add_row(
            v.kind, ", ".join(v.vehicles), _num(v.time, 2), where, f"{v.amount:.3g}", v.message
        )
    return table


@contextmanager
def _sigint_sets_flag() -> Iterator[dict[str, bool]]:
    """While active, a first Ctrl-C only sets ``flag["stop"]`` (the search polls it and returns
    its best plan so far); a second one raises KeyboardInterrupt at once."""
    import signal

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


# -- commands ----------------------------------------------------------------------------------
def cmd_plan(args: argparse.Namespace) -> int:
    # Every output is checked before planning: bad input must not cost a search, nor write.
    _check_writable(args.out, "--out")
    if args.csv is not None:
        _check_writable(args.csv, "--csv")
        if _same_file(args.csv, args.out):
            raise InputError(f"--csv {args.csv}: is the same file as --out")
    if args.plots is not None:
        _check_writable(args.plots, "--plots", directory=True)
        _need_matplotlib()
    for path, what in ((args.out, "--out"), (args.csv, "--csv")):
        if path is not None and _same_file(path, args.scenario):
            raise InputError(f"{what} {path}: is the scenario file; choose another output path")
    from fleetplan.cli.extra import scenario_from_args

    # A CL-CBS instance is converted with the --radius ... options; any other file as it is.
    sc = scenario_from_args(args.scenario, args, {"method": args.method})

    from fleetplan.planner import plan as run_plan

    console = _console()
    progress, report = _progress_reporter(not args.quiet and sys.stdout.isatty())
    log.info(
        "planning: method %s, seed %s, %d particles x %d iterations",
        sc.planner.method,
        sc.planner.seed if args.seed is None else args.seed,
        sc.planner.particles,
        sc.planner.iterations,
    )
    with _sigint_sets_flag() as flag:
        kwargs: dict[str, Any] = {
            "seed": args.seed,
            "dt": args.dt,
            "time_limit": args.time_limit,
            "interrupted": lambda: flag["stop"],
        }
        if progress is not None:
            with progress:
                result = run_plan(sc, progress=report, **kwargs)
        else:
            result = run_plan(sc, **kwargs)
        interrupted = flag["stop"]
        log.info(
            "plan: makespan %s s, %s, %d violations%s",
            _num(result.makespan),
            "feasible" if result.feasible else "NOT feasible",
            len(result.violations),
            " (interrupted)" if interrupted else "",
        )
        # Still inside: a Ctrl-C now must not lose the plan that was just found.
        out = result.to_json(args.out)
        log.info("wrote %s", out)
        if args.csv:
            from fleetplan.io.export import write_csv

            log.info("wrote %s", write_csv(result, args.csv))
    if args.plots:
        from fleetplan.viz.plot import save_figures

        for path in save_figures(sc, result, args.plots):
            log.info("wrote %s", path)
    if not args.quiet:
        console.print(_plan_table(sc, result))
        if result.violations:
            console.print(_violation_table(result))
        info = result.planner
        console.print(
            f"method {info.get('method')}, seed {info.get('seed')}, "
            f"{info.get('evaluations')} evaluations in {_num(info.get('wall_time_s'), 2)} s; "
            f"makespan / best alone = {_num(info.get('makespan_ratio'))}; "
            f"closest approach {_num(result.min_separation)} m"
        )
        console.print(f"wrote {out}")
    if interrupted:
        print("interrupted: wrote the best plan found so far", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def cmd_verify(args: argparse.Namespace) -> int:
    from fleetplan.verification.judge import verify

    sc = _load_scenario(args.scenario)
    plan = _load_plan(args.result)
    report = verify(sc, plan)
    if not args.quiet:
        print(report.summary())
    return EXIT_OK if report.ok else EXIT_INFEASIBLE


def cmd_validate(args: argparse.Namespace) -> int:
    sc = _load_scenario(args.scenario)
    if not args.quiet:
        print(
            f"{args.scenario}: valid scenario {sc.name!r}: {len(sc.vehicles)} vehicles, "
            f"{len(sc.obstacles)} obstacles"
        )
    return EXIT_OK


def cmd_init(args: argparse.Namespace) -> int:
    from importlib.resources import files

    from fleetplan.model.result import atomic_write_text

    _check_writable(args.file, "init")
    target = Path(args.file)
    if target.exists() and not args.force:
        raise InputError(f"{target}: already exists (use --force to replace it)")
    text = files("fleetplan").joinpath("templates/scenario.yaml").read_text(encoding="utf-8")
    atomic_write_text(target, text)
    if not args.quiet:
        print(f"wrote {target}; check it with: fleetplan validate {target}")
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    _check_writable(args.out, "-o", directory=True)
    _need_matplotlib()
    sc = _load_scenario(args.scenario)
    plan = _load_plan(args.result)
    _check_matching(sc, plan, args.result)

    from fleetplan.viz.plot import save_figures

    for path in save_figures(sc, plan, args.out):
        if not args.quiet:
            print(f"wrote {path}")
    return EXIT_OK


def cmd_animate(args: argparse.Namespace) -> int:
    _check_writable(args.out, "-o")
    _need_matplotlib()
    sc = _load_scenario(args.scenario)
    plan = _load_plan(args.result)
    _check_matching(sc, plan, args.result)

    from fleetplan.viz.animate import AnimationError, animate

    try:
        path = animate(sc, plan, args.out, fps=args.fps, speed=args.speed)
    except AnimationError as exc:
        raise InputError(str(exc)) from None
    if not args.quiet:
        print(f"wrote {path}")
    return EXIT_OK


# -- parser ------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block), like every other input error."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="fleetplan",
        description="Collision-free paths and time-optimal trajectories for fleets of vehicles.",
        epilog=(
            "Exit codes: 0 ok, 1 no feasible plan / verification failed, 2 bad input, "
            "3 internal error, 130 interrupted."
        ),
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(
        name: str, func: Callable[[argparse.Namespace], int], help_: str
    ) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_)
        p.add_argument(
            "-v",
            "--verbose",
            action="count",
            default=0,
            help="show the library's log messages (-vv: also debug messages)",
        )
        p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
        p.set_defaults(func=func)
        return p

    p = add(
        "plan", cmd_plan, "plan a scenario (YAML/JSON, or a CL-CBS instance) and write the result"
    )
    p.add_argument("scenario")
    p.add_argument("--out", default="result.json", help="result JSON (default: result.json)")
    p.add_argument("--seed", type=_non_negative_int, help="overrides planner.seed")
    p.add_argument(
        "--dt",
        type=_positive(minimum=MIN_DT_S),
        default=0.01,
        help=f"sample spacing in s (default 0.01, at least {MIN_DT_S:g})",
    )
    p.add_argument("--plots", metavar="DIR", help="write the figures (PNG) to DIR")
    p.add_argument("--csv", metavar="FILE", help="write the samples as CSV")
    p.add_argument(
        "--method", choices=("auto", "joint", "prioritized"), help="overrides planner.method"
    )
    p.add_argument("--time-limit", type=_positive(), help="stop the search after S seconds")
    from fleetplan.cli.extra import clcbs_options  # light: argparse only

    clcbs_options(p)

    p = add("verify", cmd_verify, "check a result independently, from its samples alone")
    p.add_argument("scenario")
    p.add_argument("result")

    p = add("validate", cmd_validate, "check a scenario file without planning")
    p.add_argument("scenario")

    p = add("init", cmd_init, "write a commented template scenario")
    p.add_argument("file")
    p.add_argument("--force", action="store_true", help="replace an existing file")

    p = add("plot", cmd_plot, "draw the figures of a result")
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="DIR")

    p = add("animate", cmd_animate, "animate a result as .gif, .mp4 or .html")
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="FILE")
    p.add_argument("--fps", type=_positive(), default=20.0)
    p.add_argument("--speed", type=_positive(), default=1.0, help="real-time factor")

    for extra in _EXTRA_COMMANDS:
        extra(add)
    return parser


#: Commands registered by other modules' ``COMMANDS`` lists (generate, convert, batch, ...);
#: rebuilt by every :func:`main` call, so calling it twice in one process is fine.
_EXTRA_COMMANDS: list[Callable[..., None]] = []
_EXTRA_MODULES = ("fleetplan.cli.extra", "fleetplan.model.generate")


def _version() -> str:
    from fleetplan import __version__

    return f"fleetplan {__version__}"


def _register_extras() -> None:
    import importlib

    commands: list[Callable[..., None]] = []
    for name in _EXTRA_MODULES:
        try:
            module = importlib.import_module(name)
            commands.extend(module.COMMANDS)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                log.warning("commands of %s are unavailable: %s", name, exc)
        # A broken extra module must not take the core commands down with it.
        except Exception as exc:  # noqa: BLE001
            log.warning("commands of %s are unavailable: %s: %s", name, type(exc).__name__, exc)
    _EXTRA_COMMANDS[:] = commands


class _Formatter(logging.Formatter):
    """Log lines for the terminal; tracebacks only with ``-v`` (never one for bad input)."""

    def __init__(self, tracebacks: bool) -> None:
        super().__init__("%(levelname)s %(name)s: %(message)s")
        self.tracebacks = tracebacks

    def format(self, record: logging.LogRecord) -> str:
        if self.tracebacks:
            return super().format(record)
        if record.exc_info or record.exc_text or record.stack_info:
            record = logging.makeLogRecord(record.__dict__)
            record.exc_info = record.exc_text = record.stack_info = None
        return " ".join(super().format(record).split())


@contextmanager
def _logging_to_stderr(verbosity: int) -> Iterator[None]:
    """Show the ``fleetplan`` logger on stderr for one command, then leave it as it was.

    Only the library's logger is touched (not the root logger), so embedding programs and
    pytest keep their own logging set-up, and repeated in-process calls do not pile up handlers.
    """
    logger = logging.getLogger("fleetplan")
    level = logging.WARNING if verbosity <= 0 else logging.INFO if verbosity == 1 else logging.DEBUG
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_Formatter(tracebacks=verbosity > 0))
    handler.setLevel(level)
    old_level = logger.level
    logger.addHandler(handler)
    logger.setLevel(min(level, old_level) if old_level else level)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(old_level)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``fleetplan`` command; returns the exit code (never raises SystemExit)."""
    with _logging_to_stderr(0):  # warnings about unavailable extra commands
        _register_extras()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad argument (already reported)
        return (
            exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_INPUT)
        )
    with _logging_to_stderr(args.verbose):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from fleetplan.model.result import ResultError
    from fleetplan.model.scenario import ScenarioError

    try:
        return int(args.func(args))
    except (ScenarioError, ResultError, InputError) as exc:
        # Plain text: scenario messages hold brackets ("[0, 0, 10, 10]") that markup would eat.
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError as exc:  # output piped into e.g. `head`: not an error of ours
        if not _stdout_broken():
            # Some other pipe (a Dask connection, a subprocess): a real failure.
            print(f"fleetplan: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
            return EXIT_INTERNAL
        _silence_stdout()
        return EXIT_OK
    except OSError as exc:  # a file that cannot be written (disk full, permissions, ...)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # a bug: say so plainly, show the traceback only when asked
        if args.verbose:
            log.exception("internal error")
        print(
            f"fleetplan: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(please report it; run with -v for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _stdout_broken() -> bool:
    """Whether our own standard output is the pipe that broke."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        return True
    except (OSError, ValueError, AttributeError):
        return False
    return False


def _silence_stdout() -> None:
    """After a broken pipe, point stdout at /dev/null so the interpreter's final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
