"""Benchmark: the velocity profile alone.

* ``time_optimal_profile`` on one 3 m cubic (the final, fine-grid profile of one vehicle), with
  box limits and with the friction ellipse;
* ``grid_profile`` on a (90, 48) batch: 30 particles x 3 vehicles, 48 nodes per piece, the
  search's grid (``discretise(..., conservative=False)``), box and ellipse; ``discretise`` of
  that batch on its own.

Single-threaded (BLAS/OpenMP pinned to one thread before numpy is imported).

    .venv/bin/python benchmarks/bench_profile.py [--repeat N]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from fleetplan.geometry.bezier import CubicBezier, control_points_from_poses, discretise
from fleetplan.model.scenario import Limits
from fleetplan.motion.profile import grid_profile, time_optimal_profile

V_MAX, A_T, A_R = 2.0, 2.0, 2.0


def median_time(fn: Callable[[], object], repeat: int, inner: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times)


def three_metre_curve() -> CubicBezier:
    """A bend from (0, 0, 0) to (2.2, 1.6, pi/2), scaled to 3.000 m of arc."""
    curve = CubicBezier.from_poses([0.0, 0.0, 0.0], [2.2, 1.6, np.pi / 2], 1.0, 1.0)
    scale = 3.0 / float(curve.arc_length(256))
    return CubicBezier(curve.control_points * scale)


def search_batch(rows: int = 90, seed: int = 0) -> np.ndarray:
    """``(rows, 1, 4, 2)`` random one-piece paths like a swarm's (random d1, d2 per row)."""
    rng = np.random.default_rng(seed)
    start = np.array([0.5, 0.0, 0.0])
    goal = np.array([2.0, 2.0, 0.0])
    chord = float(np.hypot(*(goal[:2] - start[:2])))
    d1, d2 = rng.uniform(0.02, 1.5, (2, rows)) * chord
    return control_points_from_poses(start, goal, d1, d2)[:, None]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timed rounds (default 7)")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")

    curve = three_metre_curve()
    box = Limits(v_max=V_MAX, a_t_max=A_T, a_r_max=A_R)
    ellipse = Limits(v_max=V_MAX, a_t_max=A_T, a_r_max=A_R, friction_ellipse=True)
    prof = time_optimal_profile(curve, box)
    print(
        f"curve: {prof.length:.3f} m, {prof.grid.s.size} nodes; limits v {V_MAX}, a_t {A_T}, "
        f"a_r {A_R}; threads: 1"
    )
    t_box = median_time(lambda: time_optimal_profile(curve, box), args.repeat, 20)
    t_ell = median_time(lambda: time_optimal_profile(curve, ellipse), args.repeat, 2)

    cp = search_batch()
    nodes = 48
    grid = discretise(cp, nodes, conservative=False)
    rows = cp.shape[0]
    t_disc = median_time(lambda: discretise(cp, nodes, conservative=False), args.repeat, 50)
    t_gbox = median_time(lambda: grid_profile(grid, V_MAX, A_T, A_R), args.repeat, 50)
    t_gell = median_time(
        lambda: grid_profile(grid, V_MAX, A_T, A_R, friction_ellipse=True), args.repeat, 5
    )

    print()
    rows_out = [
        ("time_optimal_profile, 3 m, box", t_box),
        ("time_optimal_profile, 3 m, ellipse", t_ell),
        (f"discretise ({rows}, {nodes})", t_disc),
        (f"grid_profile ({rows}, {nodes}), box", t_gbox),
        (f"grid_profile ({rows}, {nodes}), ellipse", t_gell),
    ]
    for label, seconds in rows_out:
        print(f"{label + ':':<40}{seconds * 1e3:10.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
