"""Extra ``fleetplan`` subcommands: CL-CBS conversion and export, batches, summaries.

Registered by :mod:`fleetplan.cli.app` through :data:`COMMANDS`. Like the core commands they are thin
shells over the library, with heavy imports (Dask, numpy, matplotlib) inside the functions.

Exit codes: 0 success; 1 some batch task failed (its row says why); 2 bad input.

:func:`clcbs_options` adds the CL-CBS conversion options to any parser, and
:func:`scenario_from_args` loads a scenario with them, so ``plan`` can read CL-CBS instances
with the same options as ``convert``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fleetplan.cli.app import EXIT_INFEASIBLE, EXIT_OK, InputError

__all__ = ["COMMANDS", "clcbs_kwargs", "clcbs_options", "scenario_from_args"]

AddCommand = Callable[[str, Callable[[argparse.Namespace], int], str], argparse.ArgumentParser]

# (flag, dest, convert_clcbs keyword, help); the defaults live in fleetplan.io.clcbs.CLCBS_DEFAULTS.
_CLCBS_NUMBERS = (
    ("--radius", "clcbs_radius", "radius", "vehicle disc radius, m (default 1.8)"),
    (
        "--min-separation",
        "clcbs_min_separation",
        "min_separation",
        "least centre distance of two vehicles, m (default 3.6)",
    ),
    (
        "--obstacle-radius",
        "clcbs_obstacle_radius",
        "obstacle_radius",
        "obstacle radius, m (default 0.8)",
    ),
    ("--v-max", "clcbs_v_max", "v_max", "speed limit, m/s (default 2)"),
    ("--a-t-max", "clcbs_a_t_max", "a_t_max", "tangential acceleration limit, m/s^2 (default 1)"),
    ("--a-r-max", "clcbs_a_r_max", "a_r_max", "radial acceleration limit, m/s^2 (default 1)"),
)


def _number(minimum_exclusive: bool) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if value < 0 or (minimum_exclusive and value == 0):
            raise argparse.ArgumentTypeError(
                f"must be {'>' if minimum_exclusive else '>='} 0, got {text!r}"
            )
        return value

    return parse


def _whole(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {text!r}")
        return value

    return parse


# -- CL-CBS options, shared with ``plan`` --------------------------------------------------------
def clcbs_options(parser: argparse.ArgumentParser) -> None:
    """Add the CL-CBS conversion options (``--radius`` ... ``--no-reverse``) to ``parser``.

    They default to "not given", so :func:`clcbs_kwargs` passes only what the user typed and
    :func:`fleetplan.io.clcbs.convert_clcbs` keeps the single definition of the defaults.
    """
    group = parser.add_argument_group(
        "CL-CBS instances", "how a CL-CBS instance becomes a scenario (ignored for other files)"
    )
    for flag, dest, keyword, help_ in _CLCBS_NUMBERS:
        zero_ok = keyword in ("radius", "min_separation")
        group.add_argument(flag, dest=dest, type=_number(not zero_ok), metavar="X", help=help_)
    group.add_argument(
        "--turning-radius",
        dest="clcbs_turning_radius",
        type=_number(True),
        metavar="M",
        help="minimum turning radius, m; curvature_max = 1/M (default 3)",
    )
    group.add_argument(
        "--no-reverse",
        dest="clcbs_no_reverse",
        action="store_true",
        help="forbid driving backwards (CL-CBS allows it)",
    )


def clcbs_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The :func:`fleetplan.io.clcbs.convert_clcbs` keywords the user gave on the command line."""
    kwargs: dict[str, Any] = {}
    for _, dest, keyword, _ in _CLCBS_NUMBERS:
        value = getattr(args, dest, None)
        if value is not None:
            kwargs[keyword] = value
    turning = getattr(args, "clcbs_turning_radius", None)
    if turning is not None:
        kwargs["curvature_max"] = 1.0 / turning
    if getattr(args, "clcbs_no_reverse", False):
        kwargs["allow_reverse"] = False
    return kwargs


def scenario_from_args(
    path: str, args: argparse.Namespace, planner_overrides: dict[str, Any] | None = None
) -> Any:
    """Load ``path`` as ``plan`` should: a CL-CBS instance converted with the options in
    ``args`` (named after the file), any other scenario as it is; then the planner overrides
    whose value is not None. CL-CBS options given for a non-CL-CBS file are bad input."""
    from fleetplan.io.clcbs import load_scenario
    from fleetplan.model.scenario import ScenarioError

    try:
        sc = load_scenario(path, **clcbs_kwargs(args))
    except ScenarioError:
        raise
    except ValueError as exc:  # a bad option value
        raise InputError(str(exc)) from None
    overrides = {k: v for k, v in (planner_overrides or {}).items() if v is not None}
    return sc.with_planner(**overrides) if overrides else sc


# -- convert, export-schedule --------------------------------------------------------------------
def cmd_convert(args: argparse.Namespace) -> int:
    import json

    import yaml

    from fleetplan.io.clcbs import convert_clcbs, is_clcbs, scenario_from_clcbs
    from fleetplan.model.result import atomic_write_text
    from fleetplan.model.scenario import ScenarioError, load_document

    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"-o {out}: is a directory, expected a file path")
    data = load_document(args.instance)
    if not is_clcbs(data):
        raise InputError(f"{args.instance}: not a CL-CBS instance (needs top-level agents and map)")
    options = {"name": Path(args.instance).stem or "clcbs", **clcbs_kwargs(args)}
    try:
        document = convert_clcbs(data, **options)
        # Validate before writing: a file that would not load is never written.
        scenario_from_clcbs(data, **options)
    except ScenarioError:
        raise
    except ValueError as exc:  # a bad option value
        raise InputError(str(exc)) from None
    if out.suffix.lower() == ".json":
        text = json.dumps(document, indent=2) + "\n"
    else:
        header = f"# Converted from the CL-CBS instance {args.instance} by fleetplan convert.\n"
        text = header + yaml.dump(
            document, Dumper=_flow_list_dumper(), sort_keys=False, width=100, allow_unicode=True
        )
    atomic_write_text(out, text)
    if not args.quiet:
        print(
            f"wrote {out}: {len(document['vehicles'])} vehicles, "
            f"{len(document['obstacles'])} obstacles"
        )
    return EXIT_OK


def _flow_list_dumper() -> type:
    """A YAML dumper writing lists of numbers on one line (``start: [1.0, 2.0, 0.0]``)."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> Any:
        flow = all(isinstance(v, (int, float)) for v in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    Dumper.add_representer(list, represent_list)
    return Dumper


def cmd_export_schedule(args: argparse.Namespace) -> int:
    from fleetplan.io.clcbs import export_schedule
    from fleetplan.model.result import load_result

    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"-o {out}: is a directory, expected a file path")
    sc = scenario_from_args(args.scenario, args)
    plan = load_result(args.result)
    ids = [v.id for v in plan.vehicles]
    if sorted(ids) != sorted(sc.ids):
        raise InputError(
            f"{args.result}: vehicles {', '.join(ids)} do not match the scenario's "
            f"{', '.join(sc.ids)}"
        )
    path = export_schedule(plan, out, rate_hz=args.rate)
    if not args.quiet:
        print(f"wrote {path}")
    return EXIT_OK


# -- batch, bench-suite, summary -----------------------------------------------------------------
def _batch_arguments(p: argparse.ArgumentParser, *, workers_default: int | None) -> None:
    p.add_argument("--out", required=True, metavar="CSV", help="results CSV (appended; resumable)")
    p.add_argument("--seeds", default="0", help="seeds, e.g. 0-4 or 0,3,7 (default 0)")
    p.add_argument(
        "--set",
        dest="settings",
        action="append",
        metavar="KEY=VALUE[,KEY=VALUE]",
        help="one setting, e.g. planner.particles=60,planner.method=joint; repeat for a sweep",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_whole(1),
        default=workers_default,
        help="local worker processes (default: %s)"
        % ("the number of CPUs" if workers_default is None else workers_default),
    )
    where.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="use a running Dask scheduler"
    )
    p.add_argument("--results-dir", metavar="DIR", help="write each plan's result JSON here")
    p.add_argument(
        "--task-timeout",
        type=_number(True),
        metavar="S",
        help="abandon a task after S s (default: 3 x time limit + 30 s; none without a limit)",
    )


def _run_batch_command(args: argparse.Namespace, paths: list[str], time_limit: float | None) -> int:
    from fleetplan.batch.runner import (
        BatchError,
        parse_seeds,
        run_batch,
        summarise_rows,
        summary_table,
    )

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
        from rich.console import Console

        console = Console(highlight=False, soft_wrap=True)
        console.print(summary_table(summarise_rows(rows), title=f"{args.out}: {len(rows)} tasks"))
        if failed:
            console.print(f"{failed} task(s) failed; see the error column of {args.out}")
    return EXIT_INFEASIBLE if failed else EXIT_OK


def cmd_batch(args: argparse.Namespace) -> int:
    return _run_batch_command(args, args.paths, args.time_limit)


def cmd_bench_suite(args: argparse.Namespace) -> int:
    if not Path(args.dir).is_dir():
        raise InputError(f"{args.dir}: not a directory")
    return _run_batch_command(args, [args.dir], args.time_limit)


def cmd_summary(args: argparse.Namespace) -> int:
    from fleetplan.batch.runner import (
        BatchError,
        read_rows,
        save_summary_plot,
        summarise_rows,
        summary_table,
    )

    try:
        rows = read_rows(args.csv)
        if args.plot:
            if Path(args.plot).is_dir():
                raise InputError(f"--plot {args.plot}: is a directory, expected a PNG file path")
            png = save_summary_plot(args.csv, args.plot)
    except BatchError as exc:
        raise InputError(str(exc)) from None
    if not args.quiet:
        from rich.console import Console

        console = Console(highlight=False, soft_wrap=True)
        console.print(summary_table(summarise_rows(rows), title=f"{args.csv}: {len(rows)} rows"))
        if args.plot:
            console.print(f"wrote {png}")
    return EXIT_OK


# -- registration --------------------------------------------------------------------------------
def _add_convert(add: AddCommand) -> None:
    p = add("convert", cmd_convert, "convert a CL-CBS benchmark instance into a fleetplan scenario")
    p.add_argument("instance", help="CL-CBS instance YAML")
    p.add_argument("-o", "--out", required=True, metavar="FILE", help="scenario YAML (or .json)")
    clcbs_options(p)


def _add_export_schedule(add: AddCommand) -> None:
    p = add(
        "export-schedule",
        cmd_export_schedule,
        "write a result as a CL-CBS-style schedule YAML (yaw = -heading)",
    )
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="FILE")
    p.add_argument(
        "--rate",
        type=_number(True),
        default=10.0,
        metavar="HZ",
        help="samples per second at most (default 10)",
    )
    clcbs_options(p)


def _add_batch(add: AddCommand) -> None:
    p = add("batch", cmd_batch, "plan many scenarios x seeds x settings on Dask, into a CSV")
    p.add_argument("paths", nargs="+", metavar="SCENARIO_OR_DIR")
    _batch_arguments(p, workers_default=None)
    p.add_argument(
        "--time-limit", type=_number(True), metavar="S", help="planner time limit per task, s"
    )


def _add_bench_suite(add: AddCommand) -> None:
    p = add(
        "bench-suite",
        cmd_bench_suite,
        "run a benchmark folder (e.g. CL-CBS) and summarise it per set",
    )
    p.add_argument("dir")
    _batch_arguments(p, workers_default=1)
    p.add_argument(
        "--time-limit",
        type=_number(True),
        default=60.0,
        metavar="S",
        help="per task, s (default 60)",
    )


def _add_summary(add: AddCommand) -> None:
    p = add("summary", cmd_summary, "summarise a batch CSV per set; optionally plot it")
    p.add_argument("csv")
    p.add_argument("--plot", metavar="PNG", help="write a bar/box plot")


COMMANDS: list[Callable[[AddCommand], None]] = [
    _add_convert,
    _add_export_schedule,
    _add_batch,
    _add_bench_suite,
    _add_summary,
]
