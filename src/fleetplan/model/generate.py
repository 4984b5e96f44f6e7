"""Scenario generators for tests and benchmarks (``fleetplan generate``), all seeded.

* ``swap``: N vehicles evenly on a circle, each driving to the opposite point; every straight
  line meets in the centre, so the plan must bend paths or stagger departures.
* ``crossing``: two groups in lanes crossing to mirrored lanes at right angles.
* ``random``: random starts and goals in a rectangle sized for a given density (vehicles per
  square metre of free area), optionally with random circular obstacles, rejection-sampled so
  that the scenario is valid (separation at starts and goals, clear of obstacles and walls).
"""

from __future__ import annotations

import argparse
from typing import Any

KINDS = ("swap", "crossing", "random")


def _limits(v_max: float, a_max: float) -> dict[str, float]:
    return {"v_max": v_max, "a_t_max": a_max, "a_r_max": a_max}


def swap(n: int, *, radius_m: float | None = None, vehicle_radius: float = 0.25) -> dict[str, Any]:
    """N vehicles on a circle, each to the antipodal point, facing its direction of travel."""
    import numpy as np  # here, not at import: `fleetplan --help` stays numpy-free

    spacing = 4.0 * vehicle_radius + 0.3
    ring = radius_m if radius_m is not None else max(2.0, n * spacing / (2 * np.pi))
    vehicles = []
    for k in range(n):
        a = 2 * np.pi * k / n
        start = [
            float(ring * np.cos(a)),
            float(ring * np.sin(a)),
            float(np.mod(a + 2 * np.pi, 2 * np.pi) - np.pi),
        ]
        goal = [-start[0], -start[1], start[2]]
        vehicles.append({"id": f"v{k}", "start": start, "goal": goal, "radius": vehicle_radius})
    m = float(ring + 1.0 + vehicle_radius)
    return {
        "name": f"swap-{n}",
        "description": f"{n} vehicles on a circle of radius {ring:.2f} m swap to the opposite point",
        "workspace": [-m, -m, m, m],
        "limits": _limits(2.0, 2.0),
        "vehicles": vehicles,
    }


def crossing(n: int, *, gap: float = 1.2, vehicle_radius: float = 0.25) -> dict[str, Any]:
    """Two groups: n//2 drive east along horizontal lanes, the rest north along vertical ones."""
    import numpy as np  # here, not at import: `fleetplan --help` stays numpy-free

    east = n // 2 + n % 2
    north = n - east
    length = max(east, north) * gap + 4.0
    vehicles = []
    for k in range(east):
        y = (k - (east - 1) / 2) * gap
        vehicles.append(
            {
                "id": f"e{k}",
                "start": [-length / 2, y, 0.0],
                "goal": [length / 2, -y, 0.0],
                "radius": vehicle_radius,
            }
        )
    for k in range(north):
        x = (k - (north - 1) / 2) * gap
        vehicles.append(
            {
                "id": f"n{k}",
                "start": [x, -length / 2, np.pi / 2],
                "goal": [-x, length / 2, np.pi / 2],
                "radius": vehicle_radius,
            }
        )
    m = length / 2 + 1.0
    return {
        "name": f"crossing-{n}",
        "description": f"two groups of {east} and {north} vehicles crossing to mirrored lanes",
        "workspace": [-m, -m, m, m],
        "limits": _limits(2.0, 2.0),
        "vehicles": vehicles,
    }


def random_scene(
    n: int,
    *,
    seed: int = 0,
    density: float = 0.02,
    obstacles: int = 0,
    vehicle_radius: float = 0.25,
    min_distance: float = 3.0,
) -> dict[str, Any]:
    """Random poses in a square sized so that ``n / area == density`` (vehicles per m^2).

    Start-goal pairs are at least ``min_distance`` apart; all draws come from one seeded
    generator, so the same arguments give the same scenario.
    """
    import numpy as np  # here, not at import: `fleetplan --help` stays numpy-free

    rng = np.random.default_rng(seed)
    side = float(np.sqrt(n / density))
    sep = 2 * vehicle_radius + 0.1
    obs = []
    for _ in range(obstacles):
        obs.append(
            {
                "circle": {
                    "center": rng.uniform(0.15 * side, 0.85 * side, 2).tolist(),
                    "radius": float(rng.uniform(0.3, 0.8)),
                }
            }
        )

    def free(p: np.ndarray, taken: list[np.ndarray]) -> bool:
        margin = vehicle_radius + 0.2
        if not (margin <= p[0] <= side - margin and margin <= p[1] <= side - margin):
            return False
        for o in obs:
            c = np.asarray(o["circle"]["center"])
            if np.hypot(*(p - c)) < o["circle"]["radius"] + vehicle_radius + 0.5:
                return False
        return all(np.hypot(*(p - q)) >= 2 * sep for q in taken)

    starts: list[np.ndarray] = []
    goals: list[np.ndarray] = []
    vehicles = []
    for k in range(n):
        for _ in range(10000):
            s = rng.uniform(0, side, 2)
            g = rng.uniform(0, side, 2)
            if (
                np.hypot(*(g - s)) >= min(min_distance, 0.5 * side)
                and free(s, starts)
                and free(g, goals)
            ):
                break
        else:
            raise ValueError(f"density: could not place {n} vehicles at density {density}")
        starts.append(s)
        goals.append(g)
        heading = float(np.arctan2(*(g - s)[::-1]))
        h0 = float(np.mod(heading + rng.normal(0, 0.6) + np.pi, 2 * np.pi) - np.pi)
        h1 = float(np.mod(heading + rng.normal(0, 0.6) + np.pi, 2 * np.pi) - np.pi)
        vehicles.append(
            {
                "id": f"r{k}",
                "start": [*s.tolist(), h0],
                "goal": [*g.tolist(), h1],
                "radius": vehicle_radius,
            }
        )
    return {
        "name": f"random-{n}-s{seed}",
        "description": f"{n} random vehicles, density {density} 1/m^2, {obstacles} obstacles, seed {seed}",
        "workspace": [0.0, 0.0, side, side],
        "limits": _limits(2.0, 2.0),
        "vehicles": vehicles,
        "obstacles": obs,
        "planner": {"seed": seed},
    }


def generate(kind: str, n: int, **options: Any) -> dict[str, Any]:
    """A scenario document of ``kind`` (one of :data:`KINDS`) with ``n`` vehicles."""
    if kind == "swap":
        return swap(n, **{k: v for k, v in options.items() if k in ("vehicle_radius",)})
    if kind == "crossing":
        return crossing(n, **{k: v for k, v in options.items() if k in ("vehicle_radius",)})
    if kind == "random":
        return random_scene(n, **options)
    raise ValueError(f"kind: must be one of {', '.join(KINDS)}, got {kind!r}")


def _cmd_generate(args: argparse.Namespace) -> int:
    import yaml

    from fleetplan.cli.app import InputError
    from fleetplan.model.result import atomic_write_text
    from fleetplan.model.scenario import Scenario

    opts: dict[str, Any] = {"vehicle_radius": args.radius}
    if args.kind == "random":
        opts.update(seed=args.seed, density=args.density, obstacles=args.obstacles)
    try:
        doc = generate(args.kind, args.vehicles, **opts)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    Scenario.from_dict(doc)  # what we write must load
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    if args.out:
        atomic_write_text(args.out, text)
        if not args.quiet:
            print(f"wrote {args.out}")
    else:
        print(text, end="")
    return 0


def _register(add: Any) -> None:
    p = add("generate", _cmd_generate, "write a generated scenario (swap, crossing, random)")
    p.add_argument("kind", choices=KINDS)
    p.add_argument("-n", "--vehicles", type=int, required=True)
    p.add_argument("-o", "--out", help="scenario file to write (default: print it)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--density", type=float, default=0.02, help="vehicles per m^2 (random)")
    p.add_argument("--obstacles", type=int, default=0, help="random circular obstacles (random)")
    p.add_argument("--radius", type=float, default=0.25, help="vehicle radius in m")


COMMANDS = [_register]
