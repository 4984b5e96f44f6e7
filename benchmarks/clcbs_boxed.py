"""Which CL-CBS instances have a car boxed in at its start or goal under the default conversion.

A 1.8 m disc (the default, covering the 3 m x 2 m car) that can drive less than 0.75 m along
every arc of the 3 m turning radius, forwards and in reverse, is boxed in
(:func:`fleetplan.routing.via.boxed_in`): getting out takes many short back-and-forth moves, which
only the tight route (:func:`fleetplan.routing.via.candidate_encodings`) has; the planner warns about
such cars. CL-CBS plans the rectangle itself, which fits more easily.

    python benchmarks/clcbs_boxed.py [BENCHMARK_DIR]

Prints one line per set (instances ex0-ex9; ex0-ex4 on map100by100, as in the README's table) and
each boxed-in instance with the vehicle, the pose and how far it can drive.
"""

from __future__ import annotations

import sys
from pathlib import Path

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.scenario import Scenario
from fleetplan.routing.via import boxed_in

SETS = [
    *(f"map50by50/agents{n}/{kind}" for kind in ("empty", "obstacle") for n in (5, 10, 15, 20)),
    "map100by100/agents20/obstacle",
    "map100by100/agents50/obstacle",
]


def main() -> int:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/benchmarks/cl-cbs")
    if not root.is_dir():
        print(f"no benchmark directory at {root}", file=sys.stderr)
        return 2
    for name in SETS:
        count = 5 if name.startswith("map100") else 10
        files = sorted((root / name).glob("*.yaml"), key=lambda p: int(p.stem.rsplit("ex", 1)[1]))
        files = files[:count]
        boxed = []
        for path in files:
            sc = Scenario.from_file(path)  # a CL-CBS instance, converted with the defaults
            limits = [sc.vehicle_limits(i) for i in range(len(sc.vehicles))]
            field = ObstacleField.from_model(sc.obstacles, sc.workspace)
            found = boxed_in(sc.vehicles, limits, field)
            if found:
                boxed.append((path.name, found))
        print(f"{name}: {len(boxed)} of {len(files)} instances with a boxed-in car")
        for file, found in boxed:
            where = ", ".join(
                f"{v} {pose} {m:.2f} m" for v, d in found.items() for pose, m in d.items()
            )
            print(f"    {file}: {where}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
