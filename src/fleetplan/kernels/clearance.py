"""Clearance of sampled paths from circles and the workspace edge
(geometry.obstacles.ObstacleField.clearance without polygons).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, maximum, minimum, segment_distance


def _hull_distance(cp: FloatArray, cx: float, cy: float) -> float:
    """Distance from c to the convex hull of a cubic's 4 control points ``(4, 2)`` (0 inside).

    As geometry.obstacles.hull_distance: the boundary lies on the 6 segments between the
    points, and the hull is the union of the 4 triangles they span.
    """
    d = math.inf
    for i in range(3):
        for j in range(i + 1, 4):
            d = min(d, segment_distance(cp[i, 0], cp[i, 1], cp[j, 0], cp[j, 1], cx, cy))
    for i, j, k in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)):
        ax, ay, bx, by, ex, ey = cp[i, 0], cp[i, 1], cp[j, 0], cp[j, 1], cp[k, 0], cp[k, 1]
        s1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        s2 = (ex - bx) * (cy - by) - (ey - by) * (cx - bx)
        s3 = (ax - ex) * (cy - ey) - (ay - ey) * (cx - ex)
        if (s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0):
            return 0.0
    return d


def circle_segments(
    points: FloatArray,
    reach: FloatArray,
    centers: FloatArray,
    control_points: FloatArray,
    use_hull: bool,
    seg: FloatArray,
    which: NDArray[np.intp],
) -> None:
    """Fill ``seg`` / ``which`` ``(R, M-1)``: each node segment's least distance to a circle
    minus its reach ``(R, C)``, and which circle (see
    geometry.obstacles.ObstacleField.circle_segments).

    With ``use_hull`` a piece of ``control_points`` ``(R, P, 4, 2)`` is tested against a circle
    only where its control points' box and then their hull come within the reach; otherwise
    every segment meets every circle. ``seg`` arrives filled with inf, ``which`` with 0.
    """
    r_n, m = points.shape[0], points.shape[1]
    n_c = centers.shape[0]
    pieces = control_points.shape[1]
    per = (m - 1) // pieces if use_hull else m - 1
    for r in range(r_n):
        for pc in range(pieces if use_hull else 1):
            if use_hull:
                cp = control_points[r, pc]
                lox = min(min(cp[0, 0], cp[1, 0]), min(cp[2, 0], cp[3, 0]))
                hix = max(max(cp[0, 0], cp[1, 0]), max(cp[2, 0], cp[3, 0]))
                loy = min(min(cp[0, 1], cp[1, 1]), min(cp[2, 1], cp[3, 1]))
                hiy = max(max(cp[0, 1], cp[1, 1]), max(cp[2, 1], cp[3, 1]))
            for c in range(n_c):
                cx, cy = centers[c, 0], centers[c, 1]
                rc = reach[r, c]
                if use_hull:
                    ox = max(max(lox - cx, cx - hix), 0.0)
                    oy = max(max(loy - cy, cy - hiy), 0.0)
                    if not math.hypot(ox, oy) < rc:
                        continue
                    if not _hull_distance(cp, cx, cy) < rc:
                        continue
                for q in range(pc * per, pc * per + per):
                    d = (
                        segment_distance(
                            points[r, q, 0],
                            points[r, q, 1],
                            points[r, q + 1, 0],
                            points[r, q + 1, 1],
                            cx,
                            cy,
                        )
                        - rc
                    )
                    if d < seg[r, q]:
                        seg[r, q] = d
                        which[r, q] = c


def clearance_circles(
    points: FloatArray,
    radius: FloatArray,
    reach: FloatArray,
    centers: FloatArray,
    control_points: FloatArray,
    use_hull: bool,
    bulge: FloatArray,
    workspace: FloatArray,
    use_workspace: bool,
    violation: FloatArray,
    worst: FloatArray,
    worst_node: NDArray[np.intp],
    worst_obstacle: NDArray[np.intp],
) -> None:
    """ObstacleField.clearance for circles and the workspace (no polygons), row by row.

    ``points`` ``(R, M, 2)``, ``radius`` ``(R,)``, ``reach`` ``(R, C)`` circle radius plus
    vehicle radius, ``control_points`` and ``use_hull`` as in :func:`circle_segments`,
    ``bulge`` ``(R, M-1)`` (zeros for none), ``workspace`` ``(4,)`` x0, y0, x1, y1. A node's
    clearance is the smaller of its two segments' (circles) and its margin to the workspace
    edge. Fills the four :class:`fleetplan.geometry.obstacles.Clearance` fields ``(R,)``.
    """
    r_n, m = points.shape[0], points.shape[1]
    n_c = centers.shape[0]
    seg = np.full((r_n, m - 1), np.inf)
    seg_which = np.zeros((r_n, m - 1), dtype=np.intp)
    if n_c:
        circle_segments(points, reach, centers, control_points, use_hull, seg, seg_which)
    for r in range(r_n):
        top = 0.0
        total = 0.0
        best = 0.0
        at = -1
        for q in range(m):
            if n_c:
                node = seg[r, q] - bulge[r, q] if q < m - 1 else math.inf
                which = seg_which[r, q] if q < m - 1 else 0
                if q > 0 and seg[r, q - 1] - bulge[r, q - 1] < node:
                    node = seg[r, q - 1] - bulge[r, q - 1]
                    which = seg_which[r, q - 1]
            else:
                node, which = math.inf, -2
            if use_workspace:
                x, y = points[r, q, 0], points[r, q, 1]
                margin = (
                    minimum(
                        minimum(minimum(x - workspace[0], workspace[2] - x), y - workspace[1]),
                        workspace[3] - y,
                    )
                    - radius[r]
                )
                if margin < node:
                    node, which = margin, -1
            over = -node if not -node < 0.0 else 0.0  # np.clip(-node, 0, None)
            top = maximum(top, over)
            total += over
            # np.argmin: the first minimum, or the first NaN.
            if at < 0 or (not math.isnan(best) and (math.isnan(node) or node < best)):
                best, at = node, q
                worst_obstacle[r] = which
        violation[r] = top + total / m
        worst[r] = best
        worst_node[r] = at
