"""Benchmark: the compiled kernels (fleetplan.kernels) against the numpy code they replace.

Part 1 times each piece of one swarm evaluation at the sizes of a 20-vehicle CL-CBS search
(30 particles, a 6-piece car route, 25 circles, 19 planned vehicles over 2000 samples), numpy
path and compiled path, median of ``--repeat`` calls. Part 2 plans one CL-CBS instance with
each (a subprocess with ``FLEETPLAN_JIT=0`` for numpy) under a time limit and prints swarm
evaluations per second and the result. Single-threaded, like bench_paper.py.

    .venv/bin/python benchmarks/bench_kernels.py [--repeat N] [--instance FILE] [--time-limit S]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fleetplan import kernels
from fleetplan.geometry.bezier import discretise
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.motion.profile import grid_profile, sample_grid_track
from fleetplan.search.cost import CostSettings, FleetCost, Traffic, VehicleSpec, search_nodes

ROOT = Path(__file__).resolve().parent.parent
#: The committed 5-vehicle obstacle instance, when ../shared is not there.
FIXTURE = ROOT / "tests" / "fixtures" / "clcbs" / "map_50by50_obst25_agents5_ex0.yaml"
SHARED = ROOT.parent / "shared" / "benchmarks" / "cl-cbs"
HARD = SHARED / "map50by50" / "agents20" / "obstacle" / "map_50by50_obst25_agents20_ex0.yaml"


def median_ms(fn: Callable[[], Any], repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def numpy_path(fn: Callable[[], Any]) -> Callable[[], Any]:
    """``fn`` with the kernels switched off."""

    def run() -> Any:
        saved = kernels.compiled
        kernels.compiled = lambda: None  # type: ignore[assignment]
        try:
            return fn()
        finally:
            kernels.compiled = saved  # type: ignore[assignment]

    return run


def pieces(repeat: int) -> None:
    rng = np.random.default_rng(0)
    p, n_pieces = 30, 6
    # A car route across a 50 m map: short arcs joined end to start.
    cp = np.cumsum(rng.normal(0.0, 1.5, size=(p, n_pieces * 3 + 1, 2)), axis=1) + 25.0
    cp = np.stack([cp[:, 3 * i : 3 * i + 4] for i in range(n_pieces)], axis=1)  # (P, 6, 4, 2)
    dirs = np.array([1, -1, 1, 1, 1, 1])
    nodes = search_nodes(48, n_pieces)
    grid = discretise(cp, nodes, dirs)
    prof = grid_profile(grid, 2.0, 1.0, 1.0, curvature_max=1 / 3)
    times = np.arange(2000) * 0.02
    field = ObstacleField(rng.uniform(0, 50, (25, 2)), np.full(25, 0.8), workspace=(0, 0, 50, 50))

    spec = VehicleSpec("free", 1.8, 2.0, 1.0, 1.0, False, np.inf, 1 / 3)
    enc = VehicleEncoding.direct(np.array([5.0, 5.0, 0.0]), np.array([45.0, 40.0, 0.5]))
    enc = enc.with_timing(True, 10.0)
    t = np.arange(2000) * 0.02
    tracks = []
    for _ in range(19):
        a, b = rng.uniform(0, 50, 2), rng.uniform(0, 50, 2)
        frac = np.clip(t / rng.uniform(20.0, 40.0), 0.0, 1.0)[:, None]
        tracks.append(a + frac * (b - a))
    traffic = Traffic(np.stack(tracks), np.full(19, spec.a_bound), np.full((1, 19), 3.6), 0.02)
    fc = FleetCost([spec], [enc], np.zeros((1, 1)), field, CostSettings(), traffic)
    x = rng.uniform(fc.lower, fc.upper, size=(30, fc.dim))

    cases: list[tuple[str, Callable[[], Any]]] = [
        (
            f"discretise ({p} x {n_pieces} pieces x {nodes} nodes)",
            lambda: discretise(cp, nodes, dirs),
        ),
        ("grid_profile", lambda: grid_profile(grid, 2.0, 1.0, 1.0, curvature_max=1 / 3)),
        (
            "sample_grid_track (2000 samples)",
            lambda: sample_grid_track(prof, grid.points, grid.sagitta, times),
        ),
        ("clearance (25 circles)", lambda: field.clearance(grid.points, 1.8, cp, grid.sagitta)),
        ("FleetCost.evaluate vs 19 planned", lambda: fc.evaluate(x)),
    ]
    print(f"{'median per call (ms)':44s} {'numpy':>8s} {'compiled':>9s} {'speed-up':>9s}")
    for name, fn in cases:
        slow = median_ms(numpy_path(fn), repeat)
        fast = median_ms(fn, repeat)
        print(f"{name:44s} {slow:8.3f} {fast:9.3f} {slow / fast:8.1f}x")


def whole_plan(instance: Path, time_limit: float) -> None:
    print(f"\nplan {instance.name}, --time-limit {time_limit:g}")
    for label, jit in (("numpy", "0"), ("compiled", "1")):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "result.json"
            env = dict(os.environ, FLEETPLAN_JIT=jit)
            cmd = [sys.executable, "-m", "fleetplan.cli", "plan", str(instance), "--out", str(out)]
            cmd += ["--time-limit", str(time_limit), "-q"]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
            wall = time.perf_counter() - t0
            if not out.exists():
                print(f"  {label}: no result (exit {proc.returncode}) {proc.stderr.strip()[-200:]}")
                continue
            doc = json.loads(out.read_text())
            stats = doc["planner"]
            print(
                f"  {label:9s} exit {proc.returncode}  feasible {doc['feasible']!s:5s}  "
                f"makespan {doc['makespan']:.2f} s  {stats['evaluations']:>8d} evaluations in "
                f"{stats['wall_time_s']:.1f} s = {stats['evaluations'] / stats['wall_time_s']:,.0f}/s"
                f"  (process {wall:.1f} s)"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--instance", type=Path, default=HARD if HARD.exists() else FIXTURE)
    ap.add_argument("--time-limit", type=float, default=60.0)
    args = ap.parse_args()
    if kernels.compiled() is None:
        sys.exit("numba is not installed (or FLEETPLAN_JIT=0): nothing to compare")
    pieces(args.repeat)
    whole_plan(args.instance, args.time_limit)


if __name__ == "__main__":
    main()
