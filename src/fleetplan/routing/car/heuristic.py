"""The grid part of the search's heuristic: distance to the goal around the obstacles, heading
ignored, by wavefronts over a grid of cells."""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.segments import FloatArray

_GRID_MAX_CELLS = 200  # per side: keeps the wavefront cheap on large maps


class GridDistance:
    """Grid distance (m) to the goal around the obstacles for the disc's centre, heading ignored.

    Two 8-connected wavefronts from the goal's cell. The guide blocks every cell whose centre
    is not free; it steers the search well but can close a passage narrower than a cell. The
    bound blocks a cell only when no point in it is free (its centre deeper inside an inflated
    obstacle than half its diagonal), so two cells joined by a free path are joined on it: a
    pose it cannot join to the goal cannot reach it at all. A pose gets the guide's distance
    where that is finite, else the bound's (inf: unreachable).

    ``goal``, ``start``: poses ``(3,)``; ``reach`` (m): the disc's radius with its clearance;
    ``cell`` (m): the least cell size; ``pad`` (m): the grid's margin around start and goal.
    """

    def __init__(
        self,
        obstacles: ObstacleField,
        reach: float,
        goal: FloatArray,
        start: FloatArray,
        cell: float,
        pad: float,
    ) -> None:
        # The grid covers start and goal with a margin (a search rarely strays farther), and
        # no more than the workspace; outside it the other bounds guide alone.
        (x0, y0), (x1, y1) = (
            np.minimum(start[:2], goal[:2]) - pad,
            np.maximum(start[:2], goal[:2]) + pad,
        )
        if obstacles.workspace is not None:
            wx0, wy0, wx1, wy1 = obstacles.workspace
            x0, y0, x1, y1 = max(x0, wx0), max(y0, wy0), min(x1, wx1), min(y1, wy1)
        cell = max(cell, (x1 - x0) / _GRID_MAX_CELLS, (y1 - y0) / _GRID_MAX_CELLS)
        nx = max(1, math.ceil((x1 - x0) / cell))
        ny = max(1, math.ceil((y1 - y0) / cell))
        self.origin = (x0, y0)
        self.cell = cell
        self.shape = (nx, ny)
        cx = x0 + (np.arange(nx) + 0.5) * cell
        cy = y0 + (np.arange(ny) + 0.5) * cell
        clear = _clearance(obstacles, reach, cx, cy)
        gi, gj = self.index(goal[None, :2])
        goal_cell = (int(gi[0]), int(gj[0]))
        self.guide = _wavefront(clear < reach, goal_cell, cell)
        self.bound = _wavefront(clear < reach - 0.5 * math.sqrt(2.0) * cell, goal_cell, cell)

    def index(self, xy: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """The cell ``(i, j)``, each ``(...)``, of points ``(..., 2)`` (outside the grid too)."""
        i = np.floor((xy[..., 0] - self.origin[0]) / self.cell).astype(np.intp)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.cell).astype(np.intp)
        return i, j

    def __call__(self, xy: FloatArray) -> FloatArray:
        """Grid distance of points ``(N, 2)`` -> ``(N,)``; 0 outside the grid (no information)."""
        i, j = self.index(xy)
        inside = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        out = np.zeros(xy.shape[0])
        guide = self.guide[i[inside], j[inside]]
        out[inside] = np.where(np.isfinite(guide), guide, self.bound[i[inside], j[inside]])
        return out


def _clearance(
    obstacles: ObstacleField, reach: float, cx: FloatArray, cy: FloatArray
) -> FloatArray:
    """Signed distance (m) ``(X, Y)`` of the cell centres ``cx`` ``(X,)`` x ``cy`` ``(Y,)`` to
    the nearest obstacle or workspace edge, known up to ``reach`` from the circles."""
    nx, ny = cx.size, cy.size
    gx, gy = np.meshgrid(cx, cy, indexing="ij")
    clear = np.full((nx, ny), np.inf)
    for c, rad in zip(obstacles.centers, obstacles.radii):
        # Only the cells within reach of the circle's bounding box are measured.
        lim = rad + reach
        i0, i1 = np.searchsorted(cx, [c[0] - lim, c[0] + lim])
        j0, j1 = np.searchsorted(cy, [c[1] - lim, c[1] + lim])
        if i1 > i0 and j1 > j0:
            w = (slice(i0, i1), slice(j0, j1))
            clear[w] = np.minimum(clear[w], np.hypot(gx[w] - c[0], gy[w] - c[1]) - rad)
    if obstacles.polygons:
        flat = np.stack([gx.ravel(), gy.ravel()], -1)
        points = shapely.points(flat)
        for poly in obstacles.polygons:
            dist = shapely.distance(poly.exterior, points)
            inside = shapely.contains_xy(poly, flat[:, 0], flat[:, 1])
            clear = np.minimum(clear, np.where(inside, -dist, dist).reshape(nx, ny))
    if obstacles.workspace is not None:
        wx0, wy0, wx1, wy1 = obstacles.workspace
        edge = np.minimum(np.minimum(gx - wx0, wx1 - gx), np.minimum(gy - wy0, wy1 - gy))
        clear = np.minimum(clear, edge)
    return clear


def _wavefront(blocked: NDArray[np.bool_], goal: tuple[int, int], cell: float) -> FloatArray:
    """8-connected grid distance (m) to ``goal`` through the open cells of ``blocked`` ``(X, Y)``.

    Repeated relaxation over the eight neighbour shifts, in place so that each sweep carries
    distances as far as it can: converges in about as many sweeps as the longest shortest path
    has bends.
    """
    nx, ny = blocked.shape
    add = np.where(blocked, np.inf, 0.0)
    dist = np.full((nx, ny), np.inf)
    if 0 <= goal[0] < nx and 0 <= goal[1] < ny:
        dist[goal] = 0.0
    diag = math.sqrt(2.0) * cell
    hi, lo, every = slice(1, None), slice(None, -1), slice(None)
    # (target rows, source rows, target columns, source columns, step length)
    shifts = [
        (hi, lo, every, every, cell),
        (lo, hi, every, every, cell),
        (every, every, hi, lo, cell),
        (every, every, lo, hi, cell),
        (hi, lo, hi, lo, diag),
        (lo, hi, lo, hi, diag),
        (hi, lo, lo, hi, diag),
        (lo, hi, hi, lo, diag),
    ]
    for _ in range(nx * ny):
        before = dist.copy()
        for ti, si, tj, sj, step in shifts:
            dist[ti, tj] = np.minimum(dist[ti, tj], dist[si, sj] + step + add[ti, tj])
        if np.array_equal(before, dist):
            break
    return dist
