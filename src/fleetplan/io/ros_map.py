"""ROS occupancy-grid maps: the map_server / Nav2 map YAML and its PGM or PNG image.

The YAML (what ``map_saver`` writes and ``map_server`` reads)::

    image: site.pgm             # required; relative to the YAML's folder, or absolute
    resolution: 0.05            # m per cell, > 0
    origin: [-10.0, -5.0, 0.0]  # pose [x, y, yaw] of the LOWER-LEFT pixel (m, m, rad)
    negate: 0                   # 0/1 or false/true: swap white = free / black = occupied
    occupied_thresh: 0.65       # in [0, 1]
    free_thresh: 0.196          # in [0, 1], at most occupied_thresh
    mode: trinary               # optional: trinary (the default), scale or raw

Other keys (written by other tools) are ignored. The cells follow Nav2's ``map_io`` exactly:
a pixel's shade is the mean of its R, G, B channels (grey counts three times) over the largest
value, plus, in trinary mode only, its alpha channel; the occupancy is
``p = 1 - shade`` (``shade`` when ``negate``), that is ``(255 - value) / 255`` for an 8-bit grey
PGM. Then per mode:

- ``trinary``: occupied when ``p > occupied_thresh``, free when ``p < free_thresh``, else
  unknown;
- ``scale``: unknown when the pixel is not fully opaque; otherwise the cell value is 100 when
  ``p > occupied_thresh``, 0 when ``p < free_thresh``, else
  ``rint(100 (p - free_thresh) / (occupied_thresh - free_thresh))``;
- ``raw``: the cell value is ``round(255 shade)`` (thresholds and ``negate`` ignored), unknown
  above 100.

Scale and raw cell values are then read as Nav2's static costmap layer reads them by default
(``trinary_costmap: true``, ``lethal_threshold: 100``): 100 is occupied, -1 unknown, anything
else free. Row 0 of the image is the TOP of the map; the grids here have row 0 at the BOTTOM
(``y = origin y``), as ``nav_msgs/OccupancyGrid`` does. A nonzero origin yaw (a rotated map) is
refused: map_server documents that many parts of ROS ignore it, and a rotated grid has no
axis-aligned extent to serve as the workspace.

Every problem raises one :class:`~fleetplan.io.errors.ScenarioError` naming the field, under
the name the caller gives the map (``map.resolution: must be > 0``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fleetplan.io.documents import load_document, type_name
from fleetplan.io.errors import ScenarioError
from fleetplan.io.raster import Raster, read_raster

__all__ = ["MAP_MODES", "MapMetadata", "OccupancyMap", "classify", "read_map_yaml", "read_ros_map"]

#: The modes of map_server / Nav2; each is implemented.
MAP_MODES = ("trinary", "scale", "raw")

BoolGrid = NDArray[np.bool_]


@dataclass(frozen=True)
class MapMetadata:
    """The fields of a map YAML, checked; ``image`` resolved against the YAML's folder."""

    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str = "trinary"


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """A loaded map: boolean grids ``occupied`` and ``unknown`` ``(rows, cols)``, row 0 at the
    BOTTOM (cell ``(r, c)`` covers ``x`` in ``origin_x + [c, c + 1] resolution`` and ``y`` in
    ``origin_y + [r, r + 1] resolution``), read-only; ``path`` is the YAML file."""

    path: Path
    metadata: MapMetadata
    occupied: BoolGrid
    unknown: BoolGrid

    @property
    def resolution(self) -> float:
        """Cell size (m)."""
        return self.metadata.resolution

    @property
    def origin(self) -> tuple[float, float, float]:
        """Pose ``(x, y, yaw)`` of the lower-left corner of cell ``(0, 0)`` (m, m, rad)."""
        return self.metadata.origin

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return int(self.occupied.shape[0]), int(self.occupied.shape[1])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` (m) of the whole grid."""
        x0, y0, _ = self.origin
        rows, cols = self.shape
        return (x0, y0, x0 + cols * self.resolution, y0 + rows * self.resolution)

    def cell_index(self, xy: NDArray[np.floating]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Row and column ``(N,)`` of the cells holding points ``xy`` ``(N, 2)``; -1 outside."""
        x0, y0, _ = self.origin
        rows, cols = self.shape
        with np.errstate(invalid="ignore", over="ignore"):
            c = np.floor((xy[:, 0] - x0) / self.resolution)
            r = np.floor((xy[:, 1] - y0) / self.resolution)
        inside = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
        return np.where(inside, r, -1).astype(np.intp), np.where(inside, c, -1).astype(np.intp)

    def cell_center(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates (m) of the centre of cell ``(row, col)``."""
        x0, y0, _ = self.origin
        return (x0 + (col + 0.5) * self.resolution, y0 + (row + 0.5) * self.resolution)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyMap):
            return NotImplemented
        return (
            self.path == other.path
            and self.metadata == other.metadata
            and np.array_equal(self.occupied, other.occupied)
            and np.array_equal(self.unknown, other.unknown)
        )

    __hash__ = None  # type: ignore[assignment]


def read_ros_map(path: str | os.PathLike[str], field: str = "map") -> OccupancyMap:
    """Read a map YAML and its image; errors name ``field`` and the key (``map.image: ...``)."""
    meta = read_map_yaml(path, field)
    raster = read_raster(meta.image, f"{field}.image")
    occupied, unknown = classify(raster, meta)
    # Image row 0 is the top of the map; the grid's row 0 is its bottom (y = origin y).
    occupied, unknown = np.ascontiguousarray(occupied[::-1]), np.ascontiguousarray(unknown[::-1])
    occupied.flags.writeable = False
    unknown.flags.writeable = False
    return OccupancyMap(Path(path), meta, occupied, unknown)


def read_map_yaml(path: str | os.PathLike[str], field: str = "map") -> MapMetadata:
    """The checked fields of the map YAML at ``path`` (see the module docstring)."""
    try:
        doc = load_document(path)
    except ScenarioError as err:
        raise ScenarioError(field, str(err)) from None
    image = doc.get("image")
    if not isinstance(image, str) or not image.strip():
        why = "required" if "image" not in doc else f"must be a file name, got {type_name(image)}"
        raise ScenarioError(f"{field}.image", why)
    occupied = _fraction(doc, "occupied_thresh", field)
    free = _fraction(doc, "free_thresh", field)
    if free > occupied:
        raise ScenarioError(
            f"{field}.free_thresh", f"must be <= occupied_thresh ({free:g} > {occupied:g})"
        )
    mode = _mode(doc, field)
    if mode == "scale" and free == occupied:
        raise ScenarioError(f"{field}.free_thresh", "must be < occupied_thresh in scale mode")
    return MapMetadata(
        image=Path(path).parent / image,
        resolution=_resolution(doc, field),
        origin=_origin(doc, field),
        negate=_negate(doc, field),
        occupied_thresh=occupied,
        free_thresh=free,
        mode=mode,
    )


def _number(doc: Mapping[str, Any], key: str, field: str) -> float:
    if key not in doc:
        raise ScenarioError(f"{field}.{key}", "required")
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{field}.{key}", f"must be a number, got {type_name(value)}")
    if not math.isfinite(value):
        raise ScenarioError(f"{field}.{key}", "must be a finite number")
    return float(value)


def _fraction(doc: Mapping[str, Any], key: str, field: str) -> float:
    value = _number(doc, key, field)
    if not 0.0 <= value <= 1.0:
        raise ScenarioError(f"{field}.{key}", f"must be in [0, 1], got {value:g}")
    return value


def _resolution(doc: Mapping[str, Any], field: str) -> float:
    value = _number(doc, "resolution", field)
    if not value > 0.0:
        raise ScenarioError(f"{field}.resolution", f"must be > 0 (m per cell), got {value:g}")
    return value


def _origin(doc: Mapping[str, Any], field: str) -> tuple[float, float, float]:
    value = doc.get("origin")
    if not isinstance(value, list) or len(value) != 3:
        why = "required" if "origin" not in doc else "must be a list of 3 numbers [x, y, yaw]"
        raise ScenarioError(f"{field}.origin", why)
    x, y, yaw = (_number({"origin": v}, "origin", field) for v in value)
    if yaw != 0.0:
        raise ScenarioError(
            f"{field}.origin",
            f"yaw {yaw:g} rad: a rotated map is not supported (rotate the image, set yaw 0)",
        )
    return (x, y, 0.0)


def _negate(doc: Mapping[str, Any], field: str) -> bool:
    if "negate" not in doc:
        raise ScenarioError(f"{field}.negate", "required")
    value = doc["negate"]
    if value not in (0, 1) or not isinstance(value, (int, bool)):
        raise ScenarioError(f"{field}.negate", "must be 0, 1, false or true")
    return bool(value)


def _mode(doc: Mapping[str, Any], field: str) -> str:
    value = doc.get("mode", "trinary")
    if value is None:
        return "trinary"
    if not isinstance(value, str) or value not in MAP_MODES:
        shown = repr(value) if isinstance(value, str) else type_name(value)
        raise ScenarioError(f"{field}.mode", f"unknown mode {shown}; known: {', '.join(MAP_MODES)}")
    return value


def classify(raster: Raster, meta: MapMetadata) -> tuple[BoolGrid, BoolGrid]:
    """``(occupied, unknown)`` ``(rows, cols)`` of a raster (image row order kept).

    Every cell depends only on its channel sum, so the rule is evaluated once per possible sum
    (at most 4 x 65535 + 1 of them, in float64 as Nav2 does) and looked up per pixel.
    """
    with_alpha = meta.mode == "trinary" and raster.alpha is not None
    total = raster.channels.astype(np.int64).sum(axis=-1)
    count = raster.channels.shape[-1]
    if count == 1 and with_alpha:  # grey counts as R = G = B
        total, count = 3 * total, 3
    if with_alpha:
        total, count = total + raster.alpha, count + 1
    shade = np.arange(count * raster.maxval + 1, dtype=np.float64) / count / raster.maxval
    value = _cell_values(shade, meta)  # (sums,) OccupancyGrid values: -1, 0 .. 100
    occupied = (value >= 100)[total]
    unknown = (value == -1)[total]
    if meta.mode == "scale" and raster.alpha is not None:
        unknown |= raster.alpha < raster.maxval
        occupied &= ~unknown
    return occupied, unknown


def _cell_values(shade: NDArray[np.float64], meta: MapMetadata) -> NDArray[np.int64]:
    """``nav_msgs/OccupancyGrid`` values for each shade, as Nav2's ``loadMapFromFile``."""
    if meta.mode == "raw":
        percent = np.floor(shade * 255 + 0.5)  # std::round: halves away from zero
        return np.where(percent <= 100, percent, -1).astype(np.int64)
    occ = shade if meta.negate else 1.0 - shade
    o, f = meta.occupied_thresh, meta.free_thresh
    if meta.mode == "trinary":
        return np.where(o < occ, 100, np.where(occ < f, 0, -1)).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        between = np.rint((occ - f) / (o - f) * 100.0)
    return np.where(o < occ, 100, np.where(occ < f, 0, between)).astype(np.int64)
