"""What the commands read and where they write: scenario and result files, and output paths
checked before any work (bad ones are an :class:`~fleetplan.cli.errors.InputError`)."""

from __future__ import annotations

import argparse
import errno
import importlib.util
import logging
import os
from pathlib import Path

from rich.console import Console

from fleetplan.cli.errors import InputError
from fleetplan.cli.outputs import finish_pending
from fleetplan.cli.parser import clcbs_kwargs
from fleetplan.model.result import Plan, load_result
from fleetplan.model.scenario import Scenario, ScenarioError

__all__ = [
    "PipeConsole",
    "check_matching",
    "check_writable",
    "console",
    "load_plan",
    "load_scenario",
    "need_matplotlib",
    "same_file",
]

log = logging.getLogger("fleetplan.cli")


class PipeConsole(Console):
    """A rich console whose broken pipe is a :class:`BrokenPipeError` like any other write's.

    rich's own handler exits with status 1 (SystemExit); raising lets
    :func:`~fleetplan.cli.errors.run_guarded` end every command the same quiet way.
    """

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise BrokenPipeError(errno.EPIPE, os.strerror(errno.EPIPE))


def console(stderr: bool = False, width: int | None = None) -> Console:
    """A rich console that prints text as given (no highlighting, no hard wrapping); ``width``
    overrides the terminal's (or ``COLUMNS``) width."""
    return PipeConsole(stderr=stderr, highlight=False, soft_wrap=True, width=width)


def load_scenario(path: str, args: argparse.Namespace | None = None) -> Scenario:
    """The scenario file at ``path``; a CL-CBS instance converted with the CL-CBS options in
    ``args`` (:func:`~fleetplan.cli.parser.clcbs_options`), which are bad input for another
    file, as is a bad option value."""
    try:
        sc = Scenario.from_file(path, **(clcbs_kwargs(args) if args is not None else {}))
    except ScenarioError:
        raise
    except ValueError as exc:  # a bad option value
        raise InputError(str(exc)) from None
    log.info(
        "scenario %r from %s: %d vehicles, %d obstacles",
        sc.name,
        path,
        len(sc.vehicles),
        len(sc.obstacles),
    )
    return sc


def load_plan(path: str) -> Plan:
    """The result file at ``path`` (a pair of JSON and CSV whose writer was killed halfway is
    completed first, see :mod:`fleetplan.cli.outputs`)."""
    finish_pending(path)
    plan = load_result(path)
    log.info("result %s: scenario %r, %d vehicles", path, plan.scenario, len(plan.vehicles))
    return plan


def check_matching(sc: Scenario, plan: Plan, result_path: str) -> None:
    """A result drawn against another scenario is bad input, not a crash of the plotting code."""
    ids = [v.id for v in plan.vehicles]
    if sorted(ids) != sorted(sc.ids):
        raise InputError(
            f"{result_path}: vehicles {', '.join(ids) or '(none)'} do not match the scenario's "
            f"{', '.join(sc.ids)}"
        )


def check_writable(path: str, what: str, *, directory: bool = False) -> None:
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


def same_file(a: str, b: str) -> bool:
    """Whether ``a`` and ``b`` name the same file (False when either cannot be resolved)."""
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError, ValueError):
        return False


def need_matplotlib() -> None:
    """Figures are an optional extra: say how to install it instead of failing on import."""
    if importlib.util.find_spec("matplotlib") is None:
        raise InputError("figures need matplotlib: pip install 'fleetplan[plot]'")
