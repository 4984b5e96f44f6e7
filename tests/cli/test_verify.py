"""``fleetplan verify`` (a result judged from its samples alone) and ``fleetplan validate``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from cli.cli_checks import one_error_line
from conftest import PAPER, TINY_YAML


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
