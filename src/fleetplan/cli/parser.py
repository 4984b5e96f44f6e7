"""The arguments of every ``fleetplan`` command (argparse only: building the parser imports no
numpy, no library module, so ``fleetplan --help`` is instant).

Each subcommand names the module and function that run it (``command_module``, ``handler``);
:func:`fleetplan.cli.app.main` imports that module only when the command runs.
:func:`clcbs_options` and :func:`clcbs_kwargs` are shared by every command that reads a scenario
file, and so a CL-CBS instance (``plan``, ``verify``, ``validate``, ``plot``, ``animate``,
``convert``, ``export-schedule``, ``export-ros``, ``batch``, ``bench-suite``): all of them convert
with the same options, and a plan made with some is verified with the same.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from fleetplan import __version__
from fleetplan.cli.errors import EXIT_INPUT

__all__ = [
    "CLCBS_NUMBERS",
    "LIMITS",
    "MAX_FILE_MB",
    "MAX_VEHICLES",
    "MIN_DT_S",
    "build_parser",
    "clcbs_kwargs",
    "clcbs_options",
    "non_negative_int",
    "number",
    "parse_arguments",
    "positive",
    "whole",
]

#: Smallest ``--dt`` (s): a finer grid only inflates the result file (and can exhaust memory).
MIN_DT_S = 1e-4

#: The library's caps, spelled out so that the parser stays light (a test checks they match
#: ``fleetplan.model.scenario.MAX_VEHICLES``, ``fleetplan.io.documents.MAX_DOCUMENT_BYTES`` and
#: ``fleetplan.model.consistency.SCENE_EXTENT_MAX_M``).
MAX_VEHICLES = 1000
MAX_FILE_MB = 20
MAX_EXTENT_M = 2000
LIMITS = (
    f"Limits: a scenario has at most {MAX_VEHICLES} vehicles, a scenario file is at most "
    f"{MAX_FILE_MB} MB, and the scene (starts, goals, workspace, obstacles) is at most "
    f"{MAX_EXTENT_M} m across; larger input is refused at once (exit 2)."
)

#: ``(flag, dest, convert_clcbs keyword, help)``; the defaults live in
#: ``fleetplan.io.clcbs.CLCBS_DEFAULTS``.
CLCBS_NUMBERS = (
    (
        "--radius",
        "clcbs_radius",
        "radius",
        (
            "every vehicle a disc of radius X m on its pose, with min_separation 2X, instead of "
            "CL-CBS's car (default: the car, footprint front 2, rear 1, width 2 m)"
        ),
    ),
    (
        "--min-separation",
        "clcbs_min_separation",
        "min_separation",
        (
            "least distance between two vehicles' poses, m (default: none, the bodies must not "
            "overlap; 2X with --radius X; 4.4721 with --clcbs-rule)"
        ),
    ),
    (
        "--obstacle-radius",
        "clcbs_obstacle_radius",
        "obstacle_radius",
        "obstacle radius, m (default 0.8; shrunk where a start or goal body is closer)",
    ),
    ("--v-max", "clcbs_v_max", "v_max", "speed limit, m/s (default 2)"),
    ("--a-t-max", "clcbs_a_t_max", "a_t_max", "tangential acceleration limit, m/s^2 (default 1)"),
    ("--a-r-max", "clcbs_a_r_max", "a_r_max", "radial acceleration limit, m/s^2 (default 1)"),
)

#: ``add(name, "module:function", help)`` creates one subcommand run by that function.
AddCommand = Callable[[str, str, str], argparse.ArgumentParser]


# -- argument types ----------------------------------------------------------------------------
def positive(kind: type = float, minimum: float | None = None) -> Callable[[str], Any]:
    """A finite number > 0 (and >= ``minimum`` if given)."""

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


def non_negative_int(text: str) -> int:
    """A whole number >= 0 (a seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def number(minimum_exclusive: bool) -> Callable[[str], float]:
    """A finite number > 0 (``minimum_exclusive``) or >= 0."""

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


def whole(minimum: int, maximum: int | None = None, why: str = "") -> Callable[[str], int]:
    """A whole number >= ``minimum`` (and <= ``maximum`` if given; ``why`` names that limit)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {text!r}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be <= {maximum}{why}, got {text!r}")
        return value

    return parse


# -- CL-CBS options, shared by every command that reads a scenario file -------------------------
def clcbs_options(parser: argparse.ArgumentParser) -> None:
    """Add the CL-CBS conversion options (``--radius`` ... ``--clcbs-rule``) to ``parser``.

    They default to "not given", so :func:`clcbs_kwargs` passes only what the user typed and
    :func:`fleetplan.io.clcbs.convert_clcbs` keeps the single definition of the defaults.
    """
    group = parser.add_argument_group(
        "CL-CBS instances",
        "how a CL-CBS instance becomes a scenario (an error for other files); a result is "
        "verified, drawn or exported with the options it was planned with",
    )
    for flag, dest, keyword, help_ in CLCBS_NUMBERS:
        zero_ok = keyword in ("radius", "min_separation")
        group.add_argument(flag, dest=dest, type=number(not zero_ok), metavar="X", help=help_)
    group.add_argument(
        "--turning-radius",
        dest="clcbs_turning_radius",
        type=number(True),
        metavar="M",
        help="minimum turning radius, m; curvature_max = 1/M (default 3)",
    )
    group.add_argument(
        "--no-reverse",
        dest="clcbs_no_reverse",
        action="store_true",
        help="forbid driving backwards (CL-CBS allows it)",
    )
    group.add_argument(
        "--clcbs-rule",
        dest="clcbs_rule",
        action="store_true",
        help="add CL-CBS's fast conflict rule: poses (rear axles) at least 4.4721 m apart, "
        "as min_separation (default: off, only the bodies must not overlap)",
    )


def clcbs_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The :func:`fleetplan.io.clcbs.convert_clcbs` keywords the user gave on the command line."""
    kwargs: dict[str, Any] = {}
    for _, dest, keyword, _ in CLCBS_NUMBERS:
        value = getattr(args, dest, None)
        if value is not None:
            kwargs[keyword] = value
    turning = getattr(args, "clcbs_turning_radius", None)
    if turning is not None:
        kwargs["curvature_max"] = 1.0 / turning
    if getattr(args, "clcbs_no_reverse", False):
        kwargs["allow_reverse"] = False
    if getattr(args, "clcbs_rule", False):
        kwargs["clcbs_rule"] = True
    return kwargs


# -- the commands ------------------------------------------------------------------------------
def _add_plan(add: AddCommand) -> None:
    p = add(
        "plan",
        "plan:cmd_plan",
        "plan a scenario (YAML/JSON, or a CL-CBS instance) and write the result",
    )
    p.epilog = (
        "A first Ctrl-C stops the search and writes the best plan found so far (exit 130). "
        "With --csv the JSON and the CSV are replaced together: both old or both new. " + LIMITS
    )
    p.add_argument("scenario")
    p.add_argument(
        "--out",
        default="result.json",
        help="result JSON (default: result.json); - writes it to stdout, and the table, "
        "progress and messages then go to stderr",
    )
    p.add_argument("--seed", type=non_negative_int, help="overrides planner.seed")
    p.add_argument(
        "--dt",
        type=positive(minimum=MIN_DT_S),
        default=0.01,
        help=f"sample spacing in s (default 0.01, at least {MIN_DT_S:g})",
    )
    p.add_argument("--plots", metavar="DIR", help="write the figures (PNG) to DIR")
    p.add_argument("--csv", metavar="FILE", help="write the samples as CSV")
    p.add_argument(
        "--method", choices=("auto", "joint", "prioritized"), help="overrides planner.method"
    )
    p.add_argument("--time-limit", type=positive(), help="stop the search after S seconds")
    clcbs_options(p)


def _add_verify(add: AddCommand) -> None:
    p = add("verify", "verify:cmd_verify", "check a result independently, from its samples alone")
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("--json", action="store_true", help="print the report as one JSON document")
    clcbs_options(p)


def _add_validate(add: AddCommand) -> None:
    p = add("validate", "verify:cmd_validate", "check a scenario file without planning")
    p.epilog = LIMITS
    p.add_argument("scenario")
    p.add_argument("--json", action="store_true", help="print the finding as one JSON document")
    clcbs_options(p)


def _add_init(add: AddCommand) -> None:
    p = add("init", "init:cmd_init", "write a commented template scenario")
    p.add_argument("file")
    p.add_argument("--force", action="store_true", help="replace an existing file")


def _add_plot(add: AddCommand) -> None:
    p = add("plot", "figures:cmd_plot", "draw the figures of a result")
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="DIR")
    clcbs_options(p)


def _add_animate(add: AddCommand) -> None:
    p = add("animate", "figures:cmd_animate", "animate a result as .gif, .mp4 or .html")
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="FILE")
    p.add_argument("--fps", type=positive(), default=20.0)
    p.add_argument("--speed", type=positive(), default=1.0, help="real-time factor")
    clcbs_options(p)


def _add_convert(add: AddCommand) -> None:
    p = add(
        "convert",
        "clcbs:cmd_convert",
        "convert a CL-CBS benchmark instance into a fleetplan scenario",
    )
    p.add_argument("instance", help="CL-CBS instance YAML")
    p.add_argument("-o", "--out", required=True, metavar="FILE", help="scenario YAML (or .json)")
    clcbs_options(p)


def _add_export_schedule(add: AddCommand) -> None:
    p = add(
        "export-schedule",
        "clcbs:cmd_export_schedule",
        "write a result as a CL-CBS-style schedule YAML (yaw = -heading)",
    )
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="FILE")
    p.add_argument(
        "--rate",
        type=number(True),
        default=10.0,
        metavar="HZ",
        help="samples per second at most (default 10)",
    )
    clcbs_options(p)


def _batch_arguments(p: argparse.ArgumentParser, *, workers_default: int | None) -> None:
    """The options ``batch`` and ``bench-suite`` share."""
    p.add_argument(
        "--out",
        required=True,
        metavar="CSV_OR_SQLITE",
        help="results CSV, or SQLite database if it ends in .sqlite, .sqlite3 or .db (appended; "
        "resumable; locked while a batch writes it); instances are recorded relative to the "
        "folder holding the paths given",
    )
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
        type=whole(1),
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
        type=number(True),
        metavar="S",
        help="abandon a task after S s (default: 3 x time limit + 30 s; none without a limit)",
    )


def _add_batch(add: AddCommand) -> None:
    p = add(
        "batch",
        "batch:cmd_batch",
        "plan many scenarios x seeds x settings on Dask, into a CSV or SQLite database",
    )
    p.add_argument("paths", nargs="+", metavar="SCENARIO_OR_DIR")
    _batch_arguments(p, workers_default=None)
    p.add_argument(
        "--time-limit", type=number(True), metavar="S", help="planner time limit per task, s"
    )
    clcbs_options(p)


def _add_bench_suite(add: AddCommand) -> None:
    p = add(
        "bench-suite",
        "batch:cmd_bench_suite",
        "run a benchmark folder (e.g. CL-CBS) and summarise it per set",
    )
    p.add_argument("dir")
    _batch_arguments(p, workers_default=1)
    p.add_argument(
        "--time-limit",
        type=number(True),
        default=60.0,
        metavar="S",
        help="per task, s (default 60)",
    )
    clcbs_options(p)


def _add_summary(add: AddCommand) -> None:
    p = add(
        "summary",
        "batch:cmd_summary",
        "summarise a batch CSV (or SQLite database) per set; optionally plot it",
    )
    p.add_argument("csv", metavar="CSV_OR_SQLITE")
    p.add_argument("--plot", metavar="PNG", help="write a bar/box plot")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON document")


def _add_generate(add: AddCommand) -> None:
    # The kinds of fleetplan.model.generate.KINDS, spelled out: the parser stays numpy-free.
    p = add(
        "generate", "generate:cmd_generate", "write a generated scenario (swap, crossing, random)"
    )
    p.epilog = LIMITS
    p.add_argument("kind", choices=("swap", "crossing", "random"))
    p.add_argument(
        "-n",
        "--vehicles",
        type=whole(1, MAX_VEHICLES, " (the vehicle limit of a scenario)"),
        required=True,
        help=f"how many vehicles, 1 to {MAX_VEHICLES}",
    )
    p.add_argument("-o", "--out", help="scenario file to write (default: print it)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--density", type=float, default=0.02, help="vehicles per m^2 (random)")
    p.add_argument("--obstacles", type=int, default=0, help="random circular obstacles (random)")
    p.add_argument("--radius", type=float, default=0.25, help="vehicle radius in m")


def _add_export_ros(add: AddCommand) -> None:
    p = add(
        "export-ros",
        "ros:cmd_export_ros",
        "write a result as a ROS 2 bag (MCAP storage) for RViz, Foxglove and ros2 bag play",
    )
    p.epilog = (
        "Per vehicle: one nav_msgs/msg/Path on /fleet/<id>/plan and the trajectory as "
        "geometry_msgs/msg/PoseStamped on /fleet/<id>/pose, frame map. A path ending in .mcap "
        "is one MCAP file, any other a rosbag2 folder. Needs the ros extra: "
        "pip install 'fleetplan[ros]'."
    )
    p.add_argument("scenario")
    p.add_argument("result")
    p.add_argument("-o", "--out", required=True, metavar="BAG", help="e.g. plan.mcap")
    p.add_argument(
        "--start-time",
        type=number(False),
        default=0.0,
        metavar="S",
        help="the stamp of t = 0, s since the epoch (default 0)",
    )
    clcbs_options(p)


def _add_schema(add: AddCommand) -> None:
    # The names of fleetplan.model.schemas.SCHEMA_NAMES, spelled out: the parser stays light.
    p = add("schema", "schema:cmd_schema", "print the JSON Schema of a scenario or result file")
    p.add_argument("name", choices=("scenario", "result"))


#: In the order ``fleetplan --help`` lists them.
COMMANDS: tuple[Callable[[AddCommand], None], ...] = (
    _add_plan,
    _add_verify,
    _add_validate,
    _add_init,
    _add_plot,
    _add_animate,
    _add_convert,
    _add_export_schedule,
    _add_batch,
    _add_bench_suite,
    _add_summary,
    _add_generate,
    _add_export_ros,
    _add_schema,
)


# -- the parser --------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block), like every other input error."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``fleetplan`` parser with every subcommand; a fresh one on every call."""
    parser = _Parser(
        prog="fleetplan",
        description="Collision-free paths and time-optimal trajectories for fleets of vehicles.",
        epilog=(
            "Global options -v and -q may come before or after the command. Exit codes: 0 ok, "
            "1 no feasible plan / verification failed, 2 bad input, 3 internal error, "
            "130 interrupted, 141 stdout closed by its reader (as with head). " + LIMITS
        ),
    )
    parser.add_argument("--version", action="version", version=f"fleetplan {__version__}")
    _global_options(parser, "")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(name: str, runner: str, help_: str) -> argparse.ArgumentParser:
        module, handler = runner.split(":")
        p = sub.add_parser(name, help=help_, description=help_)
        _global_options(p, AFTER)
        p.set_defaults(command_module=f"fleetplan.cli.{module}", handler=handler)
        return p

    for add_command in COMMANDS:
        add_command(add)
    return parser


#: The destination suffix of the global options given after the subcommand.
AFTER = "_after_command"


def _global_options(parser: argparse.ArgumentParser, suffix: str) -> None:
    """``-v`` and ``-q``, accepted before the subcommand and after it.

    argparse lets a subcommand's values overwrite the main parser's, so those given after the
    subcommand go to their own destinations (``suffix``) and :func:`parse_arguments` adds them
    up: ``fleetplan -v plan x -v`` is ``-vv``.
    """
    parser.add_argument(
        "-v",
        "--verbose",
        dest="verbose" + suffix,
        action="count",
        default=0,
        help="show the library's log messages (-vv: also debug messages)",
    )
    parser.add_argument(
        "-q", "--quiet", dest="quiet" + suffix, action="store_true", help="print nothing but errors"
    )


def parse_arguments(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The parsed command line, global options merged wherever they were given; raises
    SystemExit for ``--help``, ``--version`` and bad arguments (already reported)."""
    args = build_parser().parse_args(argv)
    after = vars(args)
    args.verbose += after.pop("verbose" + AFTER, 0)
    quiet_after = after.pop("quiet" + AFTER, False)
    args.quiet = bool(args.quiet or quiet_after)
    return args
