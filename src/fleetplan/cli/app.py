"""The ``fleetplan`` command: parse, set up logging, run one command, return its exit code.

A thin shell over the library, one module per command or family of commands
(:mod:`~fleetplan.cli.plan`, :mod:`~fleetplan.cli.verify`, :mod:`~fleetplan.cli.init`,
:mod:`~fleetplan.cli.figures`, :mod:`~fleetplan.cli.clcbs`, :mod:`~fleetplan.cli.batch`,
:mod:`~fleetplan.cli.generate`, :mod:`~fleetplan.cli.ros`, :mod:`~fleetplan.cli.schema`), with
what they share in :mod:`~fleetplan.cli.inputs` (reading, output checks, consoles),
:mod:`~fleetplan.cli.outputs` (stdout, and the JSON and CSV replaced as a pair) and
:mod:`~fleetplan.cli.tables`. Each offers ``cmd_<name>(args) -> exit code`` functions. The
parser names the module and function of every subcommand, and :func:`main` imports that module
only when the command runs, so ``fleetplan --help`` is instant and imports no numpy.

Exit codes (:mod:`fleetplan.cli.errors`): 0 success; 1 no feasible plan found (the best plan is
still written) or a verification failure; 2 bad input (one ``error:`` line on stderr naming the
field or file; nothing is written); 3 internal error (a bug: please report it; ``-v`` shows the
traceback); 130 interrupted by Ctrl-C (``plan`` writes the best plan found so far, with
``feasible`` telling whether it is feasible); 141 stdout was a pipe whose reader left (as
``head`` does), ended quietly. Global options (``-v``, ``-q``) go before or after the command. ``-v`` shows the ``fleetplan`` library logger's
INFO messages (``-vv`` also DEBUG) on stderr.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import logging
import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from fleetplan.cli.errors import EXIT_INPUT, EXIT_OK, run_guarded, stdout_broken
from fleetplan.cli.parser import parse_arguments

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``fleetplan`` command; returns the exit code (never raises SystemExit)."""
    parsed: list[argparse.Namespace] = []
    # Guarded too: `fleetplan --help | head -1` is a broken pipe like any other.
    code = run_guarded(lambda: _parse(argv, parsed), verbose=0)
    if not parsed:
        return code
    args = parsed[0]
    with _logging_to_stderr(args.verbose):
        return run_guarded(lambda: _dispatch(args), verbose=args.verbose)


def _parse(argv: Sequence[str] | None, parsed: list[argparse.Namespace]) -> int:
    """Append the parsed arguments to ``parsed``; or return the exit code of ``--help``,
    ``--version`` or a bad argument (argparse has already printed what it had to say)."""
    try:
        parsed.append(parse_arguments(argv))
    except SystemExit as exc:
        if stdout_broken():  # argparse swallows the error of printing --help into a dead pipe
            raise BrokenPipeError(errno.EPIPE, os.strerror(errno.EPIPE)) from None
        if isinstance(exc.code, int):
            return exc.code
        return EXIT_OK if exc.code is None else EXIT_INPUT
    return EXIT_OK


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
