"""Record the golden makespans (``golden.json``) that ``test_golden.py`` holds the planner to.

Run from the repository root with ``python tests/golden/record.py``: every scene is planned with
its fixed seed and no time limit, through the public API only, so the same script records the
values before and after a change of structure.
"""

from __future__ import annotations

import json
from pathlib import Path

import fleetplan
from fleetplan.model import generate as gen

ROOT = Path(__file__).resolve().parents[3]
OUT = Path(__file__).with_name("golden.json")
FILES = {
    "paper": "examples/scenarios/paper.yaml",
    "round-obstacle": "examples/scenarios/round-obstacle.yaml",
    "shelf-aisle": "examples/scenarios/shelf-aisle.yaml",
    "mixed-yard": "examples/scenarios/mixed-yard.yaml",
    "ellipse-yard": "examples/scenarios/ellipse-yard.yaml",
}
#: CL-CBS instances as discs of 1.8 m (the conversion before footprints), and on CL-CBS's car.
CLCBS = {
    "clcbs-empty-5-ex0": (
        "tests/fixtures/clcbs/map_50by50_obst0_agents5_ex0.yaml",
        {"radius": 1.8},
    ),
    "clcbs-obstacle-5-ex0": (
        "tests/fixtures/clcbs/map_50by50_obst25_agents5_ex0.yaml",
        {"radius": 1.8},
    ),
    "clcbs-car-empty-5-ex0": ("tests/fixtures/clcbs/map_50by50_obst0_agents5_ex0.yaml", {}),
    "clcbs-car-obstacle-5-ex0": ("tests/fixtures/clcbs/map_50by50_obst25_agents5_ex0.yaml", {}),
}
GENERATED = {"swap-8": ("swap", 8), "crossing-10": ("crossing", 10)}


def scenes() -> dict[str, fleetplan.Scenario]:
    """Every golden scene by name, loaded."""
    out = {k: fleetplan.Scenario.from_file(ROOT / p) for k, p in FILES.items()}
    for name, (path, options) in CLCBS.items():
        out[name] = fleetplan.Scenario.from_file(ROOT / path, **options)
    for name, (kind, n) in GENERATED.items():
        out[name] = fleetplan.Scenario.from_dict(gen.generate(kind, n))
    return out


def main() -> None:
    values = {}
    for name, sc in scenes().items():
        p = fleetplan.plan(sc, seed=0, time_limit=None)
        values[name] = {"makespan": p.makespan, "feasible": bool(p.feasible)}
        print(f"{name:24s} {p.makespan:.12f} feasible={p.feasible}", flush=True)
    OUT.write_text(json.dumps(values, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
