"""``fleetplan plan``: the result file (one time grid, standard JSON, readable by others), the CSV,
the table, the figures, infeasible and interrupted plans, and outputs checked before any work.
Every plan written here is checked again by the independent judge (``fleetplan.verify``)."""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli.cli_checks import (
    ENV,
    FLEETPLAN,
    assert_verified,
    interrupt_plan,
    no_stray_files,
    one_error_line,
    write_yaml,
)
from conftest import PAPER, TINY_YAML


# -- the paper scenario ------------------------------------------------------------------------
def test_plan_paper_writes_result_and_prints_table(paper_run: dict[str, Any]) -> None:
    proc = paper_run["proc"]
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    data = json.loads(paper_run["out"].read_text(encoding="utf-8"))
    assert data["format"] == "fleetplan.result/2"
    assert data["scenario"] == "paper-three-vehicles"
    assert data["feasible"] is True
    assert data["violations"] == []
    assert 0 < data["makespan"] <= 2.35
    ids = [v["id"] for v in data["vehicles"]]
    assert ids == ["v1", "v2", "v3"]
    # One uniform time grid from 0 to the makespan, shared by every vehicle.
    grids = [v["samples"]["t"] for v in data["vehicles"]]
    assert all(g == grids[0] for g in grids)
    t = grids[0]
    assert t[0] == 0.0 and math.isclose(t[-1], data["makespan"], rel_tol=1e-12, abs_tol=1e-12)
    steps = [b - a for a, b in itertools.pairwise(t)]
    assert max(steps) - min(steps) < 1e-9 and max(steps) <= 0.01 + 1e-12
    for v in data["vehicles"]:
        assert v["finish_time"] <= data["makespan"] + 1e-12
        assert {len(col) for col in v["samples"].values()} == {len(t)}
    # The table: a row per vehicle, the makespan, where the result went.
    for vid in ids:
        assert vid in proc.stdout
    assert f"makespan {data['makespan']:.3f} s" in proc.stdout
    assert "feasible" in proc.stdout and "NOT feasible" not in proc.stdout
    assert f"wrote {paper_run['out']}" in proc.stdout
    # Not a terminal: no live progress (no cursor movement or carriage returns).
    assert "\x1b[" not in proc.stdout and "\r" not in proc.stdout
    assert assert_verified(PAPER, paper_run["out"]).ok


def test_plan_csv(paper_run: dict[str, Any]) -> None:
    data = json.loads(paper_run["out"].read_text(encoding="utf-8"))
    lines = paper_run["csv"].read_text(encoding="utf-8").splitlines()
    assert lines[0] == "vehicle,t,x,y,heading,v,a_t,a_r"
    rows = [line.split(",") for line in lines[1:]]
    k = len(data["vehicles"][0]["samples"]["t"])
    assert len(rows) == len(data["vehicles"]) * k
    for i, vehicle in enumerate(data["vehicles"]):
        block = rows[i * k : (i + 1) * k]
        assert {r[0] for r in block} == {vehicle["id"]}
        for col, name in enumerate(("t", "x", "y", "heading", "v", "a_t", "a_r"), start=1):
            values = [float(r[col]) for r in block]
            assert values == pytest.approx(vehicle["samples"][name], rel=1e-8, abs=1e-8)


def test_plan_result_json_is_standard_for_a_feasible_plan(paper_run: dict[str, Any]) -> None:
    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    json.loads(paper_run["out"].read_text(encoding="utf-8"), parse_constant=refuse)


def test_result_file_is_readable_by_others(paper_run: dict[str, Any]) -> None:
    mode = paper_run["out"].stat().st_mode & 0o777
    assert mode & 0o644 == 0o644, oct(mode)  # not mkstemp's private 0600


# -- figures, infeasible, interrupted, atomic --------------------------------------------------
def test_plan_plots_writes_pngs(tiny_scenario_file: Path, run_cli: Any, tmp_path: Path) -> None:
    figs = tmp_path / "figs"
    res = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "--plots", figs, "-q")
    assert res.code == 0, res.err
    pngs = sorted(p.name for p in figs.iterdir())
    assert "paths.png" in pngs and len(pngs) >= 4
    for name in pngs:
        assert (figs / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert_verified(tiny_scenario_file, tmp_path / "r.json")


def corridor_swap(tmp_path: Path) -> Path:
    """Two vehicles swap ends of a 1 m wide corridor but must stay 1.5 m apart: impossible."""
    return write_yaml(
        tmp_path / "corridor.yaml",
        {
            "name": "corridor-swap",
            "workspace": [0.0, 0.0, 10.0, 1.0],
            "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
            "min_separation": 1.5,
            "vehicles": [
                {"id": "a", "start": [1.0, 0.5, 0.0], "goal": [9.0, 0.5, 0.0]},
                {"id": "b", "start": [9.0, 0.5, math.pi], "goal": [1.0, 0.5, math.pi]},
            ],
            "planner": {"seed": 0, "particles": 6, "iterations": 5},
        },
    )


def test_infeasible_plan_exits_1_and_still_writes_the_plan(tmp_path: Path, run_cli: Any) -> None:
    out = tmp_path / "r.json"
    scenario = corridor_swap(tmp_path)
    res = run_cli("plan", scenario, "--out", out)
    assert res.code == 1, res.err
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["feasible"] is False
    assert data["violations"], "an infeasible plan must say what is broken"
    assert {"separation"} <= {v["kind"] for v in data["violations"]}
    assert all(set(v["vehicles"]) <= {"a", "b"} for v in data["violations"])
    assert "NOT feasible" in res.out and "constraints broken" in res.out
    assert "Traceback" not in res.err
    assert "binding constraint: " in res.err and "feasible without the workspace" in res.err
    assert "separation" in {c.name for c in assert_verified(scenario, out).violations}


def u_turn(tmp_path: Path) -> Path:
    """Goal 1 m to the left, facing back, with curvature_max 0.5 1/m (turning radius 2 m), in a
    workspace 3 m wide: no loop of radius 2 m fits (a car route would otherwise find one)."""
    return write_yaml(
        tmp_path / "u-turn.yaml",
        {
            "name": "tight-u-turn",
            "workspace": [-1.5, -1.0, 1.5, 2.0],
            "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0, "curvature_max": 0.5},
            "vehicles": [{"id": "a", "start": [0.0, 0.0, 0.0], "goal": [0.0, 1.0, math.pi]}],
            "planner": {"seed": 0, "particles": 6, "iterations": 5},
        },
    )


def test_curvature_infeasible_plan_exits_1(tmp_path: Path, run_cli: Any) -> None:
    out = tmp_path / "r.json"
    scenario = u_turn(tmp_path)
    res = run_cli("plan", scenario, "--out", out)
    assert res.code == 1, res.err
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["feasible"] is False
    assert [v["kind"] for v in data["violations"]] == ["curvature"]
    assert not assert_verified(scenario, out).ok


def test_infeasible_result_json_is_standard(tmp_path: Path, run_cli: Any) -> None:
    out = tmp_path / "r.json"
    scenario = u_turn(tmp_path)
    assert run_cli("plan", scenario, "--out", out).code == 1
    assert_verified(scenario, out)

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    json.loads(out.read_text(encoding="utf-8"), parse_constant=refuse)


def test_single_vehicle_result_json_is_standard(tmp_path: Path, run_cli: Any) -> None:
    doc = yaml.safe_load(TINY_YAML)
    doc["vehicles"] = doc["vehicles"][:1]
    out = tmp_path / "r.json"
    scenario = write_yaml(tmp_path / "one.yaml", doc)
    assert run_cli("plan", scenario, "--out", out).code == 0
    assert assert_verified(scenario, out).ok

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    json.loads(out.read_text(encoding="utf-8"), parse_constant=refuse)


def test_ctrl_c_writes_best_plan_and_exits_130(tmp_path: Path) -> None:
    doc = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    doc["planner"] = {"seed": 0, "particles": 30, "iterations": 100000}
    scenario = write_yaml(tmp_path / "long.yaml", doc)
    out = tmp_path / "long.json"
    out.write_text("old result\n", encoding="utf-8")

    def still_old() -> None:
        assert out.read_text(encoding="utf-8") == "old result\n"  # replaced only when complete

    code, stdout, stderr, stopped_after = interrupt_plan(scenario, out, 1.5, still_old)
    assert code == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stderr
    assert stopped_after < 20
    assert "stopping, writing the best plan so far" in stderr  # not only a -v log line
    data = json.loads(out.read_text(encoding="utf-8"))  # complete, valid JSON
    assert data["format"] == "fleetplan.result/2"
    assert isinstance(data["feasible"], bool)
    assert data["planner"]["stopped_early"] is True
    assert data["makespan"] > 0 and len(data["vehicles"]) == 3
    assert "wrote" in stdout
    no_stray_files(tmp_path, {"long.yaml", "long.json"})
    assert_verified(scenario, out)  # the best plan so far, feasible or not, says which


def test_bad_input_leaves_existing_result_intact(tmp_path: Path, run_cli: Any) -> None:
    out = tmp_path / "r.json"
    out.write_bytes(b'{"previous": "result"}')
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY_YAML.replace("v_max: 1.0", "v_max: -1.0"), encoding="utf-8")
    res = run_cli("plan", bad, "--out", out, "--csv", tmp_path / "r.csv")
    assert res.code == 2
    assert "limits.v_max" in one_error_line(res.err)
    assert out.read_bytes() == b'{"previous": "result"}'
    no_stray_files(tmp_path, {"r.json", "bad.yaml"})


def test_failed_write_leaves_existing_result_intact(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that fails at the last step (the rename) keeps the old file and no temp file."""
    import fleetplan.model.result

    out = tmp_path / "r.json"
    out.write_bytes(b"old")

    def refuse(src: Any, dst: Any) -> None:
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(fleetplan.model.result.os, "replace", refuse)
    res = run_cli("plan", tiny_scenario_file, "--out", out)
    assert res.code == 2
    assert "Permission denied" in one_error_line(res.err)
    assert out.read_bytes() == b"old"
    no_stray_files(tmp_path, {"r.json", "tiny.yaml"})


def test_output_paths_are_checked_before_planning(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("x", encoding="utf-8")
    for argv, field in (
        (["--out", blocker / "r.json"], "--out"),  # the parent is a file
        (["--out", tmp_path], "--out"),  # a directory
        (["--out", tiny_scenario_file], "--out"),  # would overwrite the scenario
        (["--out", tmp_path / "r.json", "--csv", tmp_path / "r.json"], "--csv"),
        (["--out", tmp_path / "r.json", "--plots", blocker], "--plots"),
    ):
        res = run_cli("plan", tiny_scenario_file, *argv)
        assert res.code == 2, (argv, res.err)
        assert field in one_error_line(res.err)
    assert tiny_scenario_file.read_text(encoding="utf-8") == TINY_YAML
    no_stray_files(tmp_path, {"a-file", "tiny.yaml"})


# -- logging, quiet, progress ------------------------------------------------------------------
def test_verbose_shows_log_lines(tiny_scenario_file: Path, run_cli: Any, tmp_path: Path) -> None:
    import logging

    res = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "-v")
    assert res.code == 0
    info = [line for line in res.err.splitlines() if line.startswith("INFO fleetplan")]
    assert any("planning:" in line for line in info), res.err
    assert any("wrote" in line for line in info), res.err
    assert assert_verified(tiny_scenario_file, tmp_path / "r.json").ok
    quiet = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json")
    assert quiet.code == 0 and quiet.err == ""
    # main() leaves the library logger as it found it: only the package's NullHandler.
    handlers = logging.getLogger("fleetplan").handlers
    assert [type(h) for h in handlers] == [logging.NullHandler]


def test_progress_is_live_in_a_terminal(tmp_path: Path) -> None:
    import pty

    doc = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    doc["planner"] = {"seed": 0, "particles": 30, "iterations": 300}
    scenario = write_yaml(tmp_path / "s.yaml", doc)
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [str(FLEETPLAN), "plan", str(scenario), "--out", str(tmp_path / "r.json")],
        stdout=slave,
        stderr=subprocess.PIPE,
        env={**ENV, "TERM": "xterm"},
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert proc.wait(timeout=120) == 0
    screen = b"".join(chunks).decode("utf-8", "replace")
    assert "joint" in screen and "best" in screen, screen[:2000]
    assert assert_verified(scenario, tmp_path / "r.json").ok
    # --quiet: nothing at all, even on a terminal.
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [str(FLEETPLAN), "plan", str(scenario), "--out", str(tmp_path / "r.json"), "-q"],
        stdout=slave,
        stderr=subprocess.PIPE,
        env={**ENV, "TERM": "xterm"},
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert proc.wait(timeout=120) == 0
    assert b"".join(chunks) == b""


# -- Ctrl-C at the default verbosity, and during the write ---------------------------------------
#: ``fleetplan plan`` in a subprocess whose planner (or writer) first sends the process itself
#: SIGINT: real signals through the real handler, at a known moment.
SIGNALLED = """
import os, signal, sys
import fleetplan.planner
from fleetplan.cli import plan as cli_plan
from fleetplan.cli.app import main

where, presses = sys.argv[1], int(sys.argv[2])

def press():
    for _ in range(presses):
        os.kill(os.getpid(), signal.SIGINT)

def wrap(real):
    def wrapped(*args, **kwargs):
        press()
        return real(*args, **kwargs)
    return wrapped

if where == "search":
    fleetplan.planner.plan = wrap(fleetplan.planner.plan)
else:
    cli_plan.write_result = wrap(cli_plan.write_result)
sys.exit(main(sys.argv[3:]))
"""


def signalled(where: str, presses: int, *argv: object) -> subprocess.CompletedProcess[str]:
    import sys

    return subprocess.run(
        [sys.executable, "-c", SIGNALLED, where, str(presses), "plan", *map(str, argv)],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
        check=False,
    )


def long_scenario(tmp_path: Path) -> Path:
    """Four generated vehicles crossing, and a search far longer than any test waits."""
    proc = subprocess.run(
        [str(FLEETPLAN), "generate", "crossing", "-n", "4", "-o", str(tmp_path / "g.yaml"), "-q"],
        check=True,
        env=ENV,
        timeout=60,
    )
    assert proc.returncode == 0
    doc = yaml.safe_load((tmp_path / "g.yaml").read_text(encoding="utf-8"))
    doc["planner"] = {"seed": 0, "particles": 30, "iterations": 100000}
    return write_yaml(tmp_path / "long.yaml", doc)


def test_first_ctrl_c_says_so_at_the_default_verbosity(tmp_path: Path) -> None:
    scenario = long_scenario(tmp_path)
    out = tmp_path / "r.json"
    start = time.perf_counter()
    proc = signalled("search", 1, scenario, "--out", out)
    assert time.perf_counter() - start < 60
    assert proc.returncode == 130, proc.stderr
    lines = proc.stderr.splitlines()
    assert lines[0].startswith("stopping, writing the best plan so far"), proc.stderr
    assert "interrupted: wrote the best plan found so far" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert json.loads(out.read_text(encoding="utf-8"))["planner"]["stopped_early"] is True
    assert_verified(scenario, out)


def test_a_second_ctrl_c_during_the_write_still_writes_a_complete_file(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    csv = tmp_path / "r.csv"
    out.write_text("old result\n", encoding="utf-8")
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text(TINY_YAML, encoding="utf-8")
    # The search was stopped by a first Ctrl-C; a second one comes as the writing starts.
    proc = signalled("write", 1, tiny, "--out", out, "--csv", csv)
    assert proc.returncode == 130, proc.stderr
    assert "still writing the plan" in proc.stderr and "Traceback" not in proc.stderr
    data = json.loads(out.read_text(encoding="utf-8"))  # the new plan, complete
    assert data["scenario"] == "tiny"
    assert assert_verified(tiny, out).ok
    no_stray_files(tmp_path, {"tiny.yaml", "r.json", "r.csv"})
    # Two more during the write abort it: the old files stay whole, still exit 130.
    before = (out.read_bytes(), csv.read_bytes())
    proc = signalled("write", 2, tiny, "--out", out, "--csv", csv)
    assert proc.returncode == 130, proc.stderr
    assert "interrupted" in proc.stderr and "Traceback" not in proc.stderr
    assert (out.read_bytes(), csv.read_bytes()) == before
    no_stray_files(tmp_path, {"tiny.yaml", "r.json", "r.csv"})


def test_progress_counts_never_exceed_their_totals() -> None:
    """One stage name, several swarms (the 8, 20 and 40 iteration rounds of ``alone <id>``)."""
    from fleetplan.cli.plan import progress_reporter

    progress, report = progress_reporter(True)
    assert progress is not None and report is not None
    for total in (8, 20, 40):
        for k in range(1, total + 1):
            report("alone east", k, total, 3.0, True)
            task = progress.tasks[0]
            assert task.completed <= task.total, (k, total)
    assert len(progress.tasks) == 1 and progress.tasks[0].total == 40


def test_an_infeasible_plan_says_what_binds_and_what_would_free_it(
    tmp_path: Path, run_cli: Any
) -> None:
    out = tmp_path / "r.json"
    scenario = u_turn(tmp_path)
    res = run_cli("plan", scenario, "--out", out, "--time-limit", "2")
    assert res.code == 1
    lines = [line for line in res.err.splitlines() if line.startswith("binding constraint:")]
    assert len(lines) == 1, res.err
    assert lines[0].startswith("binding constraint: curvature")
    assert "feasible without curvature_max" in lines[0]  # a quick re-plan shows it
    quiet = run_cli("plan", scenario, "--out", out, "-q", "--time-limit", "2")
    assert (quiet.code, quiet.out, quiet.err) == (1, "", "")
