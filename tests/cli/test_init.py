"""``fleetplan init``: the template scenario, written once (``--force`` to replace it), valid and
feasible."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from cli.cli_checks import assert_verified, one_error_line, write_yaml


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
    assert assert_verified(target, tmp_path / "r.json").ok
