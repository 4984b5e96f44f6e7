"""Static obstacles and the workspace as the planner sees them: clearance of sampled paths.

Circles are handled in closed form (distance from a polyline segment to a centre); polygons
through shapely's vectorised predicates. Every clearance is "distance from the vehicle's centre
to the obstacle minus the vehicle radius", so negative means the disc overlaps the obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def segment_point_distance(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """Distance from segments [a, b] to points c; broadcasting ``(..., 2)`` -> ``(...)``."""
    ab = b - a
    ac = c - a
    denom = (ab * ab).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(denom > 0, (ac * ab).sum(axis=-1) / denom, 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(c - closest, axis=-1)


@dataclass(frozen=True)
class Clearance:
    """Per-path result of a clearance test, batch ``(R,)``.

    ``violation`` (m, 0 when clear) is the deepest overlap plus the mean overlap along the path, a
    ranking for infeasible candidates; ``worst`` is the smallest clearance, ``worst_node`` where
    it occurs and ``worst_obstacle`` which obstacle (-1: workspace, -2: nothing near).
    """

    violation: FloatArray
    worst: FloatArray
    worst_node: NDArray[np.intp]
    worst_obstacle: NDArray[np.intp]


@dataclass(frozen=True)
class ObstacleField:
    """Circles ``centers`` ``(C, 2)`` / ``radii`` ``(C,)``, polygons, and an optional workspace.

    ``index_of_circle`` / ``index_of_polygon`` give each obstacle's position in the scenario's
    ``obstacles`` list, for messages.
    """

    centers: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    polygons: tuple[Any, ...] = ()
    workspace: tuple[float, float, float, float] | None = None
    index_of_circle: tuple[int, ...] = ()
    index_of_polygon: tuple[int, ...] = ()

    @classmethod
    def from_scenario(cls, scenario: Any) -> ObstacleField:
        centers, radii, polys, ic, ip = [], [], [], [], []
        for k, obs in enumerate(scenario.obstacles):
            if hasattr(obs, "center"):
                centers.append(obs.center)
                radii.append(obs.radius)
                ic.append(k)
            else:
                poly = shapely.Polygon(obs.vertices)
                shapely.prepare(poly)
                polys.append(poly)
                ip.append(k)
        return cls(
            np.asarray(centers, dtype=float).reshape(-1, 2),
            np.asarray(radii, dtype=float),
            tuple(polys),
            None if scenario.workspace is None else tuple(scenario.workspace),
            tuple(ic),
            tuple(ip),
        )

    @property
    def empty(self) -> bool:
        return not len(self.radii) and not self.polygons and self.workspace is None

    def scenario_index(self, code: int) -> int:
        """Scenario obstacle index of an internal code (circles first, then polygons)."""
        if code < 0:
            return code
        if code < len(self.radii):
            return self.index_of_circle[code]
        return self.index_of_polygon[code - len(self.radii)]

    def clearance(self, points: FloatArray, radius: float) -> Clearance:
        """Clearance of paths through ``points`` ``(R, M, 2)`` for a disc of ``radius`` (m)."""
        r, m, _ = points.shape
        per_node = np.full((r, m), np.inf)
        which = np.full((r, m), -2, dtype=np.intp)
        if len(self.radii):
            # Segment between consecutive nodes against each centre: a path that crosses a small
            # circle between two nodes is still caught.
            a = points[:, :-1, None, :]
            b = points[:, 1:, None, :]
            d = segment_point_distance(a, b, self.centers[None, None]) - self.radii - radius
            seg = d.min(axis=-1)  # (R, M-1)
            seg_which = d.argmin(axis=-1)
            node = np.full((r, m), np.inf)
            node_which = np.zeros((r, m), dtype=np.intp)
            node[:, :-1], node_which[:, :-1] = seg, seg_which
            better = seg < node[:, 1:]
            node[:, 1:] = np.where(better, seg, node[:, 1:])
            node_which[:, 1:] = np.where(better, seg_which, node_which[:, 1:])
            per_node, which = node, node_which
        if self.polygons:
            flat = points.reshape(-1, 2)
            for j, poly in enumerate(self.polygons):
                dist = shapely.distance(poly.exterior, shapely.points(flat))
                inside = shapely.contains_xy(poly, flat[:, 0], flat[:, 1])
                signed = np.where(inside, -dist, dist).reshape(r, m) - radius
                better = signed < per_node
                per_node = np.where(better, signed, per_node)
                which = np.where(better, len(self.radii) + j, which)
        if self.workspace is not None:
            x0, y0, x1, y1 = self.workspace
            x, y = points[..., 0], points[..., 1]
            margin = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]) - radius
            better = margin < per_node
            per_node = np.where(better, margin, per_node)
            which = np.where(better, -1, which)
        overlap = np.clip(-per_node, 0.0, None)
        violation = overlap.max(axis=-1) + overlap.mean(axis=-1)
        if self.polygons:
            # Nodes can straddle a polygon corner; the whole polyline is tested too.
            lines = shapely.linestrings(points)
            for poly in self.polygons:
                violation += np.clip(radius - shapely.distance(poly, lines), 0.0, None)
        worst_node = per_node.argmin(axis=-1)
        worst = per_node[np.arange(r), worst_node]
        return Clearance(violation, worst, worst_node, which[np.arange(r), worst_node])

    def polygon_hits(self, points: FloatArray, radius: float) -> NDArray[np.bool_]:
        """Whether the polyline through ``points`` ``(R, M, 2)`` passes within ``radius`` of a polygon.

        The node test in :meth:`clearance` can miss a thin polygon corner between two nodes; this
        tests the whole polyline exactly (used on final plans).
        """
        if not self.polygons:
            return np.zeros(points.shape[0], dtype=bool)
        lines = shapely.linestrings(points)
        hit = np.zeros(points.shape[0], dtype=bool)
        for poly in self.polygons:
            hit |= shapely.distance(poly, lines) < radius - 1e-12
        return hit
