"""Scenario generators for tests and benchmarks (``fleetplan generate``), all seeded.

* ``swap``: N vehicles evenly on a circle, each driving to the opposite point; every straight
  line meets in the centre, so the plan must bend paths or stagger departures.
* ``crossing``: two groups in lanes crossing to mirrored lanes at right angles.
* ``random``: random starts and goals in a rectangle sized for a given density (vehicles per
  square metre of free area), optionally with random circular obstacles, rejection-sampled so
  that the scenario is valid (separation at starts and goals, clear of obstacles and walls).

Each returns a scenario document (a dict for ``Scenario.from_dict``); ``fleetplan generate``
(:mod:`fleetplan.cli.generate`) writes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

KINDS = ("swap", "crossing", "random")


def _limits(v_max: float, a_max: float) -> dict[str, float]:
    return {"v_max": v_max, "a_t_max": a_max, "a_r_max": a_max}


def swap(n: int, *, radius_m: float | None = None, vehicle_radius: float = 0.25) -> dict[str, Any]:
    """N vehicles on a circle, each to the antipodal point, facing its direction of travel."""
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
    rng = np.random.default_rng(seed)
    side = float(np.sqrt(n / density))
    room = _Room(side, _random_obstacles(rng, obstacles, side), vehicle_radius)
    starts: list[np.ndarray] = []
    goals: list[np.ndarray] = []
    vehicles = []
    for k in range(n):
        pair = _draw_start_goal(rng, room, starts, goals, min(min_distance, 0.5 * side))
        if pair is None:
            raise ValueError(f"density: could not place {n} vehicles at density {density}")
        s, g = pair
        starts.append(s)
        goals.append(g)
        # Face roughly along the straight line from start to goal.
        heading = float(np.arctan2(*(g - s)[::-1]))
        h0 = _wrap_angle(heading + rng.normal(0, 0.6))
        h1 = _wrap_angle(heading + rng.normal(0, 0.6))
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
        "obstacles": room.obstacles,
        "planner": {"seed": seed},
    }


@dataclass(frozen=True)
class _Room:
    """The square ``[0, side]^2`` (m) with circular obstacles (scenario documents), for vehicles
    of radius ``vehicle_radius`` (m)."""

    side: float
    obstacles: list[dict[str, Any]]
    vehicle_radius: float

    def free(self, p: np.ndarray, taken: list[np.ndarray]) -> bool:
        """Whether a vehicle at ``p`` (2,) keeps off the walls, the obstacles and the points
        already ``taken`` (each (2,)), with margins."""
        r = self.vehicle_radius
        margin = r + 0.2
        if not (margin <= p[0] <= self.side - margin and margin <= p[1] <= self.side - margin):
            return False
        for o in self.obstacles:
            c = np.asarray(o["circle"]["center"])
            if np.hypot(*(p - c)) < o["circle"]["radius"] + r + 0.5:
                return False
        sep = 2 * r + 0.1
        return all(np.hypot(*(p - q)) >= 2 * sep for q in taken)


def _random_obstacles(rng: np.random.Generator, count: int, side: float) -> list[dict[str, Any]]:
    """``count`` circles of radius 0.3 to 0.8 m centred in the middle 70 % of the square."""
    return [
        {
            "circle": {
                "center": rng.uniform(0.15 * side, 0.85 * side, 2).tolist(),
                "radius": float(rng.uniform(0.3, 0.8)),
            }
        }
        for _ in range(count)
    ]


def _draw_start_goal(
    rng: np.random.Generator,
    room: _Room,
    starts: list[np.ndarray],
    goals: list[np.ndarray],
    min_distance: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """A start and a goal, each (2,), at least ``min_distance`` (m) apart and free of the room
    and of the starts / goals already placed, by rejection sampling; None after 10000 tries."""
    for _ in range(10000):
        s = rng.uniform(0, room.side, 2)
        g = rng.uniform(0, room.side, 2)
        if np.hypot(*(g - s)) >= min_distance and room.free(s, starts) and room.free(g, goals):
            return s, g
    return None


def _wrap_angle(angle: float) -> float:
    """``angle`` (rad) wrapped into ``[-pi, pi)``."""
    return float(np.mod(angle + np.pi, 2 * np.pi) - np.pi)


def generate(kind: str, n: int, **options: Any) -> dict[str, Any]:
    """A scenario document of ``kind`` (one of :data:`KINDS`) with ``n`` vehicles."""
    if kind == "swap":
        return swap(n, **{k: v for k, v in options.items() if k in ("vehicle_radius",)})
    if kind == "crossing":
        return crossing(n, **{k: v for k, v in options.items() if k in ("vehicle_radius",)})
    if kind == "random":
        return random_scene(n, **options)
    raise ValueError(f"kind: must be one of {', '.join(KINDS)}, got {kind!r}")
