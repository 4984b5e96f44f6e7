"""``fleetplan generate``: a generated scenario printed or written, loadable, reproducible; a
scene that cannot be generated is bad input."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from cli.cli_checks import one_error_line

from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario


@pytest.mark.parametrize("kind", ["swap", "crossing", "random"])
def test_prints_the_generated_document(run_cli: Any, kind: str) -> None:
    res = run_cli("generate", kind, "-n", "5", "--seed", "3")
    assert res.code == 0 and res.err == ""
    doc = yaml.safe_load(res.out)
    options = {"seed": 3} if kind == "random" else {}
    assert doc == generate(kind, 5, **options)
    assert len(Scenario.from_dict(doc).vehicles) == 5


def test_writes_a_file_that_loads(run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "scene.yaml"
    argv = ("generate", "random", "-n", "4", "--seed", "2", "--obstacles", "2", "-o", out)
    res = run_cli(*argv, "--radius", "0.3", "--density", "0.01")
    assert res.code == 0 and res.out == f"wrote {out}\n"
    sc = Scenario.from_file(out)
    assert [v.radius for v in sc.vehicles] == [0.3] * 4 and len(sc.obstacles) == 2
    first = out.read_text(encoding="utf-8")
    assert run_cli(*argv, "--radius", "0.3", "--density", "0.01", "-q").out == ""
    assert out.read_text(encoding="utf-8") == first  # seeded: the same scene again


def test_impossible_density_is_bad_input(run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "scene.yaml"
    res = run_cli("generate", "random", "-n", "30", "--density", "50", "-o", out)
    assert res.code == 2
    assert "density" in one_error_line(res.err)
    assert not out.exists()


def test_unknown_kind_is_refused_by_the_parser(run_cli: Any) -> None:
    res = run_cli("generate", "spiral", "-n", "3")
    assert res.code == 2
    assert "spiral" in one_error_line(res.err)
