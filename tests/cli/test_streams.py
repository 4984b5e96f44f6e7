"""stdout and stderr: ``plan --out -`` (the result is all there is on stdout), broken pipes ended
quietly as Unix tools do, and the global options before or after the command."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest
from cli.cli_checks import ENV, FLEETPLAN, assert_verified, fleetplan_run, no_stray_files
from conftest import PAPER

from fleetplan.cli.errors import EXIT_BROKEN_PIPE
from fleetplan.model.result import RESULT_FORMAT, Plan


# -- plan --out - ------------------------------------------------------------------------------
def test_plan_out_dash_writes_only_the_result_on_stdout(
    tiny_scenario_file: Path, tmp_path: Path
) -> None:
    csv = tmp_path / "r.csv"
    proc = fleetplan_run("plan", tiny_scenario_file, "--out", "-", "--csv", csv, "-v")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)  # nothing but the document
    assert data["format"] == RESULT_FORMAT and data["scenario"] == "tiny"
    assert data["feasible"] is True
    # The table and every message went to stderr instead.
    assert "makespan" in proc.stderr and "wrote the result to stdout" in proc.stderr
    assert "INFO fleetplan" in proc.stderr
    assert not (tmp_path / "-").exists()
    no_stray_files(tmp_path, {"tiny.yaml", "r.csv"})
    # The document is a result like any other: write it out and judge it.
    out = tmp_path / "r.json"
    out.write_text(proc.stdout, encoding="utf-8")
    assert assert_verified(tiny_scenario_file, out).ok
    plan = Plan.from_dict(data)
    assert csv.read_text(encoding="utf-8").count("\n") == 1 + sum(
        len(v.samples.t) for v in plan.vehicles
    )


def test_plan_out_dash_quiet_and_csv_dash(tiny_scenario_file: Path, run_cli: Any) -> None:
    res = run_cli("plan", tiny_scenario_file, "--out", "-", "-q")
    assert res.code == 0 and res.err == ""
    assert json.loads(res.out)["scenario"] == "tiny"
    res = run_cli("plan", tiny_scenario_file, "--out", "-", "--csv", "-")
    assert res.code == 2 and res.out == ""
    assert "--csv -" in res.err


# -- broken pipes ------------------------------------------------------------------------------
def run_into_closed_pipe(*argv: object, unbuffered: bool) -> subprocess.CompletedProcess[str]:
    """The script with stdout a pipe whose reader has already gone (as ``| head`` leaves it)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    env = dict(ENV)
    if not unbuffered:
        env.pop("PYTHONUNBUFFERED", None)  # then the output sits in a buffer until exit
    try:
        return subprocess.run(
            [str(FLEETPLAN), *map(str, argv)],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            timeout=120,
            check=False,
        )
    finally:
        os.close(write_end)


@pytest.fixture(scope="module")
def tiny_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    from conftest import TINY_YAML

    folder = tmp_path_factory.mktemp("pipes")
    scenario = folder / "tiny.yaml"
    scenario.write_text(TINY_YAML, encoding="utf-8")
    result = folder / "r.json"
    assert fleetplan_run("plan", scenario, "--out", result, "-q").returncode == 0
    return scenario, result


@pytest.mark.parametrize("unbuffered", [True, False])
def test_broken_pipe_is_quiet(
    tiny_plan: tuple[Path, Path], tmp_path: Path, unbuffered: bool
) -> None:
    scenario, result = tiny_plan
    runs = [
        ("verify", scenario, result),
        ("verify", scenario, result, "--json"),
        ("validate", scenario),
        ("plot", scenario, result, "-o", tmp_path / "figs"),
        ("plan", scenario, "--out", tmp_path / "r.json"),  # the table through rich
        ("plan", scenario, "--out", "-"),
        ("schema", "result"),
        ("--help",),
    ]
    for argv in runs:
        proc = run_into_closed_pipe(*argv, unbuffered=unbuffered)
        # Quiet, like `yes | head -1`: nothing on stderr, status 128 + SIGPIPE.
        assert (proc.returncode, proc.stderr) == (EXIT_BROKEN_PIPE, ""), argv


def test_verify_into_head_ends_quietly(tiny_plan: tuple[Path, Path]) -> None:
    """The real thing: ``fleetplan verify SC RES | head -1`` in a shell."""
    scenario, result = tiny_plan
    proc = subprocess.run(
        ["bash", "-c", f"set -o pipefail; '{FLEETPLAN}' verify '{scenario}' '{result}' | head -1"],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
        check=False,
    )
    assert proc.stdout.startswith("verify 'tiny'") and proc.stdout.count("\n") == 1
    assert proc.stderr == ""
    assert proc.returncode in (0, EXIT_BROKEN_PIPE)  # head may read it all before it exits


# -- global options anywhere -------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["-v", "validate", str(PAPER)],
        ["validate", str(PAPER), "-v"],
        ["validate", "-v", str(PAPER)],
        ["--verbose", "validate", str(PAPER)],
    ],
)
def test_verbose_before_or_after_the_command(argv: list[str], run_cli: Any) -> None:
    res = run_cli(*argv)
    assert res.code == 0, res.err
    assert "valid scenario" in res.out
    assert "INFO fleetplan.cli: scenario" in res.err


@pytest.mark.parametrize("argv", [["-q", "validate", str(PAPER)], ["validate", str(PAPER), "-q"]])
def test_quiet_before_or_after_the_command(argv: list[str], run_cli: Any) -> None:
    res = run_cli(*argv)
    assert (res.code, res.out, res.err) == (0, "", "")


def test_verbose_counts_add_up() -> None:
    from fleetplan.cli.parser import parse_arguments

    assert parse_arguments(["-v", "validate", "x", "-v"]).verbose == 2
    assert parse_arguments(["validate", "x"]).verbose == 0
    args = parse_arguments(["-q", "validate", "x"])
    assert args.quiet is True and not hasattr(args, "quiet_after_command")
