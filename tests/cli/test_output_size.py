"""``fleetplan plan`` output that scales: a warning past 100 MB with ``--dt`` advice, ``.json.gz``
written when the path says so, and every reader (verify, plot) taking it as it is."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import pytest

from fleetplan.cli import plan as plan_command
from fleetplan.io.results import GZIP_MAGIC
from fleetplan.model import result as result_module
from fleetplan.model.result import load_result


def test_a_result_past_the_limit_warns_with_its_size_and_a_dt(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "r.json"
    res = run_cli("plan", tiny_scenario_file, "--out", out, "--dt", "0.01")
    assert res.code == 0, res.err
    assert "MB" not in res.err  # well under 100 MB: no warning
    size = out.stat().st_size
    monkeypatch.setattr(plan_command, "LARGE_RESULT_BYTES", size // 3)
    res = run_cli("plan", tiny_scenario_file, "--out", out, "--dt", "0.01")
    assert res.code == 0, res.err
    warning = [line for line in res.err.splitlines() if "MB" in line]
    assert len(warning) == 1, res.err  # shown at the default verbosity
    # About 3x too big at dt 0.01 s: --dt 0.05 is the first 1-2-5 step that brings it under.
    assert f"{out} is {size / 1e6:.0f} MB" in warning[0]
    assert "--dt 0.05" in warning[0] and f"write {out.name}.gz" in warning[0]
    res = run_cli("plan", tiny_scenario_file, "--out", out, "--dt", "0.01", "--quiet")
    assert "--dt 0.05" in res.err  # a warning, not chatter: --quiet does not hide it
    gz = tmp_path / "r.json.gz"
    monkeypatch.setattr(plan_command, "LARGE_RESULT_BYTES", 10)
    res = run_cli("plan", tiny_scenario_file, "--out", gz)
    assert "--dt" in res.err and ".gz" not in res.err.split("--dt")[1]  # already gzip


@pytest.mark.parametrize(
    ("dt", "better"),
    [(0.01, 0.01), (0.011, 0.02), (0.0213, 0.05), (0.3, 0.5), (0.07, 0.1), (6.0, 10.0)],
)
def test_coarser_dt_is_the_next_1_2_5_step(dt: float, better: float) -> None:
    assert plan_command.coarser_dt(dt) == better


def test_plan_writes_gzip_that_verify_and_plot_read(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plain, gz = tmp_path / "r.json", tmp_path / "r.json.gz"
    # Packed as a large plan would be: the compact layout through the whole command line.
    monkeypatch.setattr(result_module, "PACK_FROM_SAMPLES", 10)
    for out in (plain, gz):
        res = run_cli("plan", tiny_scenario_file, "--out", out, "--csv", out.with_suffix(".csv"))
        assert res.code == 0, res.err
    assert gz.read_bytes()[:2] == GZIP_MAGIC and plain.read_bytes()[:1] == b"{"
    assert gz.stat().st_size < plain.stat().st_size / 2
    a, b = (load_result(path).to_dict() for path in (plain, gz))
    assert {**a, "planner": None} == {**b, "planner": None}  # all but the wall times
    verdicts = [run_cli("verify", tiny_scenario_file, path) for path in (plain, gz)]
    assert [v.code for v in verdicts] == [0, 0], verdicts[1].err
    assert verdicts[0].out.replace(str(plain), "R") == verdicts[1].out.replace(str(gz), "R")
    if importlib.util.find_spec("matplotlib") is None:
        pytest.skip("plot needs matplotlib")
    res = run_cli("plot", tiny_scenario_file, gz, "-o", tmp_path / "figs")
    assert res.code == 0, res.err
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in (tmp_path / "figs").iterdir())


def test_result_to_stdout_is_packed_as_the_file_is(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(result_module, "PACK_FROM_SAMPLES", 10)
    res = run_cli("plan", tiny_scenario_file, "--out", "-", "--quiet")
    assert res.code == 0, res.err
    assert '"x":{"decimals":10,"delta":[' in res.out and res.out.endswith("}\n")
