"""``fleetplan convert`` and ``fleetplan export-schedule`` as commands: the files they write and
what they refuse (the formats themselves are tested in tests/io/test_clcbs.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml
from cli.cli_checks import no_stray_files, one_error_line
from conftest import TINY_YAML

from fleetplan.model.scenario import Scenario

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
EMPTY = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"


def test_convert_to_yaml_with_flow_lists_and_to_json(run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "s.yaml"
    res = run_cli("convert", EMPTY, "-o", out, "--v-max", "3")
    assert res.code == 0, res.err
    assert res.out == f"wrote {out}: 5 vehicles, 0 obstacles\n"
    text = out.read_text(encoding="utf-8")
    assert text.startswith(f"# Converted from the CL-CBS instance {EMPTY} by fleetplan convert.")
    assert "start: [" in text  # poses on one line each
    sc = Scenario.from_file(out)
    assert sc.name == EMPTY.stem and sc.limits.v_max == 3.0
    as_json = tmp_path / "s.json"
    assert run_cli("convert", EMPTY, "-o", as_json, "--v-max", "3", "-q").code == 0
    assert json.loads(as_json.read_text(encoding="utf-8")) == yaml.safe_load(text)


def test_convert_refuses_a_plain_scenario_and_a_directory(run_cli: Any, tmp_path: Path) -> None:
    plain = tmp_path / "tiny.yaml"
    plain.write_text(TINY_YAML, encoding="utf-8")
    res = run_cli("convert", plain, "-o", tmp_path / "s.yaml")
    assert res.code == 2 and "not a CL-CBS instance" in one_error_line(res.err)
    res = run_cli("convert", EMPTY, "-o", tmp_path)
    assert res.code == 2 and "is a directory" in one_error_line(res.err)
    no_stray_files(tmp_path, {"tiny.yaml"})


def test_export_schedule_refuses_another_scenarios_result(
    run_cli: Any, paper_run: dict[str, Any], tmp_path: Path
) -> None:
    res = run_cli("export-schedule", EMPTY, paper_run["out"], "-o", tmp_path / "sched.yaml")
    assert res.code == 2
    assert "do not match" in one_error_line(res.err)
    res = run_cli("export-schedule", EMPTY, paper_run["out"], "-o", tmp_path)
    assert res.code == 2 and "is a directory" in one_error_line(res.err)
    assert list(tmp_path.iterdir()) == []
