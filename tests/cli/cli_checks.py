"""What the CLI tests share: the installed script in a subprocess, scenario files, the checks of
a refused run, and the independent verification of every plan a test makes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

import fleetplan
from fleetplan.model.result import load_result

BIN = Path(sys.executable).parent
FLEETPLAN = BIN / "fleetplan"
ENV = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1", "PYTHONUNBUFFERED": "1"}


def fleetplan_run(
    *argv: object, timeout: float = 120, **kwargs: Any
) -> subprocess.CompletedProcess[str]:
    """The installed ``fleetplan`` script in a subprocess (stdout and stderr captured)."""
    return subprocess.run(
        [str(FLEETPLAN), *map(str, argv)],
        check=False,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
        **kwargs,
    )


def python_m(*argv: object) -> subprocess.CompletedProcess[str]:
    """``python -m fleetplan.cli ...`` in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "fleetplan.cli", *map(str, argv)],
        check=False,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )


def write_yaml(path: Path, doc: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def one_error_line(err: str) -> str:
    """stderr of a refused run: exactly one line, ``error: ...``, no traceback."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def no_stray_files(folder: Path, expected: set[str]) -> None:
    """Only ``expected`` in ``folder``: in particular no temporary file left by a failed write."""
    assert {p.name for p in folder.iterdir()} == expected


def assert_verified(scenario: Path, result: Path) -> fleetplan.VerifyReport:
    """The independent judge agrees with the result file: a plan marked feasible passes every
    check, one marked infeasible fails some."""
    plan = load_result(result)
    report = fleetplan.verify(fleetplan.Scenario.from_file(scenario), plan)
    assert report.ok is plan.feasible, report.summary()
    assert json.loads(result.read_text(encoding="utf-8"))["feasible"] is plan.feasible
    return report
