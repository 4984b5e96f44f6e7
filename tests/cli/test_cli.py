"""The ``fleetplan`` command: exit codes, files written (atomically), output, logging, speed.

Most tests run ``fleetplan.cli.app`` in-process (fixture ``run_cli``); a few run the installed
script in a subprocess to see real exit codes, signals and stderr.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import PAPER, TINY_YAML

BIN = Path(sys.executable).parent
FLEETPLAN = BIN / "fleetplan"
ENV = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1", "PYTHONUNBUFFERED": "1"}


def fleetplan(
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


# -- plan on the paper scenario ----------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """``fleetplan plan paper.yaml --out ... --csv ...`` once, in a subprocess."""
    folder = tmp_path_factory.mktemp("paper")
    out, csv = folder / "paper.json", folder / "paper.csv"
    proc = fleetplan("plan", PAPER, "--out", out, "--csv", csv)
    return {"proc": proc, "out": out, "csv": csv, "folder": folder}


def test_plan_paper_writes_result_and_prints_table(paper_run: dict[str, Any]) -> None:
    proc = paper_run["proc"]
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    data = json.loads(paper_run["out"].read_text(encoding="utf-8"))
    assert data["format"] == "fleetplan.model.result/1"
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


def test_verify_accepts_the_paper_plan(paper_run: dict[str, Any], run_cli: Any) -> None:
    res = run_cli("verify", PAPER, paper_run["out"])
    assert res.code == 0, res.out
    assert "result: OK" in res.out


def test_verify_fails_a_tampered_plan(
    paper_run: dict[str, Any], run_cli: Any, tmp_path: Path
) -> None:
    data = json.loads(paper_run["out"].read_text(encoding="utf-8"))
    # v1 jumps 0.5 m sideways half-way: speed, acceleration and path checks must notice.
    x = data["vehicles"][0]["samples"]["x"]
    half = len(x) // 2
    data["vehicles"][0]["samples"]["x"] = x[:half] + [xi + 0.5 for xi in x[half:]]
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(data), encoding="utf-8")
    res = run_cli("verify", PAPER, bad)
    assert res.code == 1
    assert "FAILED" in res.out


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


# -- plan: figures, infeasible, interrupted, atomic --------------------------------------------
def test_plan_plots_writes_pngs(tiny_scenario_file: Path, run_cli: Any, tmp_path: Path) -> None:
    figs = tmp_path / "figs"
    res = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "--plots", figs, "-q")
    assert res.code == 0, res.err
    pngs = sorted(p.name for p in figs.iterdir())
    assert "paths.png" in pngs and len(pngs) >= 4
    for name in pngs:
        assert (figs / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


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
    res = run_cli("plan", corridor_swap(tmp_path), "--out", out)
    assert res.code == 1, res.err
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["feasible"] is False
    assert data["violations"], "an infeasible plan must say what is broken"
    assert {"separation"} <= {v["kind"] for v in data["violations"]}
    assert all(set(v["vehicles"]) <= {"a", "b"} for v in data["violations"])
    assert "NOT feasible" in res.out and "constraints broken" in res.out
    assert "Traceback" not in res.err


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
    res = run_cli("plan", u_turn(tmp_path), "--out", out)
    assert res.code == 1, res.err
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["feasible"] is False
    assert [v["kind"] for v in data["violations"]] == ["curvature"]


def test_infeasible_result_json_is_standard(tmp_path: Path, run_cli: Any) -> None:
    out = tmp_path / "r.json"
    assert run_cli("plan", u_turn(tmp_path), "--out", out).code == 1

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    json.loads(out.read_text(encoding="utf-8"), parse_constant=refuse)


def test_single_vehicle_result_json_is_standard(tmp_path: Path, run_cli: Any) -> None:
    doc = yaml.safe_load(TINY_YAML)
    doc["vehicles"] = doc["vehicles"][:1]
    out = tmp_path / "r.json"
    assert run_cli("plan", write_yaml(tmp_path / "one.yaml", doc), "--out", out).code == 0

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    json.loads(out.read_text(encoding="utf-8"), parse_constant=refuse)


def test_ctrl_c_writes_best_plan_and_exits_130(tmp_path: Path) -> None:
    doc = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    doc["planner"] = {"seed": 0, "particles": 30, "iterations": 100000}
    scenario = write_yaml(tmp_path / "long.yaml", doc)
    out = tmp_path / "long.json"
    out.write_text("old result\n", encoding="utf-8")
    proc = subprocess.Popen(
        [str(FLEETPLAN), "plan", str(scenario), "--out", str(out), "-v"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        # Wait until the search runs (-v logs "planning: ..." just before), then Ctrl-C.
        seen = []
        for line in proc.stderr:  # type: ignore[union-attr]
            seen.append(line)
            if "planning:" in line:
                break
        time.sleep(1.5)
        assert proc.poll() is None, "the search should still be running: " + "".join(seen)
        assert out.read_text(encoding="utf-8") == "old result\n"  # replaced only when complete
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
        stopped_after = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    stderr = "".join(seen) + stderr
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stderr
    assert stopped_after < 20
    data = json.loads(out.read_text(encoding="utf-8"))  # complete, valid JSON
    assert data["format"] == "fleetplan.model.result/1"
    assert isinstance(data["feasible"], bool)
    assert data["planner"]["stopped_early"] is True
    assert data["makespan"] > 0 and len(data["vehicles"]) == 3
    assert "wrote" in stdout
    no_stray_files(tmp_path, {"long.yaml", "long.json"})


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


# -- validate, init ----------------------------------------------------------------------------
def test_validate_ok_and_bad(run_cli: Any, tmp_path: Path) -> None:
    for example in sorted(PAPER.parent.glob("*.yaml")):
        res = run_cli("validate", example)
        assert res.code == 0, res.err
        assert "valid scenario" in res.out
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY_YAML.replace("goal: [5.0, 3.0, 0.0]", "goal: [5.0, 3.0]"), encoding="utf-8")
    res = run_cli("validate", bad)
    assert res.code == 2
    assert res.out == ""
    assert "vehicles[1].goal" in one_error_line(res.err)


def test_init_writes_a_template_that_validates(run_cli: Any, tmp_path: Path) -> None:
    target = tmp_path / "new" / "scenario.yaml"
    res = run_cli("init", target)
    assert res.code == 0, res.err
    text = target.read_text(encoding="utf-8")
    assert run_cli("validate", target).code == 0
    # Refuses to overwrite, even a changed file, without --force.
    target.write_text(text + "# my edits\n", encoding="utf-8")
    res = run_cli("init", target)
    assert res.code == 2
    assert "--force" in one_error_line(res.err)
    assert target.read_text(encoding="utf-8").endswith("# my edits\n")
    res = run_cli("init", target, "--force")
    assert res.code == 0
    assert target.read_text(encoding="utf-8") == text
    res = run_cli("init", tmp_path)
    assert res.code == 2
    assert "directory" in one_error_line(res.err)


def test_template_plans_feasibly(run_cli: Any, tmp_path: Path) -> None:
    target = tmp_path / "scenario.yaml"
    assert run_cli("init", target, "-q").code == 0
    doc = yaml.safe_load(target.read_text(encoding="utf-8"))
    doc["planner"].update(particles=10, iterations=10)
    write_yaml(target, doc)
    res = run_cli("plan", target, "--out", tmp_path / "r.json", "-q")
    assert res.code == 0, res.err


# -- plot, animate -----------------------------------------------------------------------------
def test_plot_from_result(paper_run: dict[str, Any], run_cli: Any, tmp_path: Path) -> None:
    figs = tmp_path / "figs"
    res = run_cli("plot", PAPER, paper_run["out"], "-o", figs)
    assert res.code == 0, res.err
    written = sorted(figs.iterdir())
    assert len(written) >= 4
    for png in written:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {png}" in res.out


def test_animate_gif_from_result(paper_run: dict[str, Any], run_cli: Any, tmp_path: Path) -> None:
    gif = tmp_path / "paper.gif"
    res = run_cli("animate", PAPER, paper_run["out"], "-o", gif, "--fps", 5)
    assert res.code == 0, res.err
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    no_stray_files(tmp_path, {"paper.gif"})


def test_plot_and_animate_refuse_bad_input(
    paper_run: dict[str, Any], tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    # A result of another scenario.
    for cmd, target in (("plot", tmp_path / "figs"), ("animate", tmp_path / "a.gif")):
        res = run_cli(cmd, tiny_scenario_file, paper_run["out"], "-o", target, "--quiet")
        assert res.code == 2, res.err
        assert "do not match" in one_error_line(res.err)
    res = run_cli("animate", PAPER, paper_run["out"], "-o", tmp_path / "a.avi")
    assert res.code == 2
    assert ".avi" in one_error_line(res.err)
    res = run_cli("animate", PAPER, paper_run["out"], "-o", tmp_path / "a.gif", "--fps", "0")
    assert res.code == 2
    assert "--fps" in one_error_line(res.err)
    res = run_cli("plot", PAPER, tmp_path / "missing.json", "-o", tmp_path / "figs")
    assert res.code == 2
    assert "missing.json" in one_error_line(res.err)
    no_stray_files(tmp_path, {"tiny.yaml"})


# -- logging, quiet, progress ------------------------------------------------------------------
def test_verbose_shows_log_lines(tiny_scenario_file: Path, run_cli: Any, tmp_path: Path) -> None:
    import logging

    res = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "-v")
    assert res.code == 0
    info = [line for line in res.err.splitlines() if line.startswith("INFO fleetplan")]
    assert any("planning:" in line for line in info), res.err
    assert any("wrote" in line for line in info), res.err
    quiet = run_cli("plan", tiny_scenario_file, "--out", tmp_path / "r.json")
    assert quiet.code == 0 and quiet.err == ""
    # main() leaves the library logger as it found it: only the package's NullHandler.
    handlers = logging.getLogger("fleetplan").handlers
    assert [type(h) for h in handlers] == [logging.NullHandler]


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


# -- errors, internal errors, help, import time ------------------------------------------------
def test_subprocess_bad_input_exit_2_without_traceback(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    proc = fleetplan("plan", tmp_path / "missing.yaml", "--out", out)
    assert proc.returncode == 2
    assert "missing.yaml" in one_error_line(proc.stderr)
    assert proc.stdout == "" and not out.exists()
    proc = fleetplan("plan", PAPER, "--dt", "nan", "--out", out)
    assert proc.returncode == 2
    assert "--dt" in one_error_line(proc.stderr)
    proc = fleetplan("frobnicate")
    assert proc.returncode == 2
    assert "frobnicate" in one_error_line(proc.stderr)
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"name: [unclosed\n")
    proc = subprocess.run(
        [sys.executable, "-m", "fleetplan.cli", "validate", str(bad)],
        check=False,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "invalid YAML" in one_error_line(proc.stderr)
    assert not out.exists()


def test_python_m_runs_the_cli_with_extra_commands(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "fleetplan.cli", "validate", str(PAPER)],
        check=False,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "valid scenario" in proc.stdout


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


def test_main_can_run_twice_in_one_process(run_cli: Any) -> None:
    from fleetplan.cli import app as cli

    first = run_cli("validate", PAPER)
    n = len(cli._EXTRA_COMMANDS)
    second = run_cli("validate", PAPER)
    assert first.code == second.code == 0
    assert len(cli._EXTRA_COMMANDS) == n


def subcommands() -> list[str]:
    from fleetplan.cli import app as cli

    cli._register_extras()
    parser = cli.build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


def test_help_of_every_subcommand(run_cli: Any) -> None:
    names = subcommands()
    assert {"plan", "verify", "validate", "init", "plot", "animate"} <= set(names)
    res = run_cli("--help")
    assert res.code == 0 and "Exit codes" in res.out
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
        proc = fleetplan("--help", timeout=60)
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

    def broken(args: object) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(cli, "cmd_validate", broken)
    code = cli.main(["validate", str(tmp_path / "x.yaml")])
    assert code == 3
    print("still here")
    out, err = capfd.readouterr()
    assert "still here" in out
    assert "internal error" in err
