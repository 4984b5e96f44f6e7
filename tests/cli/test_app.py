"""``fleetplan`` as a whole (:mod:`fleetplan.cli.app`): dispatch to the command modules, exit
codes and one-line errors, ``--quiet``, ``python -m``, ``--help`` and how light start-up is."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from cli.cli_checks import ENV, assert_verified, fleetplan_run, one_error_line, python_m
from conftest import PAPER

COMMANDS = [
    "plan",
    "verify",
    "validate",
    "init",
    "plot",
    "animate",
    "convert",
    "export-schedule",
    "batch",
    "bench-suite",
    "summary",
    "generate",
    "export-ros",
    "schema",
]


def test_quiet_prints_nothing_on_success(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    out = tmp_path / "r.json"
    runs = [
        ("plan", tiny_scenario_file, "--out", out, "--csv", tmp_path / "r.csv"),
        ("verify", tiny_scenario_file, out),
        ("validate", tiny_scenario_file),
        ("init", tmp_path / "new.yaml"),
        ("plot", tiny_scenario_file, out, "-o", tmp_path / "figs"),
    ]
    for argv in runs:
        res = run_cli(*argv, "--quiet")
        assert (res.code, res.out, res.err) == (0, "", ""), argv
    assert assert_verified(tiny_scenario_file, out).ok


def test_subprocess_bad_input_exit_2_without_traceback(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    proc = fleetplan_run("plan", tmp_path / "missing.yaml", "--out", out)
    assert proc.returncode == 2
    assert "missing.yaml" in one_error_line(proc.stderr)
    assert proc.stdout == "" and not out.exists()
    proc = fleetplan_run("plan", PAPER, "--dt", "nan", "--out", out)
    assert proc.returncode == 2
    assert "--dt" in one_error_line(proc.stderr)
    proc = fleetplan_run("frobnicate")
    assert proc.returncode == 2
    assert "frobnicate" in one_error_line(proc.stderr)
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"name: [unclosed\n")
    proc = python_m("validate", bad)
    assert proc.returncode == 2
    assert "invalid YAML" in one_error_line(proc.stderr)
    assert not out.exists()


def test_python_m_runs_the_cli() -> None:
    proc = python_m("validate", PAPER)
    assert proc.returncode == 0, proc.stderr
    assert "valid scenario" in proc.stdout
    proc = python_m("generate", "swap", "-n", "3")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("name: swap-3")


def test_internal_error_is_one_line_and_exit_3(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fleetplan.planner

    def broken(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(fleetplan.planner, "plan", broken)
    out = tmp_path / "r.json"
    res = run_cli("plan", tiny_scenario_file, "--out", out)
    assert res.code == 3
    lines = res.err.strip().splitlines()
    assert len(lines) == 1 and "internal error: RuntimeError: boom second line" in lines[0]
    assert "Traceback" not in res.err
    assert not out.exists()
    res = run_cli("plan", tiny_scenario_file, "--out", out, "-v")
    assert res.code == 3
    assert "Traceback" in res.err  # asked for
    assert not out.exists()


def subcommands() -> list[str]:
    """The subcommands of a freshly built parser, in the order ``--help`` lists them."""
    from fleetplan.cli.parser import build_parser

    action = next(a for a in build_parser()._actions if a.dest == "command")
    return list(action.choices)


def test_main_can_run_twice_in_one_process(run_cli: Any) -> None:
    first = run_cli("validate", PAPER)
    second = run_cli("validate", PAPER)
    assert first.code == second.code == 0
    assert first.out == second.out
    # Every call builds a fresh parser: the same commands, none registered twice.
    assert subcommands() == subcommands() == COMMANDS


def test_help_of_every_subcommand(run_cli: Any) -> None:
    names = subcommands()
    assert names == COMMANDS
    res = run_cli("--help")
    assert res.code == 0 and "Exit codes" in res.out
    assert re.findall(r"^    (\S+)", res.out, flags=re.MULTILINE) == names  # in this order
    for name in names:
        res = run_cli(name, "--help")
        assert res.code == 0, name
        assert res.out.startswith(f"usage: fleetplan {name}"), name
        assert res.err == ""
    assert run_cli("--version").code == 0


PROBE = """
import sys, time
start = time.perf_counter()
import fleetplan.cli.app
heavy = [m for m in ("numpy", "matplotlib", "fleetplan.planner", "fleetplan.model.scenario",
                     "pydantic", "shapely", "rich") if m in sys.modules]
print(repr(heavy), time.perf_counter() - start)
"""


def test_importing_the_cli_is_light() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", PROBE],
        check=False,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )
    heavy, seconds = proc.stdout.split(" ", 1)[0], float(proc.stdout.rsplit(" ", 1)[1])
    assert heavy == "[]", proc.stdout
    assert seconds < 0.5  # measured ~0.03 s; generous for a loaded machine


def test_help_is_fast() -> None:
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        proc = fleetplan_run("--help", timeout=60)
        best = min(best, time.perf_counter() - start)
        assert proc.returncode == 0
    assert best < 1.0


def test_help_does_not_import_numpy() -> None:
    code = (
        "import sys\nfrom fleetplan.cli.app import main\nmain(['--help'])\n"
        "print('NUMPY' if 'numpy' in sys.modules else 'LIGHT', file=sys.stderr)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        check=False,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )
    assert proc.stderr.strip() == "LIGHT"


def test_broken_pipe_elsewhere_is_an_internal_error_and_keeps_stdout(
    monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A BrokenPipeError from another pipe (e.g. a Dask connection) is not `fleetplan ... | head`:
    it is reported (exit 3) and stdout is left alone, so the caller can still print."""
    from fleetplan.cli import app as cli
    from fleetplan.cli import verify

    def broken(args: object) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(verify, "cmd_validate", broken)
    code = cli.main(["validate", str(tmp_path / "x.yaml")])
    assert code == 3
    print("still here")
    out, err = capfd.readouterr()
    assert "still here" in out
    assert "internal error" in err
