"""The picture of a scenario's occupancy map, drawn under the plan.

Cells are shaded as map_server's own images are: free white, unknown grey, occupied dark. The
grid (:class:`fleetplan.io.ros_map.OccupancyMap`) has row 0 at the BOTTOM (``y = origin y``);
pictures have row 0 at the TOP, so the rows are flipped once here and every consumer (matplotlib
with ``origin="upper"``, the HTML player's ``drawImage``) draws the picture top row first over
the map's extent.
"""

from __future__ import annotations

import base64
import io
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fleetplan.io.ros_map import OccupancyMap

__all__ = [
    "FREE_SHADE",
    "MAX_SIDE_PX",
    "OCCUPIED_SHADE",
    "UNKNOWN_SHADE",
    "draw_map",
    "map_picture",
    "map_shades",
]

FREE_SHADE, UNKNOWN_SHADE, OCCUPIED_SHADE = 255, 205, 40  # grey levels (0 black, 255 white)
#: The HTML player embeds at most this many pixels per side; a larger map is shrunk by whole
#: blocks, each as dark as its darkest cell, so no occupied cell disappears.
MAX_SIDE_PX = 2048


def map_shades(grid: OccupancyMap) -> np.ndarray:
    """Grey levels ``(rows, cols)`` uint8 of the map, row 0 the TOP of the map."""
    shades = np.full(grid.shape, FREE_SHADE, dtype=np.uint8)
    shades[np.asarray(grid.unknown, dtype=bool)] = UNKNOWN_SHADE
    shades[np.asarray(grid.occupied, dtype=bool)] = OCCUPIED_SHADE
    return np.ascontiguousarray(shades[::-1])


def draw_map(ax: Axes, grid: OccupancyMap) -> None:
    """The map picture over its extent, beneath everything else (zorder 0), one cell per pixel
    block (no smoothing that would blur a wall)."""
    xmin, ymin, xmax, ymax = grid.extent
    ax.imshow(
        map_shades(grid),
        cmap="gray",
        vmin=0,
        vmax=255,
        origin="upper",
        extent=(xmin, xmax, ymin, ymax),
        interpolation="nearest",
        zorder=0,
        label="map",
    )


def _shrunk(shades: np.ndarray, max_side: int) -> tuple[np.ndarray, int]:
    """``shades`` ``(rows, cols)`` reduced by an integer ``block`` so both sides are at most
    ``max_side``, each block as dark as its darkest cell; returns the picture and the block.
    The last block row (the bottom of the map) and column are padded with free cells."""
    rows, cols = shades.shape
    block = max(1, math.ceil(max(rows, cols) / max_side))
    if block == 1:
        return shades, 1
    pad_r, pad_c = (-rows) % block, (-cols) % block
    padded = np.pad(shades, ((0, pad_r), (0, pad_c)), constant_values=FREE_SHADE)
    blocks = padded.reshape(padded.shape[0] // block, block, padded.shape[1] // block, block)
    return blocks.min(axis=(1, 3)), block


def map_picture(
    grid: OccupancyMap, max_side: int = MAX_SIDE_PX
) -> tuple[str, tuple[float, float, float, float]]:
    """The map picture as an inline ``data:image/png;base64,...`` URI (8-bit grey PNG, row 0
    at the top, at most ``max_side`` pixels per side) and the ``(xmin, ymin, xmax, ymax)`` (m)
    it covers: the map's extent, grown by the padding of a shrunk picture."""
    from PIL import Image  # matplotlib's own dependency: present wherever figures are made

    picture, block = _shrunk(map_shades(grid), max_side)
    xmin, _, _, ymax = grid.extent
    side = block * grid.resolution
    extent = (xmin, ymax - picture.shape[0] * side, xmin + picture.shape[1] * side, ymax)
    buffer = io.BytesIO()
    Image.fromarray(picture).save(buffer, format="png", optimize=True)
    uri = "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")
    return uri, extent
