"""Shared batch fixtures: a small suite of straight-lane scenarios in three files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml


def straight(name: str, lanes: int) -> dict[str, Any]:
    """``lanes`` vehicles on parallel straight lines 4 m apart: plans in well under a second.

    Each drives 7 m at v_max 1 m/s and a_t_max 1 m/s^2, a trapezoid: 1 s up (0.5 m), 6 s at
    1 m/s (6 m), 1 s down (0.5 m), 8 s in all.
    """
    return {
        "name": name,
        "workspace": [0, 0, 10, 10],
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "vehicles": [
            {"id": f"v{k}", "start": [1, 2 + 4 * k, 0], "goal": [8, 2 + 4 * k, 0], "radius": 0.3}
            for k in range(lanes)
        ],
        "planner": {"particles": 8, "iterations": 5},
    }


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    """suite/lanes1/one.yaml, suite/lanes2/{two,twin}.yaml."""
    root = tmp_path / "suite"
    for folder, name, lanes in (("lanes1", "one", 1), ("lanes2", "two", 2), ("lanes2", "twin", 2)):
        (root / folder).mkdir(parents=True, exist_ok=True)
        (root / folder / f"{name}.yaml").write_text(yaml.safe_dump(straight(name, lanes)))
    return root
