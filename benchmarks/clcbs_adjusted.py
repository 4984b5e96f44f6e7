"""How many CL-CBS instances the conversion adjusts, and whether every one then validates.

CL-CBS does not check its start and goal states: some put a car body within 0.8 m of an obstacle
point, and the conversion shrinks such an obstacle to the clearance less 1 cm (never below
0.1 m; :mod:`fleetplan.io.clcbs`). This loads every instance of the benchmark folder with the
default conversion (CL-CBS's car; ``--radius R`` for discs), counts per set the instances with
a shrunk obstacle and those with a moved map edge (a body within 1 cm of the edge, or past it by
at most 1 cm: CL-CBS's yaws are rounded), and those that still fail validation, which it lists
with their error.

    .venv/bin/python benchmarks/clcbs_adjusted.py [BENCHMARK_DIR] [--radius R] [--list]

``--list`` also prints every adjusted obstacle. Exit code 1 when some instance fails validation.
"""

from __future__ import annotations

import argparse
import logging
from collections import Counter
from pathlib import Path

from fleetplan.batch.inputs import natural_key
from fleetplan.model.scenario import Scenario, ScenarioError

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", nargs="?", default=str(ROOT.parent / "shared/benchmarks/cl-cbs"))
    parser.add_argument("--radius", type=float, help="discs of this radius instead of the car")
    parser.add_argument("--list", action="store_true", help="print every adjusted obstacle")
    args = parser.parse_args()
    root = Path(args.dir)
    files = sorted(root.rglob("*.yaml"), key=lambda p: natural_key(str(p)))
    if not files:
        print(f"no instances under {root}")
        return 2
    logging.getLogger("fleetplan.io.clcbs").setLevel(logging.ERROR)  # counted here instead
    options = {} if args.radius is None else {"radius": args.radius}
    obstacle_sets: Counter[str] = Counter()  # set -> instances with a shrunk obstacle
    edge_sets: Counter[str] = Counter()  # set -> instances with a moved map edge
    counts: Counter[str] = Counter()
    failures = []
    for path in files:
        group = path.parent.relative_to(root).as_posix()
        try:
            sc = Scenario.from_file(path, **options)
        except ScenarioError as exc:
            failures.append((path.relative_to(root).as_posix(), str(exc)))
            continue
        kinds = {a.field.partition("[")[0] for a in sc.adjustments}
        obstacle_sets[group] += "obstacles" in kinds
        edge_sets[group] += "workspace" in kinds
        counts["either"] += bool(kinds)
        counts["obstacles"] += sum(a.field.startswith("obstacles") for a in sc.adjustments)
        if args.list:
            for a in sc.adjustments:
                print(f"{path.name}: {a}")
    _report(args, len(files), obstacle_sets, edge_sets, counts, failures)
    return 1 if failures else 0


def _report(
    args: argparse.Namespace,
    n_files: int,
    obstacle_sets: Counter[str],
    edge_sets: Counter[str],
    counts: Counter[str],
    failures: list[tuple[str, str]],
) -> None:
    body = "CL-CBS's car" if args.radius is None else f"discs of {args.radius:g} m"
    print(
        f"{n_files} instances ({body}): {sum(obstacle_sets.values())} with a shrunk obstacle "
        f"({counts['obstacles']} obstacles), {sum(edge_sets.values())} with a moved map edge, "
        f"{counts['either']} adjusted in all; {len(failures)} fail validation"
    )
    print(f"    {'set':32s} {'obstacle':>9s} {'map edge':>9s}")
    for group in sorted(set(obstacle_sets) | set(edge_sets), key=natural_key):
        print(f"    {group:32s} {obstacle_sets[group]:9d} {edge_sets[group]:9d}")
    for name, error in failures:
        print(f"FAILS {name}: {error}")


if __name__ == "__main__":
    raise SystemExit(main())
