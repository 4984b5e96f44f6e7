"""A scenario's ``map:``: a ROS occupancy-grid map whose occupied cells become obstacles.

File forms::

    map: site.yaml                 # a map_server / Nav2 map YAML, relative to the scenario file
    map:
      file: site.yaml
      unknown_is_obstacle: true    # default: unknown cells are obstacles too
      tolerance: 0.05              # m; how much simplification may grow an obstacle
                                   # (default: one cell; 0: the cells exactly)

The map is read (:func:`fleetplan.io.ros_map.read_ros_map`) and turned into hole-free polygons
(:func:`fleetplan.model.occupancy.occupancy_polygons`) while the scenario is validated; the
scenario appends them to its ``obstacles`` and takes the map's extent as its ``workspace`` when
none is given. A relative path is taken from the scenario file's folder, or from the current
directory for a scenario that did not come from a file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np
from pydantic import PrivateAttr, ValidationInfo, model_validator

from fleetplan.io.errors import ScenarioError
from fleetplan.io.ros_map import OccupancyMap, read_ros_map
from fleetplan.model.errors import fail
from fleetplan.model.fields import Flag, Name, NonNegativeNumber, SchemaModel
from fleetplan.model.obstacles import Polygon
from fleetplan.model.occupancy import occupancy_polygons

__all__ = ["BASE_DIR", "MapSource", "SiteMap"]

#: The validation context key holding the folder relative map paths start from.
BASE_DIR = "base_dir"


@dataclass(frozen=True)
class SiteMap:
    """A loaded ``map:``: the grid, where its YAML is, and the obstacles made of it."""

    grid: OccupancyMap
    path: Path
    polygons: tuple[Polygon, ...]
    unknown_is_obstacle: bool
    tolerance: float

    @property
    def obstacle_mask(self) -> np.ndarray:
        """Cells that are obstacles ``(rows, cols)``, row 0 at the bottom."""
        if self.unknown_is_obstacle:
            return self.grid.occupied | self.grid.unknown
        return self.grid.occupied

    def blocked_cell(self, xy: np.ndarray) -> tuple[str, tuple[float, float]] | None:
        """For a point ``(2,)`` in an obstacle cell: its kind (``occupied``, ``unknown``) and
        centre (m); None when the cell is free or outside the map."""
        r, c = self.grid.cell_index(np.asarray(xy, dtype=float).reshape(1, 2))
        row, col = int(r[0]), int(c[0])
        if row < 0:
            return None
        if self.grid.occupied[row, col]:
            return "occupied", self.grid.cell_center(row, col)
        if self.unknown_is_obstacle and self.grid.unknown[row, col]:
            return "unknown", self.grid.cell_center(row, col)
        return None


class MapSource(SchemaModel):
    """The ``map:`` entry; validating it loads the map (see the module docstring)."""

    file: Name
    unknown_is_obstacle: Flag = True
    tolerance: NonNegativeNumber | None = None

    _site: SiteMap | None = PrivateAttr(default=None)

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        if isinstance(data, (str, os.PathLike)):
            return {"file": os.fspath(data)}
        return data

    @model_validator(mode="after")
    def _load(self, info: ValidationInfo) -> Self:
        base = (info.context or {}).get(BASE_DIR)
        path = Path(base if base is not None else Path.cwd()) / self.file
        try:
            grid = read_ros_map(path, field="map")
        except ScenarioError as err:
            fail(err.reason, field=err.field.removeprefix("map").lstrip(".") or None)
        tolerance = grid.resolution if self.tolerance is None else self.tolerance
        mask = grid.occupied | grid.unknown if self.unknown_is_obstacle else grid.occupied
        shapes = occupancy_polygons(mask, grid.resolution, grid.origin[:2], tolerance)
        polygons = tuple(
            Polygon.model_construct(vertices=tuple(map(tuple, s.exterior.coords[:-1])))
            for s in shapes
        )
        self._site = SiteMap(grid, path, polygons, self.unknown_is_obstacle, tolerance)
        return self

    @property
    def site(self) -> SiteMap | None:
        """The loaded map (None only for a model built without validation)."""
        return self._site

    def to_dict(self) -> str | dict[str, Any]:
        """File form: the bare path when every other key has its default."""
        if self.unknown_is_obstacle and self.tolerance is None:
            return self.file
        out: dict[str, Any] = {"file": self.file, "unknown_is_obstacle": self.unknown_is_obstacle}
        if self.tolerance is not None:
            out["tolerance"] = self.tolerance
        return out
