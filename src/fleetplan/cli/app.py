"""The ``fleetplan`` command: parse, set up logging, run one command, return its exit code.

A thin shell over the library, one module per command or family of commands
(:mod:`~fleetplan.cli.plan`, :mod:`~fleetplan.cli.verify`, :mod:`~fleetplan.cli.init`,
:mod:`~fleetplan.cli.figures`, :mod:`~fleetplan.cli.clcbs`, :mod:`~fleetplan.cli.batch`,
:mod:`~fleetplan.cli.generate`). Each offers ``cmd_<name>(args) -> exit code`` functions. The
parser names the module and function of every subcommand, and :func:`main` imports that module
only when the command runs, so ``fleetplan --help`` is instant and imports no numpy.

Exit codes (:mod:`fleetplan.cli.errors`): 0 success; 1 no feasible plan found (the best plan is
still written) or a verification failure; 2 bad input (one ``error:`` line on stderr naming the
field or file; nothing is written); 3 internal error (a bug: please report it; ``-v`` shows the
traceback); 130 interrupted by Ctrl-C (``plan`` writes the best plan found so far, with
``feasible`` telling whether it is feasible). ``-v`` shows the ``fleetplan`` library logger's
INFO messages (``-vv`` also DEBUG) on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from fleetplan.cli.errors import EXIT_INPUT, EXIT_OK, run_guarded
from fleetplan.cli.parser import build_parser

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``fleetplan`` command; returns the exit code (never raises SystemExit)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad argument (already reported)
        return (
            exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_INPUT)
        )
    with _logging_to_stderr(args.verbose):
        return run_guarded(lambda: _dispatch(args), verbose=args.verbose)


def _dispatch(args: argparse.Namespace) -> int:
    """Import the command's module (only now, see the module docstring) and run its handler."""
    module = importlib.import_module(args.command_module)
    return int(getattr(module, args.handler)(args))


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
