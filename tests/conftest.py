"""Shared fixtures: the example scenarios, a tiny fast scenario file, and the CLI run in-process."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "scenarios"
PAPER = EXAMPLES / "paper.yaml"

#: Two vehicles on parallel lanes 2 m apart inside a workspace: plans in well under a second.
TINY_YAML = """\
name: tiny
workspace: [0.0, 0.0, 6.0, 4.0]
limits: {v_max: 1.0, a_t_max: 1.0, a_r_max: 1.0}
min_separation: 0.5
vehicles:
  - {id: a, start: [1.0, 1.0, 0.0], goal: [5.0, 1.0, 0.0], radius: 0.1}
  - {id: b, start: [1.0, 3.0, 0.0], goal: [5.0, 3.0, 0.0], radius: 0.1}
planner: {seed: 0, particles: 4, iterations: 3}
"""


@pytest.fixture(scope="session")
def paper_path() -> Path:
    """``examples/scenarios/paper.yaml``: the paper's three vehicles (Section IV)."""
    return PAPER


@pytest.fixture(scope="session")
def paper_scenario():
    """The paper scenario, loaded."""
    from fleetplan.model.scenario import Scenario

    return Scenario.from_file(PAPER)


@pytest.fixture
def tiny_scenario_file(tmp_path: Path) -> Path:
    """A valid two-vehicle scenario that plans in well under a second, in ``tmp_path``."""
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_YAML, encoding="utf-8")
    return path


@dataclass(frozen=True)
class CliRun:
    code: int
    out: str
    err: str


@pytest.fixture
def run_cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., CliRun]:
    """``run_cli("plan", path, "--out", out)``: ``fleetplan.cli.app`` in-process, with its exit
    code and captured stdout / stderr."""
    from fleetplan.cli.app import main

    def run(*argv: object) -> CliRun:
        capsys.readouterr()  # drop anything printed before
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return CliRun(code, out, err)

    return run
