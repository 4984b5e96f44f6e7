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
from fleetplan.model.vehicle import Footprint, Vehicle
from fleetplan.routing.via import initial_encodings
from fleetplan.search.bodies import Body
from fleetplan.search.cost import CostSettings, VehicleSpec
from fleetplan.search.swarm import SwarmSettings

FloatArray = NDArray[np.float64]

CHORD_DEVIATION = 2.0e-3  # m, see search_step


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem of ``V`` vehicles (see the module docstring).

    ``separation`` ``(V, V)`` least pose distances (m, zero diagonal, read-only; for two disc
    vehicles it holds their bodies apart too); ``footprints`` one per vehicle (None: a disc),
    ``bodies`` their discs as the search checks them (:mod:`fleetplan.search.bodies`) and
    ``min_clearance`` (m) the least distance between two bodies; ``pose_rule``: whether a pose
    distance is asked of rectangles as well (``min_separation``); ``contact`` ``(V, V)`` (m):
    the pose distance beyond which two vehicles cannot touch, whatever their headings (the
    separation for two discs), for the heuristics that ask who is in whose way. ``vehicles``
    are the scenario's as the routes see them: a rectangle as a disc about its pose
    (:func:`route_radius`; the cost's :class:`VehicleSpec` keeps 0 and the footprint);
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
    footprints: tuple[Footprint | None, ...] = ()
    bodies: tuple[Body, ...] = ()
    min_clearance: float = 0.0
    pose_rule: bool = False
    contact: FloatArray | None = None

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
        bodies: BodySetup | None = None,
    ) -> Problem:
        """Compile the problem: ``limits`` one per vehicle, ``separation`` ``(V, V)`` (m),
        ``bodies`` the footprints and body rules (default: every vehicle its disc)."""
        setup = bodies or BodySetup((None,) * len(vehicles))
        field = ObstacleField.from_model(obstacles, workspace)
        specs = tuple(
            VehicleSpec.from_model(v, lim, fp)
            for v, lim, fp in zip(vehicles, limits, setup.footprints)
        )
        sep = _frozen(separation)
        search_bodies = tuple(body_of(v, fp) for v, fp in zip(vehicles, setup.footprints))
        contact = _frozen(contact_matrix(sep, search_bodies, setup.min_clearance))
        routed = [
            v if fp is None else v.model_copy(update={"radius": route_radius(v, fp, field)})
            for v, fp in zip(vehicles, setup.footprints)
        ]
        # A turn on the spot needs room: the radius of a full-speed turn, v_max^2 / a_r_max.
        encodings = tuple(
            e.with_scale(s.v_max**2 / s.a_r_max)
            for e, s in zip(initial_encodings(routed, contact, field), specs)
        )
        return cls(
            name=name,
            vehicles=tuple(routed),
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
            footprints=tuple(setup.footprints),
            bodies=search_bodies,
            min_clearance=float(setup.min_clearance),
            pose_rule=setup.pose_rule,
            contact=contact,
        )

    @property
    def contacts(self) -> FloatArray:
        """``contact`` ``(V, V)`` (m), the separation where the problem was built without it."""
        return self.separation if self.contact is None else self.contact

    @property
    def size(self) -> int:
        """Number of vehicles V."""
        return len(self.vehicles)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.specs)


@dataclass(frozen=True)
class BodySetup:
    """The scenario's bodies: one footprint per vehicle (None: a disc), ``min_clearance`` (m)
    and whether ``min_separation`` asks a pose distance of rectangles too."""

    footprints: tuple[Footprint | None, ...]
    min_clearance: float = 0.0
    pose_rule: bool = False


def body_of(vehicle: Vehicle, footprint: Footprint | None) -> Body:
    """The search's body of ``vehicle``: its disc, or the discs covering its ``footprint``."""
    if footprint is None:
        return Body.disc(vehicle.radius)
    offsets, radius = footprint.covering()
    return Body.cover(offsets, radius, footprint.reach)


def route_radius(vehicle: Vehicle, footprint: Footprint, field: ObstacleField) -> float:
    """The disc about the pose (m) that the routes keep clear for a rectangle body.

    The routes sample poses without headings, so the disc that clears the body at any heading
    is its reach; where that disc does not fit at the start or the goal (CL-CBS's cars start
    with a corner on the map edge), the half width. The search's covering discs then fit the
    whole body, and the final check judges the rectangle.
    """
    ends = np.array([vehicle.start[:2], vehicle.goal[:2]], dtype=float)[None]
    if field.empty or float(field.clearance(ends, footprint.reach).worst[0]) >= 0.0:
        return float(footprint.reach)
    return 0.5 * float(footprint.width)


def contact_matrix(separation: FloatArray, bodies: Sequence[Body], clearance: float) -> FloatArray:
    """Pose distance ``(V, V)`` (m) beyond which two bodies cannot come within ``clearance``:
    the separation, or for a pair with a rectangle the sum of reaches plus the clearance."""
    reach = np.array([b.reach for b in bodies], dtype=float)
    rect = np.array([b.rectangle for b in bodies], dtype=bool)
    out = np.asarray(separation, dtype=float).copy()
    either = rect[:, None] | rect[None, :]
    body = reach[:, None] + reach[None, :] + clearance
    out[either] = np.maximum(out, body)[either]
    np.fill_diagonal(out, 0.0)
    return out


def _frozen(a: FloatArray) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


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
