"""Exit codes, bad input, and how a failed command is reported: one line on stderr, never a
traceback unless ``-v`` asks for one.

Exit codes: :data:`EXIT_OK` 0 success; :data:`EXIT_INFEASIBLE` 1 no feasible plan found (the
best plan is still written), a verification failure or a failed batch task; :data:`EXIT_INPUT` 2
bad input (one ``error:`` line naming the field or file; nothing is written);
:data:`EXIT_INTERNAL` 3 internal error (a bug); :data:`EXIT_INTERRUPTED` 130 interrupted by
Ctrl-C; :data:`EXIT_BROKEN_PIPE` 141 our stdout was a pipe whose reader left
(``fleetplan verify ... | head -1``): nothing is printed, as for any Unix tool killed by SIGPIPE
(128 + 13).

Light (the standard library and :mod:`fleetplan.io.errors`): :mod:`fleetplan.cli.app` imports
this before it knows which command runs.
"""

from __future__ import annotations

import logging
import os
import select
import sys
from collections.abc import Callable

from fleetplan.io.errors import ResultError, ScenarioError

__all__ = [
    "EXIT_BROKEN_PIPE",
    "EXIT_INFEASIBLE",
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "InputError",
    "one_line",
    "run_guarded",
    "stdout_broken",
]

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: what a shell reports for `yes | head -1`

log = logging.getLogger("fleetplan.cli")


class InputError(Exception):
    """Bad input found by the CLI itself (arguments that argparse cannot check)."""


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` with every run of whitespace (newlines too) made one space."""
    return " ".join(str(exc).split())


def run_guarded(command: Callable[[], int], *, verbose: int) -> int:
    """Run ``command`` and turn what it raises into an exit code and one line on stderr.

    :class:`InputError` and the library's :class:`~fleetplan.io.errors.ScenarioError` and
    :class:`~fleetplan.io.errors.ResultError` are bad input (2), Ctrl-C is 130, a broken pipe
    on our own stdout (``fleetplan ... | head``) ends quietly (141, nothing printed), an
    unwritable file is bad input (2), anything else is a bug (3; ``verbose`` > 0 logs its
    traceback). stdout is flushed here, so that a reader that left is noticed now rather than
    by the interpreter's last flush (which would print a traceback-like warning).
    """
    try:
        code = int(command())
        sys.stdout.flush()
        return code
    except (ScenarioError, ResultError, InputError) as exc:
        # Plain text: scenario messages hold brackets ("[0, 0, 10, 10]") that markup would eat.
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError as exc:
        return _broken_pipe(exc)
    except OSError as exc:  # a file that cannot be written (disk full, permissions, ...)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # a bug: say so plainly, show the traceback only when asked
        if verbose:
            log.exception("internal error")
        print(
            f"fleetplan: internal error: {type(exc).__name__}: {one_line(exc)} "
            "(please report it; run with -v for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _broken_pipe(exc: BrokenPipeError) -> int:
    """Output piped into e.g. ``head`` is not an error of ours; any other pipe is."""
    if not stdout_broken():
        # Some other pipe (a Dask connection, a subprocess): a real failure.
        print(f"fleetplan: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    _silence_stdout()
    return EXIT_BROKEN_PIPE


def stdout_broken() -> bool:
    """Whether our own standard output is a pipe whose reader has gone.

    Flushing tells when output is still buffered; when it is not (the failed write emptied the
    buffer, or rich wrote unbuffered), poll(2) does: a pipe without readers reports POLLERR on
    its write end.
    """
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        return True
    except (OSError, ValueError, AttributeError):
        return False
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (OSError, ValueError, AttributeError):  # no fd (captured), or no poll (Windows)
        return False


def _silence_stdout() -> None:
    """After a broken pipe, point stdout at /dev/null so the interpreter's final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
