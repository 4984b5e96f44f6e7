"""Planned scenes for the animation and map tests: every plan is made by ``fleetplan.plan`` and
passes ``fleetplan.verify`` before a test draws it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import fleetplan
from fleetplan.model.generate import swap
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario

#: Two vehicles crossing a small yard with a round and a polygonal obstacle.
YARD = {
    "name": "yard <two>",
    "workspace": [0.0, 0.0, 6.0, 4.0],
    "limits": {"v_max": 1.5, "a_t_max": 1.5, "a_r_max": 1.5},
    "min_separation": 0.6,
    "vehicles": [
        {"id": "north-1", "start": [0.8, 1.0, 0.0], "goal": [5.2, 3.0, 0.0], "radius": 0.2},
        {"id": "south-2", "start": [0.8, 3.0, 0.0], "goal": [5.2, 1.0, 0.0], "radius": 0.2},
    ],
    "obstacles": [
        {"circle": {"center": [3.0, 0.4], "radius": 0.3}},
        {"polygon": [[2.6, 3.5], [3.4, 3.5], [3.0, 3.9]]},
    ],
}

#: The map of :func:`map_scene`: 40 x 30 cells of 0.1 m, origin (0, 0). Image rows 2..6 (the TOP
#: of the map, y in [2.3, 2.8] m) and columns 30..36 (x in [3.0, 3.7] m) are occupied, image
#: rows 26..28 (y in [0.1, 0.4] m), columns 2..5 (x in [0.2, 0.6] m) unknown.
MAP_COLS, MAP_ROWS, MAP_RESOLUTION = 40, 30, 0.1
OCCUPIED_POINT = (3.35, 2.55)  # inside the occupied block
MIRRORED_POINT = (3.35, 0.45)  # where that block would be if the picture were upside down
UNKNOWN_POINT = (0.4, 0.25)


def verified(scenario: Scenario, seed: int = 0) -> Plan:
    """``fleetplan.plan(scenario)``, asserted feasible and verified."""
    plan = fleetplan.plan(scenario, seed=seed)
    report = fleetplan.verify(scenario, plan)
    assert plan.feasible and report.ok, [c for c in report.checks if not c.ok]
    return plan


def yard() -> tuple[Scenario, Plan]:
    scenario = Scenario.from_dict(YARD)
    return scenario, verified(scenario)


def ring() -> tuple[Scenario, Plan]:
    """The issue's plan: 4 vehicles swap across a circle of radius 11 m; makespan about 12 s."""
    scenario = Scenario.from_dict(swap(4, radius_m=11.0))
    return scenario, verified(scenario)


def write_map(folder: Path) -> Path:
    """The map of the module docstring as ``site.pgm`` + ``site.yaml`` in ``folder``."""
    image = np.full((MAP_ROWS, MAP_COLS), 254, dtype=np.uint8)  # row 0 = top of the map
    image[2:7, 30:37] = 0
    image[26:29, 2:6] = 205
    header = f"P5\n{MAP_COLS} {MAP_ROWS}\n255\n".encode("ascii")
    (folder / "site.pgm").write_bytes(header + image.tobytes())
    (folder / "site.yaml").write_text(
        "image: site.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
        encoding="utf-8",
    )
    return folder / "site.yaml"


def map_scene(folder: Path) -> tuple[Path, Scenario, Plan]:
    """A scenario file using the map (its extent is the workspace) and its verified plan."""
    write_map(folder)
    path = folder / "mapped.yaml"
    path.write_text(
        "name: mapped\nmap: site.yaml\n"
        "limits: {v_max: 1.0, a_t_max: 1.0, a_r_max: 1.0}\n"
        "vehicles:\n"
        "  - {id: m1, start: [0.6, 1.2, 0.0], goal: [2.6, 1.2, 0.0], radius: 0.15}\n",
        encoding="utf-8",
    )
    scenario = Scenario.from_file(path)
    return path, scenario, verified(scenario)
