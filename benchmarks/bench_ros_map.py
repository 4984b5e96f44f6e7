"""Benchmark: a 4000 x 4000 cell ROS map (200 m x 200 m at 0.05 m) against the same obstacles
given as polygons.

Draws a site (outer wall, rows of racks of random length, seeded) as a PGM + map YAML in a
temporary folder, then, over a few repeats, times

- ``read``: :func:`fleetplan.io.ros_map.read_ros_map` (YAML, PGM, trinary cells);
- ``polygons``: :func:`fleetplan.model.occupancy.occupancy_polygons` of those cells;
- ``load``: ``Scenario.from_file`` of a scenario saying ``map: site.yaml`` (all of the above
  plus validation), and of the same scenario with the map's polygons written out as
  ``obstacles`` and its extent as ``workspace``;
- ``plan``: :func:`fleetplan.plan` of a small fleet on each (then verified).

Prints the medians and writes ``benchmarks/results/ros_map_<YYYY-MM-DD>.csv``. Single-threaded:
BLAS and OpenMP are pinned to one thread before numpy is imported.

    .venv/bin/python benchmarks/bench_ros_map.py [--repeats N]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import csv
import datetime
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
CELLS = 4000
RESOLUTION = 0.05  # m
FLEET = [  # (id, start, goal): trips along the aisles (mid-aisle at y = 16.5, 32.5, 48.5 m)
    ("f1", [10.0, 16.5, 0.0], [40.0, 32.5, 0.0]),
    ("f2", [10.0, 32.5, 0.0], [40.0, 16.5, 0.0]),
    ("f3", [45.0, 16.5, 3.141592653589793], [15.0, 48.5, 3.141592653589793]),
]


def site_image(seed: int = 0) -> np.ndarray:
    """The site as map_saver writes it (254 free, 0 occupied), image row 0 at the top."""
    rng = np.random.default_rng(seed)
    image = np.full((CELLS, CELLS), 254, dtype=np.uint8)
    wall = 10  # cells: 0.5 m
    image[:wall], image[-wall:], image[:, :wall], image[:, -wall:] = 0, 0, 0, 0
    # Rack rows every 16 m in y (1 m deep), racks of 20 to 60 m with gaps of 4 m.
    for y in np.arange(8.0, 196.0, 16.0):
        x = 5.0 + rng.uniform(0.0, 4.0)
        while x < 190.0:
            length = rng.uniform(20.0, 60.0)
            r0, r1 = CELLS - int((y + 1.0) / RESOLUTION), CELLS - int(y / RESOLUTION)
            image[r0:r1, int(x / RESOLUTION) : int(min(x + length, 195.0) / RESOLUTION)] = 0
            x += length + 4.0
    return image


def write_site(folder: Path) -> tuple[Path, Path]:
    """The map (PGM + YAML) and a scenario on it; returns (map scenario, polygon scenario)."""
    from fleetplan.model.scenario import Scenario

    image = site_image()
    header = f"P5\n{CELLS} {CELLS}\n255\n".encode()
    (folder / "site.pgm").write_bytes(header + image.tobytes())
    meta = {
        "image": "site.pgm",
        "resolution": RESOLUTION,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    (folder / "site.yaml").write_text(yaml.safe_dump(meta))
    doc: dict[str, Any] = {
        "name": "ros-map-4000",
        "map": "site.yaml",
        "limits": {"v_max": 2.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "min_separation": 1.2,
        "vehicles": [{"id": i, "start": s, "goal": g, "radius": 0.5} for i, s, g in FLEET],
        "planner": {"seed": 0, "particles": 6, "iterations": 6},
    }
    with_map = folder / "with-map.yaml"
    with_map.write_text(yaml.safe_dump(doc))
    sc = Scenario.from_file(with_map)
    doc.pop("map")
    doc["workspace"] = list(sc.workspace)
    doc["obstacles"] = [o.to_dict() for o in sc.obstacles]
    as_polygons = folder / "as-polygons.yaml"
    as_polygons.write_text(yaml.safe_dump(doc))
    return with_map, as_polygons


def median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Median wall time (s) of ``fn()`` over ``repeats`` calls, and its last value."""
    times, value = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), value


def run(repeats: int) -> list[dict[str, Any]]:
    import fleetplan
    from fleetplan.io.ros_map import read_ros_map
    from fleetplan.model.occupancy import occupancy_polygons
    from fleetplan.model.scenario import Scenario

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        with_map, as_polygons = write_site(Path(tmp))
        read_s, grid = median_time(lambda: read_ros_map(Path(tmp) / "site.yaml"), repeats)
        mask = grid.occupied | grid.unknown
        poly_s, _ = median_time(
            lambda: occupancy_polygons(mask, RESOLUTION, (0.0, 0.0), RESOLUTION), repeats
        )
        for case, path in (("map", with_map), ("polygons", as_polygons)):
            load_s, sc = median_time(lambda p=path: Scenario.from_file(p), repeats)
            plan_s, result = median_time(lambda s=sc: fleetplan.plan(s), repeats)
            report = fleetplan.verify(sc, result)
            rows.append(
                {
                    "case": case,
                    "cells": grid.occupied.size,
                    "occupied_cells": int(mask.sum()),
                    "obstacles": len(sc.obstacles),
                    "vertices": sum(len(o.vertices) for o in sc.obstacles),
                    "read_s": round(read_s, 4) if case == "map" else "",
                    "polygons_s": round(poly_s, 4) if case == "map" else "",
                    "load_s": round(load_s, 4),
                    "plan_s": round(plan_s, 3),
                    "makespan_s": round(result.makespan, 6),
                    "feasible": result.feasible,
                    "verified": report.ok,
                    "repeats": repeats,
                }
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="repeats per timing (default 3)")
    args = parser.parse_args(argv)
    rows = run(args.repeats)
    print(
        f"{'case':<9} {'obstacles':>9} {'vertices':>8} {'read s':>7} {'polys s':>7} "
        f"{'load s':>7} {'plan s':>7} {'makespan':>9} verified"
    )
    for r in rows:
        print(
            f"{r['case']:<9} {r['obstacles']:>9} {r['vertices']:>8} {r['read_s']!s:>7} "
            f"{r['polygons_s']!s:>7} {r['load_s']:>7} {r['plan_s']:>7} {r['makespan_s']:>9} "
            f"{r['verified']}"
        )
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"ros_map_{datetime.date.today().isoformat()}.csv"
    with out.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
