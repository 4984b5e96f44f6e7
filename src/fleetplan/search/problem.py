"""The problem the search solves, compiled once from a scenario's typed parts.

A :class:`Problem` is all a strategy reads about the world: the vehicles and their limits (as
model objects and as the cost's :class:`~fleetplan.search.cost.VehicleSpec`), the obstacle
field, the separation matrix, each vehicle's initial route (its encoding) and the settings of
the cost and the swarm. It is frozen; what changes during a search (route shapes, timing
bounds, decision vectors) travels in a :class:`~fleetplan.search.candidate.Candidate`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.config import PlannerConfig
from fleetplan.model.limits import Limits
from fleetplan.model.obstacles import Circle, Polygon
from fleetplan.model.vehicle import Vehicle
from fleetplan.routing.via import initial_encodings
from fleetplan.search.cost import CostSettings, VehicleSpec
from fleetplan.search.swarm import SwarmSettings

FloatArray = NDArray[np.float64]

CHORD_DEVIATION = 2.0e-3  # m, see search_step


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem of ``V`` vehicles (see the module docstring).

    ``separation`` ``(V, V)`` least centre distances (m, zero diagonal, read-only);
    ``starts`` / ``goals`` ``(V, 3)`` body poses (m, m, rad); ``encodings`` the initial routes;
    ``timing``: whether departure delays and speed scales are searched.
    """

    name: str
    vehicles: tuple[Vehicle, ...]
    limits: tuple[Limits, ...]
    specs: tuple[VehicleSpec, ...]
    obstacles: ObstacleField
    separation: FloatArray
    starts: FloatArray
    goals: FloatArray
    encodings: tuple[VehicleEncoding, ...]
    cost: CostSettings
    swarm: SwarmSettings
    timing: bool

    @classmethod
    def from_model(
        cls,
        name: str,
        vehicles: Sequence[Vehicle],
        limits: Sequence[Limits],
        obstacles: Sequence[Circle | Polygon],
        workspace: tuple[float, float, float, float] | None,
        separation: FloatArray,
        config: PlannerConfig,
    ) -> Problem:
        """Compile the problem: ``limits`` one per vehicle, ``separation`` ``(V, V)`` (m)."""
        field = ObstacleField.from_model(obstacles, workspace)
        specs = tuple(VehicleSpec.from_model(v, lim) for v, lim in zip(vehicles, limits))
        sep = np.array(separation, dtype=float)
        sep.setflags(write=False)
        # A turn on the spot needs room: the radius of a full-speed turn, v_max^2 / a_r_max.
        encodings = tuple(
            e.with_scale(s.v_max**2 / s.a_r_max)
            for e, s in zip(initial_encodings(vehicles, sep, field), specs)
        )
        return cls(
            name=name,
            vehicles=tuple(vehicles),
            limits=tuple(limits),
            specs=specs,
            obstacles=field,
            separation=sep,
            starts=_poses([v.start for v in vehicles]),
            goals=_poses([v.goal for v in vehicles]),
            encodings=encodings,
            cost=cost_settings(config, specs),
            swarm=SwarmSettings(
                config.particles,
                config.iterations,
                config.c0,
                config.c1,
                config.c2,
                config.velocity_clamp,
            ),
            timing=config.timing != "off",
        )

    @property
    def size(self) -> int:
        """Number of vehicles V."""
        return len(self.vehicles)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.specs)


def _poses(poses: Sequence[tuple[float, float, float]]) -> FloatArray:
    out = np.asarray(poses, dtype=float).reshape(-1, 3)
    out.setflags(write=False)
    return out


def cost_settings(config: PlannerConfig, specs: Sequence[VehicleSpec]) -> CostSettings:
    """The cost's settings from the planner's: its kind, grid, time step and weights."""
    return CostSettings(
        kind=config.cost,
        nodes_per_piece=config.nodes_per_piece,
        dt_check=search_step(config.dt_check, specs),
        k_t=config.k_t,
        k_nd_restricted=config.k_nd_restricted,
        k_nd_safe=config.k_nd_safe,
    )


def search_step(
    dt_check: float, specs: Sequence[VehicleSpec], deviation: float = CHORD_DEVIATION
) -> float:
    """Time step of the search's separation check (s): ``dt_check`` or coarser.

    Between two samples the check takes each vehicle along its chord and subtracts the bound
    a_max dt^2 / 8 on its distance from the chord, so any step is safe; the step is widened as
    long as that bound stays under ``deviation`` (m), because sampling cost grows with 1/dt.
    """
    a_max = max((s.a_bound for s in specs), default=1.0)
    return float(max(dt_check, min(0.1, np.sqrt(8.0 * deviation / a_max))))
