"""Collisions of sampled car paths: whether a disc swept along them stays clear, and for how far.

A path is checked at samples (:func:`fleetplan.routing.car.segments.sample_paths`) and taken as
the chords between them (:class:`Collider`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from fleetplan import kernels
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance
from fleetplan.routing.car.segments import FloatArray, sample_paths

#: Largest spacing (m) of the collision samples along any primitive of the search.
SAMPLE_SPACING_M = 0.25
#: Collision samples (m) of the clear-length tests (:func:`clear_length`: the shuffles' room,
#: whose moves stop one sample short of contact, and ``routing.via.free_travel``).
CLEAR_SPACING_M = 0.025


class Collider:
    """Whether sampled paths keep a disc of ``reach`` (m) clear of every obstacle.

    Between consecutive samples the path is taken as the chord: exact for circles against a
    straight piece, and off by at most the sagitta ``h^2 / (8 R)`` on an arc (h the sample
    spacing, R the turning radius), which is added to every margin.
    """

    def __init__(self, obstacles: ObstacleField, reach: float, sagitta: float) -> None:
        margin = reach + sagitta
        self.margin = margin
        self.centers = np.asarray(obstacles.centers, dtype=float).reshape(-1, 2)
        self.reach = np.asarray(obstacles.radii, dtype=float) + margin  # (C,)
        self.reach_max = float(self.reach.max()) if len(self.reach) else 0.0
        self.polygons = tuple(obstacles.polygons)
        for poly in self.polygons:
            shapely.prepare(poly)
        self.box = None
        if obstacles.workspace is not None:
            x0, y0, x1, y1 = obstacles.workspace
            self.box = (x0 + margin, y0 + margin, x1 - margin, y1 - margin)

    def free(self, points: FloatArray) -> NDArray[np.bool_]:
        """``points`` ``(B, M, 2)``, consecutive samples of B paths -> ``(B,)`` clear of all."""
        if points.shape[1] == 1:
            points = np.concatenate([points, points], axis=1)
        ok = np.ones(points.shape[0], dtype=bool)
        if self.box is not None:
            ok &= self._inside(points).all(axis=-1)
        if len(self.reach) and ok.any():
            ok &= self._circles(points).all(axis=-1)
        if self.polygons and ok.any():
            rows = np.flatnonzero(ok)
            lines = shapely.linestrings(points[rows])
            for poly in self.polygons:
                ok[rows] &= shapely.distance(poly, lines) >= self.margin
        return ok

    def free_chords(self, points: FloatArray) -> NDArray[np.bool_]:
        """``points`` ``(B, M, 2)`` -> ``(B, M-1)``: whether each chord between samples is clear."""
        ok = np.ones((points.shape[0], points.shape[1] - 1), dtype=bool)
        if self.box is not None:
            inside = self._inside(points)
            ok &= inside[:, :-1] & inside[:, 1:]
        if len(self.reach):
            ok &= self._circles(points)
        if self.polygons and ok.any():
            rows, cols = np.nonzero(ok)
            chords = shapely.linestrings(np.stack([points[rows, cols], points[rows, cols + 1]], 1))
            clear = np.ones(rows.size, dtype=bool)
            for poly in self.polygons:
                clear &= shapely.distance(poly, chords) >= self.margin
            ok[rows, cols] = clear
        return ok

    def _inside(self, points: FloatArray) -> NDArray[np.bool_]:
        """``(B, M, 2)`` -> ``(B, M)``: samples inside the shrunk workspace."""
        x0, y0, x1, y1 = self.box  # type: ignore[misc]
        x, y = points[..., 0], points[..., 1]
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)

    def _circles(self, points: FloatArray) -> NDArray[np.bool_]:
        """``(B, M, 2)`` -> ``(B, M-1)``: chords clear of every circle."""
        lo = points.min(axis=(0, 1)) - self.reach_max
        hi = points.max(axis=(0, 1)) + self.reach_max
        # Only circles that could reach the samples' bounding box are measured.
        near = np.all((self.centers >= lo) & (self.centers <= hi), axis=-1)
        if not near.any():
            return np.ones((points.shape[0], points.shape[1] - 1), dtype=bool)
        return chords_clear_of_circles(points, self.centers[near], self.reach[near])


def _chords_clear_compiled(
    fast: Any, points: FloatArray, centers: FloatArray, reach: FloatArray
) -> NDArray[np.bool_]:
    """:func:`chords_clear_of_circles` by :func:`fleetplan.kernels.segments.segments_clear`."""
    free = np.empty(points.shape[0] * (points.shape[1] - 1), dtype=bool)
    fast.segments_clear(
        np.ascontiguousarray(points[:, :-1].reshape(-1, 2)),
        np.ascontiguousarray(points[:, 1:].reshape(-1, 2)),
        np.ascontiguousarray(centers),
        np.ascontiguousarray(reach),
        free,
    )
    return free.reshape(points.shape[0], points.shape[1] - 1)


@kernels.dispatch(_chords_clear_compiled)
def chords_clear_of_circles(
    points: FloatArray, centers: FloatArray, reach: FloatArray
) -> NDArray[np.bool_]:
    """Chords between consecutive samples ``(B, M, 2)`` farther than ``reach`` ``(C,)`` (m)
    from every circle centre ``(C, 2)``: ``(B, M-1)``."""
    dist = segment_point_distance(
        points[:, :-1, None, :], points[:, 1:, None, :], centers
    )  # (B, M-1, C)
    return np.all(dist >= reach, axis=-1)


def clear_length(
    pose: FloatArray, steer: FloatArray, length: FloatArray, r: float, collider: Collider
) -> FloatArray:
    """How far (m) along each primitive ``steer``, signed ``length`` ``(A,)`` from ``pose``
    ``(3,)`` on arcs of radius ``r`` the chords stay clear, in steps of at most
    :data:`CLEAR_SPACING_M`: ``(A,)``."""
    pts = sample_paths(pose, steer[:, None], length[:, None], r, CLEAR_SPACING_M)
    ok = collider.free_chords(pts)  # (A, S)
    first = np.where(ok.all(axis=1), ok.shape[1], np.argmin(ok, axis=1))
    return first * (np.abs(length) / ok.shape[1])
