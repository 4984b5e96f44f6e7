"""The ``fleetplan`` command: a thin shell over the library, one function per subcommand.

Exit codes: 0 success; 1 no feasible plan found (the best plan is still written) or a verification
failure; 2 bad input (nothing is written); 130 interrupted by Ctrl-C (the best plan so far is
written). Heavy modules are imported inside the commands so that ``fleetplan --help`` is instant.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

log = logging.getLogger("fleetplan")


class InputError(Exception):
    """Bad input found by the CLI itself (arguments that argparse cannot check)."""


# -- helpers shared by the commands ------------------------------------------------------------
def _console(stderr: bool = False) -> Any:
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def _load_scenario(path: str, overrides: dict[str, Any] | None = None) -> Any:
    from fleetplan.scenario import Scenario

    sc = Scenario.from_file(path)
    if overrides:
        sc = sc.with_planner(**{k: v for k, v in overrides.items() if v is not None})
    return sc


def _load_plan(path: str) -> Any:
    from fleetplan.result import load_result

    return load_result(path)


def _positive(kind: type = float) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not value > 0 or value != value or value in (float("inf"),):
            raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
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


def _check_output_path(path: str | None, what: str) -> None:
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{what} {path}: is a directory, expected a file path")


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
        best_txt = f"{best:.3f} s" if best == best else "-"
        progress.update(
            tasks[stage],
            completed=k,
            best=best_txt,
            status="[green]feasible" if feasible else "[yellow]not feasible yet",
        )

    return progress, report


def _plan_table(sc: Any, plan: Any) -> Any:
    import numpy as np
    from rich.table import Table

    lb = plan.planner.get("lower_bounds", {})
    table = Table(
        title=f"{plan.scenario}: makespan {plan.makespan:.3f} s, "
        + ("[green]feasible[/]" if plan.feasible else "[red]NOT feasible[/]"),
    )
    for col in ("vehicle", "finish s", "alone s", "length m", "peak v m/s", "peak |a_t|", "peak |a_r|", "closest m"):
        table.add_column(col, justify="right" if col != "vehicle" else "left")
    pos = np.stack([v.samples.positions for v in plan.vehicles])
    for i, v in enumerate(plan.vehicles):
        others = [j for j in range(len(plan.vehicles)) if j != i]
        closest = (
            float(np.linalg.norm(pos[others] - pos[i][None], axis=-1).min()) if others else float("nan")
        )
        smp = v.samples
        table.add_row(
            v.id,
            f"{v.finish_time:.3f}",
            f"{lb[v.id]:.3f}" if v.id in lb else "-",
            f"{v.path_length:.3f}",
            f"{np.abs(smp.v).max():.3f}",
            f"{np.abs(smp.a_t).max():.3f}",
            f"{np.abs(smp.a_r).max():.3f}",
            f"{closest:.3f}",
        )
    return table


def _violation_table(plan: Any) -> Any:
    from rich.table import Table

    table = Table(title="[red]constraints broken")
    for col in ("kind", "vehicles", "t s", "where (x, y) m", "by", "what"):
        table.add_column(col)
    for v in plan.violations:
        where = "-" if v.position[0] != v.position[0] else f"({v.position[0]:.2f}, {v.position[1]:.2f})"
        when = "-" if v.time != v.time else f"{v.time:.2f}"
        table.add_row(v.kind, ", ".join(v.vehicles), when, where, f"{v.amount:.3g}", v.message)
    return table


# -- commands ----------------------------------------------------------------------------------
def cmd_plan(args: argparse.Namespace) -> int:
    import signal

    from fleetplan.planner import plan as run_plan

    for path, what in ((args.out, "--out"), (args.csv, "--csv")):
        _check_output_path(path, what)
    if args.plots is not None and Path(args.plots).is_file():
        raise InputError(f"--plots {args.plots}: is a file, expected a directory")
    sc = _load_scenario(args.scenario, {"method": args.method})
    console = _console()
    show_progress = not args.quiet and sys.stdout.isatty()
    progress, report = _progress_reporter(show_progress)

    stop = {"flag": False}
    previous = signal.getsignal(signal.SIGINT)

    def on_sigint(signum: int, frame: Any) -> None:
        if stop["flag"]:  # a second Ctrl-C: give up at once
            raise KeyboardInterrupt
        stop["flag"] = True

    signal.signal(signal.SIGINT, on_sigint)
    try:
        if progress is not None:
            with progress:
                result = run_plan(
                    sc,
                    seed=args.seed,
                    dt=args.dt,
                    time_limit=args.time_limit,
                    progress=report,
                    interrupted=lambda: stop["flag"],
                )
        else:
            result = run_plan(
                sc, seed=args.seed, dt=args.dt, time_limit=args.time_limit, interrupted=lambda: stop["flag"]
            )
    finally:
        signal.signal(signal.SIGINT, previous)

    out = result.to_json(args.out)
    if args.csv:
        from fleetplan.export import write_csv

        write_csv(result, args.csv)
    if args.plots:
        from fleetplan.plot import save_figures

        save_figures(sc, result, args.plots)
    if not args.quiet:
        console.print(_plan_table(sc, result))
        if result.violations:
            console.print(_violation_table(result))
        info = result.planner
        console.print(
            f"method {info.get('method')}, seed {info.get('seed')}, {info.get('evaluations')} evaluations "
            f"in {info.get('wall_time_s', 0):.2f} s; makespan / best alone = "
            f"{info.get('makespan_ratio', float('nan')):.3f}; closest approach {result.min_separation:.3f} m"
        )
        console.print(f"wrote {out}")
    if stop["flag"]:
        _console(stderr=True).print("interrupted: wrote the best plan found so far")
        return EXIT_INTERRUPTED
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def cmd_verify(args: argparse.Namespace) -> int:
    from fleetplan.verify import verify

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

    from fleetplan.result import atomic_write_text

    target = Path(args.file)
    if target.exists() and not args.force:
        raise InputError(f"{target}: already exists (use --force to replace it)")
    if target.is_dir():
        raise InputError(f"{target}: is a directory")
    text = files("fleetplan").joinpath("templates/scenario.yaml").read_text(encoding="utf-8")
    atomic_write_text(target, text)
    print(f"wrote {target}; check it with: fleetplan validate {target}")
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    from fleetplan.plot import save_figures

    sc = _load_scenario(args.scenario)
    plan = _load_plan(args.result)
    if Path(args.out).is_file():
        raise InputError(f"-o {args.out}: is a file, expected a directory")
    for path in save_figures(sc, plan, args.out):
        print(f"wrote {path}")
    return EXIT_OK


def cmd_animate(args: argparse.Namespace) -> int:
    from fleetplan.animate import AnimationError, animate

    _check_output_path(args.out, "-o")
    sc = _load_scenario(args.scenario)
    plan = _load_plan(args.result)
    try:
        path = animate(sc, plan, args.out, fps=args.fps, speed=args.speed)
    except AnimationError as exc:
        raise InputError(str(exc)) from None
    print(f"wrote {path}")
    return EXIT_OK


# -- parser ------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fleetplan",
        description="Collision-free paths and time-optimal trajectories for fleets of vehicles.",
        epilog="Exit codes: 0 ok, 1 no feasible plan / verification failed, 2 bad input, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(name: str, func: Callable[[argparse.Namespace], int], help_: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_)
        p.add_argument("-v", "--verbose", action="store_true", help="show the library's log messages")
        p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
        p.set_defaults(func=func)
        return p

    p = add("plan", cmd_plan, "plan a scenario (YAML/JSON, or a CL-CBS instance) and write the result")
    p.add_argument("scenario")
    p.add_argument("--out", default="result.json", help="result JSON (default: result.json)")
    p.add_argument("--seed", type=_non_negative_int, help="overrides planner.seed")
    p.add_argument("--dt", type=_positive(), default=0.01, help="sample spacing in s (default 0.01)")
    p.add_argument("--plots", metavar="DIR", help="write the figures (PNG) to DIR")
    p.add_argument("--csv", metavar="FILE", help="write the samples as CSV")
    p.add_argument("--method", choices=("auto", "joint", "prioritized"), help="overrides planner.method")
    p.add_argument("--time-limit", type=_positive(), help="stop the search after S seconds")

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


#: Commands registered by other modules' ``COMMANDS`` lists (generate, convert, batch, ...).
_EXTRA_COMMANDS: list[Callable[..., None]] = []


def _version() -> str:
    from fleetplan import __version__

    return f"fleetplan {__version__}"


def _register_extras() -> None:
    import importlib

    for name in ("fleetplan.cli_extra", "fleetplan.generate"):
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        _EXTRA_COMMANDS.extend(module.COMMANDS)


def main(argv: Sequence[str] | None = None) -> int:
    _register_extras()
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    from fleetplan.result import ResultError
    from fleetplan.scenario import ScenarioError

    try:
        return int(args.func(args))
    except (ScenarioError, ResultError, InputError) as exc:
        # Plain text: scenario messages hold brackets ("[0, 0, 10, 10]") that markup would eat.
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stderr.close()
        return EXIT_OK
    except Exception as exc:  # a bug: say so plainly, show the traceback only when asked
        if args.verbose:
            log.exception("internal error")
        print(
            f"fleetplan: internal error: {type(exc).__name__}: {exc} (run with -v for details)",
            file=sys.stderr,
        )
        return EXIT_INFEASIBLE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
