"""Occupied cells of a grid as obstacle polygons: merged, and simplified only outward.

Three steps, each vectorised:

1. :func:`cell_rectangles`: every row's runs of occupied cells, and runs with the same columns
   in consecutive rows merged into one rectangle (a rack of 40 x 200 cells is one box);
2. the boxes' union (``shapely.union_all``): the exact occupied area, cell for cell;
3. with a ``tolerance`` t > 0, the union grown by t/2 (mitred corners keep boxes boxes) and then
   simplified by Douglas-Peucker with 0.45 t. Douglas-Peucker keeps the simplified boundary
   within its tolerance of the boundary it simplifies (and topology is preserved), so the
   result still covers the grown union shrunk by 0.45 t, which holds the exact union with a
   margin of 0.05 t: an obstacle never shrinks. It grows by at most 0.95 t along an edge and
   1.16 t at a right-angle corner (the mitre, t/2 sqrt 2, plus 0.45 t). Staircases of diagonal
   walls (steps of one cell) collapse into straight edges once t is about a cell or more.

The planner and the verifier take simple polygons (no holes), so a polygon with holes (a wall
around the whole site) is cut along vertical lines through its holes until none is left; the
pieces cover exactly the same area.

The grid's row 0 is at the bottom: cell ``(r, c)`` is the square ``[x0 + c h, x0 + (c + 1) h]
x [y0 + r h, y0 + (r + 1) h]`` for resolution ``h`` and origin ``(x0, y0)``. This lives in the
model (not in :mod:`fleetplan.geometry`, which sits above it) because the scenario turns a map
into obstacles while it is validated.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["cell_rectangles", "occupancy_polygons", "without_holes"]

#: Douglas-Peucker tolerance as a fraction of the outward growth budget t (grow by t/2 first).
_GROW, _SIMPLIFY = 0.5, 0.45


def cell_rectangles(mask: NDArray[np.bool_]) -> NDArray[np.intp]:
    """Disjoint rectangles covering the True cells of ``mask`` ``(rows, cols)``.

    Returns ``(K, 4)`` integer ``[row0, col0, row1, col1)`` (half-open): each row's maximal runs,
    with a run merged into the one directly below it when both span the same columns.
    """
    mask = np.asarray(mask, dtype=bool)
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)  # +1 where a run starts, -1 one past its end
    r_start, c_start = np.nonzero(edges == 1)
    _, c_end = np.nonzero(edges == -1)  # row-major order: the i-th end closes the i-th start
    if not len(r_start):
        return np.zeros((0, 4), dtype=np.intp)
    # Sort runs by (columns, row): equal columns in consecutive rows become neighbours.
    order = np.lexsort((r_start, c_end, c_start))
    r, c0, c1 = r_start[order], c_start[order], c_end[order]
    continues = np.zeros(len(r), dtype=bool)
    continues[1:] = (c0[1:] == c0[:-1]) & (c1[1:] == c1[:-1]) & (r[1:] == r[:-1] + 1)
    first = np.flatnonzero(~continues)  # each rectangle is the slice first[k] .. last[k]
    last = np.r_[first[1:], len(r)] - 1
    return np.stack([r[first], c0[first], r[last] + 1, c1[first]], axis=1).astype(np.intp)


def occupancy_polygons(
    mask: NDArray[np.bool_],
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    tolerance: float = 0.0,
) -> list[shapely.Polygon]:
    """Hole-free polygons (world coordinates, m) covering every True cell of ``mask``.

    ``mask`` ``(rows, cols)``, row 0 at the bottom; ``origin`` the lower-left corner of cell
    ``(0, 0)``; ``tolerance`` (m) the most an obstacle may grow by simplification (0: the exact
    union of the cells, with collinear vertices removed). See the module docstring.
    """
    boxes = cell_rectangles(mask)
    if not len(boxes):
        return []
    x0, y0 = origin
    shapes = shapely.box(
        x0 + boxes[:, 1] * resolution,
        y0 + boxes[:, 0] * resolution,
        x0 + boxes[:, 3] * resolution,
        y0 + boxes[:, 2] * resolution,
    )
    union = shapely.union_all(shapes)
    if tolerance > 0.0:
        union = shapely.buffer(union, _GROW * tolerance, join_style="mitre", mitre_limit=2.0)
        union = shapely.simplify(union, _SIMPLIFY * tolerance, preserve_topology=True)
    else:
        union = shapely.simplify(union, 0.0, preserve_topology=True)  # collinear vertices only
    out: list[shapely.Polygon] = []
    for part in _polygons_of(union):
        out.extend(without_holes(part))
    return out


def without_holes(polygon: shapely.Polygon) -> list[shapely.Polygon]:
    """``polygon`` cut into hole-free pieces of the same total area (itself if it has none).

    Each cut is the vertical line through a point inside the first remaining hole, which opens
    that hole (and any other the line crosses) into both halves.
    """
    pending, done = [polygon], []
    while pending:
        poly = pending.pop()
        if not poly.interiors:
            done.append(poly)
            continue
        x = shapely.Polygon(poly.interiors[0]).representative_point().x
        xmin, ymin, xmax, ymax = poly.bounds
        pad = 1.0 + (xmax - xmin) + (ymax - ymin)
        for lo, hi in ((xmin - pad, x), (x, xmax + pad)):
            half = shapely.intersection(poly, shapely.box(lo, ymin - pad, hi, ymax + pad))
            pending.extend(_polygons_of(half))
    return done


def _polygons_of(geometry: shapely.Geometry) -> list[shapely.Polygon]:
    """The polygons of positive area in any geometry (collections, lines and points dropped)."""
    parts = shapely.get_parts(geometry)
    return [p for p in parts if isinstance(p, shapely.Polygon) and p.area > 0.0] + [
        q
        for p in parts
        if isinstance(p, (shapely.MultiPolygon, shapely.GeometryCollection))
        for q in _polygons_of(p)
    ]
