"""Scenario files: the fleet, its limits, the obstacles and the planner settings.

A scenario is one YAML (or JSON, which YAML reads too) mapping; every length is in metres, every
time in seconds, every angle in radians with headings measured from the x-axis::

    name: paper-three-vehicles          # required, non-empty
    description: free text              # optional
    map: site.yaml                      # optional ROS occupancy-grid map, see model.sitemap
    workspace: [xmin, ymin, xmax, ymax] # optional (default: the map's extent, if any); every
                                        # start and goal body must lie inside (up to 1e-6 m)
    limits:                             # defaults for every vehicle
      v_max: 2.0                        # m/s, > 0, required
      a_t_max: 2.0                      # m/s^2 tangential, > 0, required
      a_r_max: 2.0                      # m/s^2 radial (centripetal), > 0, required
      friction_ellipse: false           # true: (a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1, eq. (24)
      yaw_rate_max: null                # rad/s, > 0 when given
      curvature_max: null               # 1/m, > 0 when given
      allow_reverse: false
    footprint: {front: 2.0, rear: 1.0, width: 2.0}  # optional default body of every vehicle
                                        # that gives neither radius nor footprint (see below)
    min_separation: 0.38                # m, between poses (centre to centre), every pair;
                                        # optional, see "Bodies" below
    min_clearance: 0.0                  # m, >= 0: least distance between any two bodies
    vehicles:                           # 1 to 1000 vehicles
      - id: v1                          # non-empty, unique
        start: [0.5, 0.0, 0.0]          # [x, y, heading]
        goal: [2.0, 2.0, 0.0]
        radius: 0.0                     # m, >= 0: a disc about the pose; or instead
        # footprint: {front: F, rear: B, width: W}   # m: a rectangle (not both)
        limits: {v_max: 1.5}            # optional per-vehicle override of any limit
    obstacles:                          # optional
      - circle: {center: [x, y], radius: r}
      - polygon: [[x, y], [x, y], [x, y]]   # simple, non-zero area, either orientation
    planner: {seed: 0, particles: 30, iterations: 50}  # optional, see PlannerConfig

Bodies. A vehicle is a disc of ``radius`` centred on its pose, or a rectangle ``footprint``:
``x in [-rear, front]``, ``y in [-width/2, width/2]`` in the body frame, x along the body heading
(the path tangent forwards, the opposite in reverse), the pose at the origin (a car's rear axle);
``front, rear >= 0`` with ``front + rear > 0``, ``width > 0``. A vehicle giving neither takes the
scenario's ``footprint`` if there is one, else it is a disc of radius 0 (a point). No point of a
body may be inside an obstacle or (by more than 1e-6 m) outside the workspace. Two bodies stay at
least ``min_clearance`` apart at every instant; ``min_separation``, when given, bounds the pose
distance as well. So two discs keep their poses ``max(min_separation, r_i + r_j +
min_clearance)`` apart (:meth:`Scenario.separation`), and a pair with a rectangle keeps its
poses ``min_separation`` apart (0 without it) and its bodies ``min_clearance`` apart.

Every mapping rejects unknown keys, every number must be finite, and types are strict: ``"2"``
is not a number and ``true`` is not 1 (an integer is fine where a float is expected). YAML 1.2
exponent floats such as ``1e-3`` (common in JSON) are read as numbers, not strings.

The check happens once, here, at the boundary: any problem raises one :class:`ScenarioError`
whose one-line message names the field, e.g. ``vehicles[1].limits.v_max: must be > 0``. Code
that receives a :class:`Scenario` may trust it.

Reading the file and telling its format belong to :mod:`fleetplan.io`: the loaders below hand
any document to :func:`fleetplan.io.loader.scenario_document`, which converts the other formats
it knows into this schema first. The parts of the schema live in
:mod:`~fleetplan.model.limits`, :mod:`~fleetplan.model.vehicle`, :mod:`~fleetplan.model.obstacles`,
:mod:`~fleetplan.model.sitemap` (the ``map:``) and :mod:`~fleetplan.model.config`, and are
importable from here.

A ``map:`` adds the map's obstacle polygons after the file's own ``obstacles`` (so the planner
and the verifier see polygons only; :attr:`Scenario.own_obstacles` are the file's) and, without a
``workspace``, makes the map's extent the workspace; :attr:`Scenario.site_map` keeps the grid and
the YAML's path for pictures. :meth:`Scenario.to_dict` writes the ``map:`` entry as given, not its
polygons or its extent.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from typing import Any, Self

import numpy as np
from pydantic import (
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from fleetplan.io.clcbs import Adjustment
from fleetplan.io.documents import parse_document
from fleetplan.io.loader import ScenarioDocument, read_scenario_document, scenario_document
from fleetplan.model.config import PlannerConfig
from fleetplan.model.consistency import check_consistency, separation_matrix
from fleetplan.model.errors import ScenarioError, fail, scenario_error
from fleetplan.model.fields import Bounds, Name, NonNegativeNumber, SchemaModel, Text
from fleetplan.model.limits import Limits, LimitsOverride
from fleetplan.model.obstacles import Circle, Obstacle, Polygon
from fleetplan.model.sitemap import BASE_DIR, MapSource, SiteMap
from fleetplan.model.vehicle import Footprint, Vehicle

__all__ = [
    "MAX_VEHICLES",
    "Adjustment",
    "Circle",
    "Footprint",
    "Limits",
    "LimitsOverride",
    "MapSource",
    "Obstacle",
    "PlannerConfig",
    "Polygon",
    "Scenario",
    "ScenarioError",
    "Vehicle",
]

_log = logging.getLogger(__name__)

MAX_VEHICLES = 1000


class Scenario(SchemaModel):
    """A validated planning problem; see the module docstring for the file schema."""

    name: Name
    description: Text = ""
    # Before workspace and obstacles: their validators read the loaded map.
    map: MapSource | None = None
    workspace: Bounds | None = Field(default=None, validate_default=True)
    limits: Limits
    footprint: Footprint | None = None
    min_separation: NonNegativeNumber | None = None
    min_clearance: NonNegativeNumber = 0.0
    vehicles: tuple[Vehicle, ...]
    obstacles: tuple[Obstacle, ...] = Field(default=(), validate_default=True)
    planner: PlannerConfig = Field(default_factory=PlannerConfig)

    # What the conversion of another format changed to make the scenario valid (see
    # :attr:`adjustments`); not part of the file schema.
    _adjustments: tuple[Adjustment, ...] = PrivateAttr(default=())

    # -- field checks ------------------------------------------------------------------------

    @field_validator("description", "obstacles", "planner", mode="before")
    @classmethod
    def _null_is_default(cls, value: Any, info: ValidationInfo) -> Any:
        # ``description:`` with nothing after it is null in YAML; read it as "not given".
        if value is None:
            return {"description": "", "obstacles": (), "planner": {}}[info.field_name]
        return value

    @field_validator("vehicles", mode="before")
    @classmethod
    def _vehicle_count(cls, value: Any) -> Any:
        # Checked before the items so that a huge list is refused without validating it.
        if isinstance(value, (list, tuple)):
            if not value:
                fail("must list at least one vehicle")
            if len(value) > MAX_VEHICLES:
                fail(f"at most {MAX_VEHICLES} vehicles (got {len(value)})")
        return value

    @field_validator("workspace")
    @classmethod
    def _ordered_bounds(cls, value: tuple[float, float, float, float] | None) -> Any:
        if value is not None and not (value[0] < value[2] and value[1] < value[3]):
            fail("must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")
        return value

    @field_validator("workspace")
    @classmethod
    def _map_extent(cls, value: Any, info: ValidationInfo) -> Any:
        site = _site_of(info)
        return site.grid.extent if value is None and site is not None else value

    @field_validator("obstacles")
    @classmethod
    def _map_obstacles(cls, value: tuple[Obstacle, ...], info: ValidationInfo) -> Any:
        # The map's polygons follow the file's own obstacles, so their indices stay as written.
        site = _site_of(info)
        return value if site is None else value + site.polygons

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        indices = range(len(self.vehicles))
        check_consistency(
            self.vehicles,
            self.workspace,
            self.obstacles,
            self.min_separation,
            self.site_map,
            [self.vehicle_limits(i) for i in indices],
            [self.vehicle_footprint(i) for i in indices],
            self.min_clearance,
        )
        return self

    # -- loading -----------------------------------------------------------------------------

    @classmethod
    def from_file(cls, path: str | os.PathLike[str], **clcbs_options: Any) -> Scenario:
        """Read a YAML or JSON scenario file; every problem raises :class:`ScenarioError`.

        A file in another format the loader reads (a CL-CBS benchmark instance) is converted
        with ``clcbs_options`` (:func:`fleetplan.io.clcbs.convert_clcbs`'s keywords, refused for
        a fleetplan scenario) and named after the file's stem; its errors name the instance's
        own fields (``agents[3].start``). A bad option value raises ``ValueError``.
        """
        return cls.from_document(read_scenario_document(path, **clcbs_options))

    @classmethod
    def from_text(cls, text: str) -> Scenario:
        """Parse a scenario from YAML or JSON text."""
        return cls.from_document(scenario_document(parse_document(text, "<text>"), "<text>"))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], **clcbs_options: Any) -> Scenario:
        """Validate an already parsed document (the file schema, or a format the loader
        converts, with ``clcbs_options`` as for :meth:`from_file`)."""
        return cls.from_document(scenario_document(data, "<document>", **clcbs_options))

    @classmethod
    def from_document(cls, document: ScenarioDocument) -> Scenario:
        """Validate a document from :mod:`fleetplan.io.loader`; errors in its own words."""
        try:
            scenario = cls.model_validate(
                dict(document.data), context={BASE_DIR: document.base_dir}
            )
        except ValidationError as exc:
            raise document.restate(scenario_error(exc)) from None
        except ScenarioError as exc:
            raise document.restate(exc) from None
        except RecursionError:
            raise ScenarioError(document.source, "nesting too deep") from None
        except Exception as exc:
            # A bug in these validators; still keep the promise of a single error type.
            _log.exception("internal error while validating a scenario")
            raise ScenarioError(
                document.source,
                f"internal error ({type(exc).__name__}: {exc}); please report this bug",
            ) from exc
        scenario._adjustments = tuple(document.adjustments)
        return scenario

    # -- queries -----------------------------------------------------------------------------

    @property
    def site_map(self) -> SiteMap | None:
        """The loaded ``map:`` (grid, YAML path, its obstacles), or None without one."""
        return None if self.map is None else self.map.site

    @property
    def own_obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles the scenario lists itself: ``obstacles`` without the map's."""
        site = self.site_map
        return self.obstacles if site is None else self.obstacles[: -len(site.polygons) or None]

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(v.id for v in self.vehicles)

    @property
    def adjustments(self) -> tuple[Adjustment, ...]:
        """What the loader's conversion changed so that the start and goal bodies fit (a CL-CBS
        instance: obstacle radii and map edges, :func:`fleetplan.io.clcbs.clcbs_conversion`),
        one :class:`~fleetplan.io.clcbs.Adjustment` each (``field``, ``old``, ``new``,
        ``reason``; ``to_dict()`` for JSON); empty for a scenario read as written. Kept by
        :meth:`with_planner` and counted by ``==``; not written by :meth:`to_dict`, which writes
        the changed values."""
        return self._adjustments

    def vehicle_footprint(self, i: int) -> Footprint | None:
        """The rectangle of ``vehicles[i]``: its own ``footprint``, else the scenario's default
        unless it gives ``radius`` itself; None for a disc vehicle (radius ``vehicles[i].radius``)."""
        vehicle = self.vehicles[i]
        if vehicle.footprint is not None or vehicle.radius_given:
            return vehicle.footprint
        return self.footprint

    def vehicle_limits(self, i: int) -> Limits:
        """The limits of ``vehicles[i]``: the defaults with its override applied."""
        override = self.vehicles[i].limits
        return self.limits if override is None else override.applied_to(self.limits)

    def separation(self, i: int, j: int) -> float:
        """Least allowed pose (reference point) distance (m) of vehicles ``i`` and ``j``; 0 for
        ``i == j``.

        Two discs: ``max(min_separation or 0, r_i + r_j + min_clearance)``. A pair with a
        rectangle: ``min_separation``, or 0 without it (its bodies are kept ``min_clearance``
        apart by the body rule instead).
        """
        indices = range(len(self.vehicles))
        if indices[i] == indices[j]:  # also raises IndexError for a bad index
            return 0.0
        floor = 0.0 if self.min_separation is None else self.min_separation
        if self.vehicle_footprint(i) is not None or self.vehicle_footprint(j) is not None:
            return floor
        radii = self.vehicles[i].radius + self.vehicles[j].radius
        return max(floor, radii + self.min_clearance)

    def separation_matrix(self) -> np.ndarray:
        """:meth:`separation` for every pair; shape ``(V, V)``, symmetric, zero diagonal."""
        indices = range(len(self.vehicles))
        rectangles = np.array([self.vehicle_footprint(i) is not None for i in indices])
        radii = np.array([0.0 if r else v.radius for v, r in zip(self.vehicles, rectangles)])
        return separation_matrix(radii, self.min_separation, self.min_clearance, rectangles)

    # -- writing -----------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The scenario in the file schema (JSON/YAML-ready); ``from_dict`` reads it back equal."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        site = self.site_map
        if self.map is not None:
            out["map"] = self.map.to_dict()
        if self.workspace is not None and (site is None or self.workspace != site.grid.extent):
            out["workspace"] = list(self.workspace)
        out["limits"] = self.limits.model_dump(mode="json")
        if self.footprint is not None:
            out["footprint"] = self.footprint.to_dict()
        if self.min_separation is not None:
            out["min_separation"] = self.min_separation
        if self.min_clearance:
            out["min_clearance"] = self.min_clearance
        out["vehicles"] = [self._vehicle_dict(i) for i in range(len(self.vehicles))]
        out["obstacles"] = [o.to_dict() for o in self.own_obstacles]
        out["planner"] = self.planner.model_dump(mode="json")
        return out

    def _vehicle_dict(self, i: int) -> dict[str, Any]:
        """``vehicles[i]`` in the file schema; one that takes the default footprint gives no
        radius, so that it takes it again when read back."""
        vehicle = self.vehicles[i]
        out = vehicle.to_dict()
        if self.footprint is not None and vehicle.footprint is None and not vehicle.radius_given:
            del out["radius"]
        return out

    def with_planner(self, **overrides: Any) -> Scenario:
        """A copy with some :class:`PlannerConfig` fields replaced (validated)."""
        try:
            planner = PlannerConfig.model_validate({**self.planner.model_dump(), **overrides})
        except ValidationError as exc:
            raise scenario_error(exc, prefix=("planner",)) from None
        # The planner takes no part in the cross-field checks, so a copy stays valid.
        return self.model_copy(update={"planner": planner})


def _site_of(info: ValidationInfo) -> SiteMap | None:
    """The map loaded by the ``map`` field's validation (None: no map, or a bad one)."""
    source = info.data.get("map")
    return source.site if isinstance(source, MapSource) else None
