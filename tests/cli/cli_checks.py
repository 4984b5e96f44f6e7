"""What the CLI tests share: the installed script in a subprocess, scenario files, the checks of
a refused run, and the independent verification of every plan a test makes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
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


def interrupt_plan(
    scenario: Path, out: Path, after_s: float, before_signal: Callable[[], None] | None = None
) -> tuple[int, str, str, float]:
    """``fleetplan plan SCENARIO --out OUT -v`` in a subprocess, sent SIGINT ``after_s`` after it
    logs that the search starts (``before_signal()`` runs just before the signal, the process
    still running): its exit code, stdout, whole stderr, and the seconds from the signal to the
    exit."""
    proc = subprocess.Popen(
        [str(FLEETPLAN), "plan", str(scenario), "--out", str(out), "-v"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        seen = []
        for line in proc.stderr:  # type: ignore[union-attr]
            seen.append(line)
            if "planning:" in line:  # logged just before the search starts
                break
        time.sleep(after_s)
        assert proc.poll() is None, "the search should still be running: " + "".join(seen)
        if before_signal is not None:
            before_signal()
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
        after = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, stdout, "".join(seen) + stderr, after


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
