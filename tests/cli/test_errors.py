"""Exit codes and the one line a failed command prints (:func:`fleetplan.cli.errors.run_guarded`),
one exception kind at a time."""

from __future__ import annotations

import pytest

from fleetplan.cli import errors
from fleetplan.io.errors import ResultError, ScenarioError


def raising(exc: BaseException):
    def command() -> int:
        raise exc

    return command


@pytest.mark.parametrize(
    ("exc", "code", "line"),
    [
        (errors.InputError("--out x: is a directory"), 2, "error: --out x: is a directory"),
        (ScenarioError("limits.v_max", "must be > 0"), 2, "error: limits.v_max: must be > 0"),
        (ResultError("r.json: not\nJSON"), 2, "error: r.json: not JSON"),
        (KeyboardInterrupt(), 130, "interrupted"),
        (
            PermissionError(13, "Permission denied", "/x/r.json"),
            2,
            "error: /x/r.json: Permission denied",
        ),
        (OSError("disk full"), 2, "error: disk full"),
        (
            RuntimeError("boom\nagain"),
            3,
            (
                "fleetplan: internal error: RuntimeError: boom again (please report it; "
                "run with -v for the traceback)"
            ),
        ),
    ],
)
def test_exception_to_exit_code_and_one_line(
    exc: BaseException, code: int, line: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert errors.run_guarded(raising(exc), verbose=0) == code
    out, err = capsys.readouterr()
    assert out == "" and err == line + "\n"


def test_success_returns_the_command_code() -> None:
    assert errors.run_guarded(lambda: errors.EXIT_INFEASIBLE, verbose=0) == 1
    assert (errors.EXIT_OK, errors.EXIT_INPUT, errors.EXIT_INTERNAL) == (0, 2, 3)
    assert errors.EXIT_INTERRUPTED == 130


def test_one_line_joins_whitespace() -> None:
    assert errors.one_line(ValueError("a\n  b\tc ")) == "a b c"
