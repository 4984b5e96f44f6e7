"""The plan of the paper scenario, made once by the installed script for every CLI test."""

from __future__ import annotations

from typing import Any

import pytest
from cli.cli_checks import fleetplan_run
from conftest import PAPER


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """``fleetplan plan paper.yaml --out ... --csv ...`` once, in a subprocess."""
    folder = tmp_path_factory.mktemp("paper")
    out, csv = folder / "paper.json", folder / "paper.csv"
    proc = fleetplan_run("plan", PAPER, "--out", out, "--csv", csv)
    return {"proc": proc, "out": out, "csv": csv, "folder": folder}
