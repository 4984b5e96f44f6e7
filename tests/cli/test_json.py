"""``--json`` on ``verify``, ``validate`` and ``summary``: one JSON document on stdout with the
information of the text, the same exit codes, and bad input still one line on stderr."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from cli.cli_checks import one_error_line
from conftest import PAPER, TINY_YAML

from fleetplan.batch.columns import COLUMNS
from fleetplan.batch.store import open_store, read_rows
from fleetplan.batch.summary import summarise_rows


def plan_tiny(run_cli: Any, tiny: Path, out: Path) -> None:
    assert run_cli("plan", tiny, "--out", out, "-q").code == 0


def test_verify_json_is_the_report(tiny_scenario_file: Path, run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    plan_tiny(run_cli, tiny_scenario_file, out)
    text = run_cli("verify", tiny_scenario_file, out)
    res = run_cli("verify", tiny_scenario_file, out, "--json")
    assert (res.code, text.code, res.err) == (0, 0, "")
    doc = json.loads(res.out)
    assert res.out.count("\n") == 1  # one document, one line
    assert doc["ok"] is True and doc["scenario"] == "tiny" and doc["violations"] == []
    # The same information as the text: the counts, the makespan, every check.
    m = doc["metrics"]
    assert f"{m['n_vehicles']} vehicles, {m['n_samples']} samples" in text.out
    assert f"makespan {m['makespan']:.6g} s" in text.out
    assert f"result: OK (0 of {len(doc['checks'])} checks failed)" in text.out
    assert {c["name"] for c in doc["checks"]} >= {"separation", "speed", "workspace"}


def test_verify_json_of_a_failing_plan_exits_1(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    out = tmp_path / "r.json"
    plan_tiny(run_cli, tiny_scenario_file, out)
    data = json.loads(out.read_text(encoding="utf-8"))
    x = data["vehicles"][0]["samples"]["x"]
    half = len(x) // 2
    data["vehicles"][0]["samples"]["x"] = x[:half] + [xi + 0.5 for xi in x[half:]]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data), encoding="utf-8")
    text = run_cli("verify", tiny_scenario_file, bad)
    res = run_cli("verify", tiny_scenario_file, bad, "--json")
    assert res.code == text.code == 1
    doc = json.loads(res.out)
    assert doc["ok"] is False and doc["violations"]
    assert all(not c["ok"] for c in doc["violations"])
    for c in doc["violations"]:  # every failure the text lists
        assert f"FAIL {c['name']}" in text.out


def test_validate_json(run_cli: Any, tmp_path: Path) -> None:
    res = run_cli("validate", PAPER, "--json")
    text = run_cli("validate", PAPER)
    assert res.code == 0 and res.err == ""
    doc = json.loads(res.out)
    assert doc == {
        "file": str(PAPER),
        "valid": True,
        "scenario": "paper-three-vehicles",
        "vehicles": 3,
        "obstacles": 0,
        "ids": ["v1", "v2", "v3"],
    }
    assert f"valid scenario {doc['scenario']!r}: 3 vehicles, 0 obstacles" in text.out
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY_YAML.replace("radius: 0.1}", "radius: -1}", 1), encoding="utf-8")
    res = run_cli("validate", bad, "--json")
    assert res.code == 2 and res.out == ""
    assert "vehicles[0].radius" in one_error_line(res.err)


def write_batch(path: Path) -> Path:
    """Four rows of two sets, one failed, written by the batch's own store (CSV or SQLite)."""

    def row(**kw: Any) -> dict[str, Any]:
        base: dict[str, Any] = dict.fromkeys(COLUMNS)
        base.update(setting="default", seed=0, agents=2, verified=True, error="")
        return {**base, **kw}

    rows = [
        row(set="agents5", instance="a/1.yaml", feasible=True, makespan=10.0, plan_time_s=1.0),
        row(set="agents5", instance="a/2.yaml", feasible=True, makespan=12.0, plan_time_s=3.0),
        row(set="agents10", instance="b/1.yaml", feasible=False, makespan=30.0, plan_time_s=2.0),
        row(set="agents10", instance="b/2.yaml", feasible=False, verified=False, error="timeout"),
    ]
    with open_store(path) as store:
        for r in rows:
            store.write(r)
    return path


@pytest.mark.parametrize("name", ["b.csv", "b.sqlite"])
def test_summary_json(run_cli: Any, tmp_path: Path, name: str) -> None:
    path = write_batch(tmp_path / name)
    res = run_cli("summary", path, "--json")
    assert res.code == 0, res.err
    doc = json.loads(res.out)
    rows = read_rows(path)
    assert doc["file"] == str(path) and doc["rows"] == len(rows) == 4
    expected = summarise_rows(rows)
    assert [g["set"] for g in doc["groups"]] == ["agents5", "agents10"]
    for got, want in zip(doc["groups"], expected, strict=True):
        for key, value in want.items():
            if isinstance(value, float) and math.isnan(value):
                assert got[key] is None, key  # NaN is null in JSON
            else:
                assert got[key] == value, key
    # The table shows the same figures.
    table = run_cli("summary", path).out
    agents5 = doc["groups"][0]
    assert f"{agents5['success_rate']:.0%} ({agents5['succeeded']})" in table
    assert doc["groups"][1]["errors"] == 1 and doc["groups"][1]["makespan_median"] is None
