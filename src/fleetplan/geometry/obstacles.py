"""Static obstacles and the workspace as the planner sees them: clearance of sampled paths.

Circles are handled in closed form (distance from a polyline segment to a centre); polygons
through shapely's vectorised predicates. Every clearance is "distance from the vehicle's centre
to the obstacle minus the vehicle radius", so negative means the disc overlaps the obstacle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from fleetplan import kernels
from fleetplan.model.obstacles import Circle, Polygon

FloatArray = NDArray[np.float64]


def segment_point_distance(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """Distance from segments [a, b] to points c; broadcasting ``(..., 2)`` -> ``(...)``."""
    ab = b - a
    ac = c - a
    denom = ab[..., 0] * ab[..., 0] + ab[..., 1] * ab[..., 1]
    dot = ac[..., 0] * ab[..., 0] + ac[..., 1] * ab[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(denom > 0, dot / denom, 0.0)
    t = np.clip(t, 0.0, 1.0)
    dx = c[..., 0] - (a[..., 0] + t * ab[..., 0])
    dy = c[..., 1] - (a[..., 1] + t * ab[..., 1])
    return np.sqrt(dx * dx + dy * dy)


_HULL_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
_HULL_TRIANGLES = ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))


def hull_distance(control_points: FloatArray, centers: FloatArray) -> FloatArray:
    """Distance from points to the convex hull of each cubic's control points (0 inside).

    ``control_points`` ``(..., 4, 2)``, ``centers`` ``(C, 2)`` -> ``(..., C)``. A Bezier piece lies
    inside the convex hull of its control points (the property the paper uses in Section III-B),
    so a circle farther than its radius from the hull cannot touch the piece. The hull of four
    points is the union of the four triangles they span, and its boundary lies on the six segments
    between them.
    """
    cp = control_points[..., None, :, :]  # (..., 1, 4, 2)
    c = centers
    # Shapes broadcast: centers (T, 1, 2) with control points (T, 4, 2) pair them row by row.
    d = np.minimum.reduce(
        [segment_point_distance(cp[..., i, :], cp[..., j, :], c) for i, j in _HULL_EDGES]
    )
    inside = np.zeros(d.shape, dtype=bool)
    for i, j, k in _HULL_TRIANGLES:
        a, b, e = cp[..., i, :], cp[..., j, :], cp[..., k, :]
        s1 = _cross(b - a, c - a)
        s2 = _cross(e - b, c - b)
        s3 = _cross(a - e, c - e)
        inside |= ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
    return np.where(inside, 0.0, d)


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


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


def _clearance_compiled(
    fast: Any,
    obstacles: ObstacleField,
    points: FloatArray,
    radius: float | FloatArray,
    control_points: FloatArray | None = None,
    bulge: FloatArray | None = None,
) -> Clearance | object:
    """:meth:`ObstacleField.clearance` by :func:`fleetplan.kernels.clearance.clearance_circles`;
    polygons are numpy's (shapely's) alone."""
    if obstacles.polygons:
        return kernels.FALLBACK
    r, m, _ = points.shape
    radius = np.broadcast_to(np.asarray(radius, dtype=float), (r,))
    out = Clearance(
        np.empty(r), np.empty(r), np.empty(r, dtype=np.intp), np.empty(r, dtype=np.intp)
    )
    with_cp = control_points is not None
    ws = (
        np.zeros(4) if obstacles.workspace is None else np.asarray(obstacles.workspace, dtype=float)
    )
    fast.clearance_circles(
        np.ascontiguousarray(points, dtype=float),
        np.ascontiguousarray(radius),
        obstacles.radii[None, :] + radius[:, None],
        np.ascontiguousarray(obstacles.centers, dtype=float),
        np.ascontiguousarray(control_points if with_cp else np.zeros((r, 1, 4, 2)), dtype=float),
        with_cp,
        np.zeros((r, m - 1)) if bulge is None else np.ascontiguousarray(bulge, dtype=float),
        ws,
        obstacles.workspace is not None,
        out.violation,
        out.worst,
        out.worst_node,
        out.worst_obstacle,
    )
    return out


def _circle_segments_compiled(
    fast: Any,
    obstacles: ObstacleField,
    points: FloatArray,
    radius: FloatArray,
    control_points: FloatArray | None,
) -> tuple[FloatArray, NDArray[np.intp]]:
    """:meth:`ObstacleField.circle_segments` by
    :func:`fleetplan.kernels.clearance.circle_segments`."""
    r, m, _ = points.shape
    seg = np.full((r, m - 1), np.inf)
    seg_which = np.zeros((r, m - 1), dtype=np.intp)
    with_cp = control_points is not None
    cp = control_points if with_cp else np.zeros((r, 1, 4, 2))
    fast.circle_segments(
        np.ascontiguousarray(points, dtype=float),
        obstacles.radii[None, :] + radius[:, None],
        np.ascontiguousarray(obstacles.centers, dtype=float),
        np.ascontiguousarray(cp, dtype=float),
        with_cp,
        seg,
        seg_which,
    )
    return seg, seg_which


@dataclass(frozen=True)
class ObstacleField:
    """Circles ``centers`` ``(C, 2)`` / ``radii`` ``(C,)``, polygons, and an optional workspace.

    ``index_of_circle`` / ``index_of_polygon`` give each obstacle's position in the scenario's
    ``obstacles`` list, for messages.
    """

    centers: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    radii: FloatArray = field(default_factory=lambda: np.zeros(0))
    polygons: tuple[shapely.Polygon, ...] = ()
    workspace: tuple[float, float, float, float] | None = None
    index_of_circle: tuple[int, ...] = ()
    index_of_polygon: tuple[int, ...] = ()

    @classmethod
    def from_model(
        cls,
        obstacles: Sequence[Circle | Polygon],
        workspace: tuple[float, float, float, float] | None = None,
    ) -> ObstacleField:
        """The field of a scenario's ``obstacles`` (model Circle / Polygon items, in file order)
        and its ``workspace`` (x0, y0, x1, y1 in m, or None for no boundary)."""
        centers, radii, polys, ic, ip = [], [], [], [], []
        for k, obs in enumerate(obstacles):
            if isinstance(obs, Circle):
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
            None if workspace is None else tuple(workspace),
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

    @kernels.dispatch(_clearance_compiled)
    def clearance(
        self,
        points: FloatArray,
        radius: float | FloatArray,
        control_points: FloatArray | None = None,
        bulge: FloatArray | None = None,
    ) -> Clearance:
        """Clearance of paths through ``points`` ``(R, M, 2)`` for a disc of ``radius`` (m).

        ``radius`` is one float or one per path ``(R,)``; ``bulge`` ``(R, M-1)`` (m) how far the
        true path may stray from each segment between nodes (the grid's sagitta): the circles'
        segment distances are reduced by it (the nodes themselves lie on the path).

        With ``control_points`` ``(R, P, 4, 2)`` (the pieces the M = P (n - 1) + 1 nodes were
        taken from), a circle whose distance from a piece's control hull exceeds its grown radius
        is skipped for that piece: exact distances are computed only where the hull comes close.
        """
        r, m, _ = points.shape
        radius = np.broadcast_to(np.asarray(radius, dtype=float), (r,))
        per_node = np.full((r, m), np.inf)
        which = np.full((r, m), -2, dtype=np.intp)
        if len(self.radii):
            per_node, which = self._circle_nodes(points, radius, control_points, bulge)
        for j, poly in enumerate(self.polygons):
            flat = points.reshape(-1, 2)
            dist = shapely.distance(poly.exterior, shapely.points(flat))
            inside = shapely.contains_xy(poly, flat[:, 0], flat[:, 1])
            signed = np.where(inside, -dist, dist).reshape(r, m) - radius[:, None]
            better = signed < per_node
            per_node = np.where(better, signed, per_node)
            which = np.where(better, len(self.radii) + j, which)
        if self.workspace is not None:
            x0, y0, x1, y1 = self.workspace
            x, y = points[..., 0], points[..., 1]
            margin = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]) - radius[:, None]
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

    def _circle_nodes(
        self,
        points: FloatArray,
        radius: FloatArray,
        control_points: FloatArray | None,
        bulge: FloatArray | None,
    ) -> tuple[FloatArray, NDArray[np.intp]]:
        """Each node's least clearance to any circle and which circle, ``(R, M)`` each: the
        smaller of its two segments' (:meth:`circle_segments`, less the ``bulge``)."""
        r, m, _ = points.shape
        # Segment between consecutive nodes against each centre: a path that crosses a small
        # circle between two nodes is still caught.
        seg, seg_which = self.circle_segments(points, radius, control_points)
        if bulge is not None:
            with np.errstate(invalid="ignore"):  # inf - inf at a piece that stops
                seg = seg - bulge
        node = np.full((r, m), np.inf)
        node_which = np.zeros((r, m), dtype=np.intp)
        node[:, :-1], node_which[:, :-1] = seg, seg_which
        better = seg < node[:, 1:]
        node[:, 1:] = np.where(better, seg, node[:, 1:])
        node_which[:, 1:] = np.where(better, seg_which, node_which[:, 1:])
        return node, node_which

    @kernels.dispatch(_circle_segments_compiled)
    def circle_segments(
        self, points: FloatArray, radius: FloatArray, control_points: FloatArray | None
    ) -> tuple[FloatArray, NDArray[np.intp]]:
        """Smallest clearance of each node segment to any circle, and which: ``(R, M-1)`` each.

        ``points`` ``(R, M, 2)``, ``radius`` ``(R,)``; with ``control_points``
        ``(R, P, 4, 2)`` only the pieces whose control hull comes near a circle are measured
        (see :meth:`clearance`).
        """
        reach = self.radii[None, :] + radius[:, None]  # (R, C)
        if control_points is None:
            a = points[:, :-1, None, :]
            b = points[:, 1:, None, :]
            d = segment_point_distance(a, b, self.centers[None, None]) - reach[:, None, :]
            return d.min(axis=-1), d.argmin(axis=-1)
        r, m, _ = points.shape
        n = (m - 1) // control_points.shape[-3] + 1
        rows, piece, circ = self._near_pieces(control_points, reach)
        seg = np.full((r, m - 1), np.inf)
        seg_which = np.zeros((r, m - 1), dtype=np.intp)
        if rows.size:
            idx = piece[:, None] * (n - 1) + np.arange(n - 1)[None, :]  # (T, n-1) segments
            a = points[rows[:, None], idx]
            b = points[rows[:, None], idx + 1]
            d = (
                segment_point_distance(a, b, self.centers[circ][:, None, :])
                - reach[rows, circ][:, None]
            )
            flat = (rows[:, None] * (m - 1) + idx).ravel()
            best = np.full(r * (m - 1), np.inf)
            np.minimum.at(best, flat, d.ravel())
            seg = best.reshape(r, m - 1)
            # Which circle: the one achieving the minimum (ties: any).
            hit = d.ravel() <= best[flat]
            seg_which.ravel()[flat[hit]] = np.repeat(circ, n - 1)[hit]
        return seg, seg_which

    def _near_pieces(
        self, control_points: FloatArray, reach: FloatArray
    ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
        """(row, piece, circle) triples ``(T,)`` each whose control hull comes within the reach
        ``(R, C)`` of the circle, of ``control_points`` ``(R, P, 4, 2)``.

        A broad phase in two steps: the control points' bounding box (cheap, for all triples),
        then their convex hull (tighter) for the triples the box lets through.
        """
        lo = control_points.min(axis=-2)[:, :, None, :]  # (R, P, 1, 2)
        hi = control_points.max(axis=-2)[:, :, None, :]
        out = np.maximum(np.maximum(lo - self.centers, self.centers - hi), 0.0)  # (R, P, C, 2)
        box = np.hypot(out[..., 0], out[..., 1])  # (R, P, C)
        rows, piece, circ = np.nonzero(box < reach[:, None, :])
        if rows.size:
            hull = hull_distance(control_points[rows, piece], self.centers[circ][:, None, :])[:, 0]
            keep = hull < reach[rows, circ]
            rows, piece, circ = rows[keep], piece[keep], circ[keep]
        return rows, piece, circ

    def polygon_hits(self, points: FloatArray, radius: float) -> NDArray[np.bool_]:
        """Whether the polyline through ``points`` ``(R, M, 2)`` passes within ``radius`` of a
        polygon.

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
