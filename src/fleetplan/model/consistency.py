"""The scenario's cross-field checks: unique ids, a move for every vehicle, start and goal bodies
inside the workspace, a scene at most ``SCENE_EXTENT_MAX_M`` across, a bounded drive time, start
and goal bodies clear of the obstacles and apart from each other.

A body is a disc of ``radius`` about the pose or a :class:`~fleetplan.model.vehicle.Footprint`
rectangle placed at the pose; both are handled as a *core* (the rectangle, or the pose's point)
grown by an *inflation* (0, or the radius). Bodies must lie inside the workspace up to
``WORKSPACE_TOLERANCE_M`` and must not overlap an obstacle (touching is allowed). Starts (and
goals) pairwise keep the pose distance of :func:`separation_matrix` and, for a pair with a
rectangle, bodies at least ``min_clearance`` apart (the body rule; for two discs the pose
distance already says so).

Every check counts its problems and names the first, so one message can say
``vehicles[1].start: ... (and 3 more problems)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np
import shapely

from fleetplan.model.errors import fail, fmt, fmt_apart, short
from fleetplan.model.obstacles import Circle, Polygon
from fleetplan.model.vehicle import Footprint, Vehicle

if TYPE_CHECKING:
    from fleetplan.model.limits import Limits
    from fleetplan.model.sitemap import SiteMap

__all__ = [
    "DRIVE_TIME_MAX_S",
    "SCENE_EXTENT_MAX_M",
    "WORKSPACE_TOLERANCE_M",
    "Bodies",
    "check_consistency",
    "separation_matrix",
]

# Two starts (or goals) exactly at the separation distance are allowed; this absorbs the rounding
# of coordinates written with a few decimals.
SEPARATION_TOLERANCE_M = 1e-9
#: How far a start or goal body may stick out of the workspace (m): a car corner placed exactly
#: on the map edge (939 of the 3000 CL-CBS instances have one) computes a few ulps outside.
WORKSPACE_TOLERANCE_M = 1e-6

#: The largest scene (m across, x or y): the bounding box of the starts, goals, workspace and
#: obstacles. The search samples every vehicle's track every few centimetres of time for as long
#: as it drives, so its memory grows with the distance driven: two vehicles 2 km apart at 2 m/s
#: plan in 0.7 GB and 30 s; a start at x = 1e9 m asked for 395 GiB. A larger site is planned in
#: parts (or in larger units).
SCENE_EXTENT_MAX_M = 2000.0
#: The longest a vehicle may need for its own drive at the least (s): its start-to-goal distance
#: d at v_max, or the 2 sqrt(d / a_t_max) of the triangle profile. The search's memory grows with
#: the time driven as it does with the distance: 10 m at 1e-6 m/s asked for 73 GiB.
DRIVE_TIME_MAX_S = 10_000.0

#: (field, reason) of the first problem a check found.
Problem = tuple[str, str]
#: How many problems a check found, and the first of them.
Finding = tuple[int, Problem | None]

WHICH = ("start", "goal")


@dataclass(frozen=True)
class Bodies:
    """The start and goal bodies of every vehicle.

    ``poses`` ``(V, 2, 3)``: start and goal ``(x, y, heading)``; ``footprints``: one per vehicle,
    None for a disc; ``radii`` ``(V,)``: the disc radius (0 for a rectangle).
    """

    poses: np.ndarray
    footprints: tuple[Footprint | None, ...]
    radii: np.ndarray

    @classmethod
    def of(cls, vehicles: Sequence[Vehicle], footprints: Sequence[Footprint | None]) -> Bodies:
        """The bodies of ``vehicles``; ``footprints`` empty means every vehicle is a disc."""
        shapes = tuple(footprints) or (None,) * len(vehicles)
        poses = np.array([[v.start, v.goal] for v in vehicles], dtype=float).reshape(-1, 2, 3)
        radii = np.array(
            [0.0 if f is not None else v.radius for v, f in zip(vehicles, shapes)], dtype=float
        )
        return cls(poses, shapes, radii)

    @property
    def rectangles(self) -> np.ndarray:
        """Which vehicles are rectangles; shape ``(V,)``."""
        return np.array([f is not None for f in self.footprints], dtype=bool)

    @property
    def reach(self) -> np.ndarray:
        """Largest distance from the pose to a body point (m); shape ``(V,)``."""
        return np.array([r if f is None else f.reach for f, r in zip(self.footprints, self.radii)])

    def core_points(self, i: int) -> np.ndarray:
        """Vehicle ``i``'s core at its start and goal: ``(2, 4, 2)`` corners, ``(2, 1, 2)``
        for a disc's centre."""
        footprint = self.footprints[i]
        if footprint is None:
            return self.poses[i, :, None, :2]
        return footprint.corners_at(self.poses[i])

    def extents(self) -> np.ndarray:
        """``[xmin, ymin, xmax, ymax]`` of every body; shape ``(V, 2, 4)``."""
        out = np.empty(self.poses.shape[:2] + (4,))
        for i in range(len(self.footprints)):
            points = self.core_points(i)  # (2, K, 2)
            r = self.radii[i]
            out[i, :, :2] = points.min(axis=1) - r
            out[i, :, 2:] = points.max(axis=1) + r
        return out

    def core_gaps(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from every core to every point ``(O, 2)``, 0 inside a rectangle; shape
        ``(V, 2, O)``."""
        d = points[None, None, :, :] - self.poses[:, :, None, :2]  # (V, 2, O, 2)
        gaps = np.hypot(d[..., 0], d[..., 1])
        for i, footprint in enumerate(self.footprints):
            if footprint is None:
                continue
            heading = self.poses[i, :, 2:3]  # (2, 1)
            c, s = np.cos(heading), np.sin(heading)
            u = c * d[i, ..., 0] + s * d[i, ..., 1]  # body frame, along the heading
            v = -s * d[i, ..., 0] + c * d[i, ..., 1]
            gx = np.maximum(np.maximum(-footprint.rear - u, u - footprint.front), 0.0)
            gy = np.maximum(np.abs(v) - footprint.width / 2, 0.0)
            gaps[i] = np.hypot(gx, gy)
        return gaps

    @cached_property
    def cores(self) -> np.ndarray:
        """The cores as shapely geometries (polygon or point); object array ``(V, 2)``."""
        out = np.empty(self.poses.shape[:2], dtype=object)
        for i, footprint in enumerate(self.footprints):
            points = self.core_points(i)
            out[i] = shapely.points(points[:, 0]) if footprint is None else shapely.polygons(points)
        return out

    def noun(self, i: int) -> str:
        """How a message names vehicle ``i``'s body."""
        return (
            "body" if self.footprints[i] is not None else f"disc of radius {fmt(self.radii[i])} m"
        )


def check_consistency(
    vehicles: Sequence[Vehicle],
    workspace: tuple[float, float, float, float] | None,
    obstacles: Sequence[Circle | Polygon],
    min_separation: float | None,
    site: SiteMap | None = None,
    limits: Sequence[Limits] = (),
    footprints: Sequence[Footprint | None] = (),
    min_clearance: float = 0.0,
) -> None:
    """Run every check (inside a model validator); the first problem fails validation.

    ``limits`` are the vehicles' own limits (defaults with overrides applied), one per vehicle,
    for the drive-time bound; without them that check is skipped. ``footprints`` are the
    vehicles' bodies (:meth:`fleetplan.model.scenario.Scenario.vehicle_footprint`, None for a
    disc), empty when every vehicle is a disc; ``min_clearance`` (m) the least distance between
    two bodies.

    ``site`` is the scenario's map, whose polygons are the last of ``obstacles``: a start or goal
    on them is reported in map terms (``in an occupied map cell at (x, y)``).
    """
    with np.errstate(over="ignore", invalid="ignore"):  # huge but finite coordinates
        bodies = Bodies.of(vehicles, footprints)
        xy = bodies.poses[..., :2]  # (V, 2, 2)
        rules = _PairRules(bodies, min_separation, min_clearance)
        findings = (
            _ids(vehicles),
            _moves(vehicles),
            _workspace(bodies, workspace),
            _extent(xy, workspace, obstacles),
            _drive_time(xy, vehicles, limits),
            _obstacles(bodies, obstacles, site),
            *(rules.pose_rule(which) for which in WHICH),
            *(rules.body_rule(which) for which in WHICH),
        )
    total = sum(count for count, _ in findings)
    first = next((problem for _, problem in findings if problem is not None), None)
    if first is not None:
        fail(first[1], field=first[0], more=total - 1)


def separation_matrix(
    radii: np.ndarray,
    min_separation: float | None,
    min_clearance: float = 0.0,
    rectangles: np.ndarray | None = None,
) -> np.ndarray:
    """Least allowed pose (reference point) distance (m) of every pair; shape ``(V, V)``,
    symmetric, zero diagonal.

    Two discs: ``max(min_separation or 0, r_i + r_j + min_clearance)``, so their bodies stay
    ``min_clearance`` apart and ``min_separation``, when given, holds as well. A pair with a
    rectangle (``rectangles`` ``(V,)``, default none): ``min_separation`` or 0; its bodies are
    kept apart by the body rule instead.
    """
    radii = np.asarray(radii, dtype=float)
    floor = 0.0 if min_separation is None else float(min_separation)
    required = np.maximum(radii[:, None] + radii[None, :] + min_clearance, floor)
    if rectangles is not None:
        rect = np.asarray(rectangles, dtype=bool)
        required[rect[:, None] | rect[None, :]] = floor
    np.fill_diagonal(required, 0.0)
    return required


def _ids(vehicles: Sequence[Vehicle]) -> Finding:
    seen: dict[str, int] = {}
    count, first = 0, None
    for i, vehicle in enumerate(vehicles):
        if vehicle.id not in seen:
            seen[vehicle.id] = i
            continue
        count += 1
        if first is None:
            first = (
                f"vehicles[{i}].id",
                f"duplicate id {short(vehicle.id)!r} (also vehicles[{seen[vehicle.id]}])",
            )
    return count, first


def _moves(vehicles: Sequence[Vehicle]) -> Finding:
    """A goal pose equal to the start pose leaves nothing to plan: refused, not guessed at."""
    count, first = 0, None
    for i, v in enumerate(vehicles):
        same_place = math.hypot(v.goal[0] - v.start[0], v.goal[1] - v.start[1]) <= 1e-9
        turn = abs(math.remainder(v.goal[2] - v.start[2], 2 * math.pi))
        if not (same_place and turn <= 1e-9):
            continue
        count += 1
        if first is None:
            first = (
                f"vehicles[{i}].goal",
                (
                    "equals its start pose: a vehicle that stays put needs no plan "
                    "(remove it, or model it as a circle obstacle)"
                ),
            )
    return count, first


def _workspace(bodies: Bodies, workspace: tuple[float, float, float, float] | None) -> Finding:
    """Start and goal bodies inside the bounds, up to ``WORKSPACE_TOLERANCE_M``."""
    if workspace is None:
        return 0, None
    ext = bodies.extents()  # (V, 2, 4)
    lo = np.array(workspace[:2]) - WORKSPACE_TOLERANCE_M
    hi = np.array(workspace[2:]) + WORKSPACE_TOLERANCE_M
    outside = (ext[..., :2] < lo).any(axis=-1) | (ext[..., 2:] > hi).any(axis=-1)  # (V, 2)
    if not outside.any():
        return 0, None
    i, which = np.argwhere(outside)[0]
    bounds = ", ".join(fmt(b) for b in workspace)
    noun = "body" if bodies.footprints[i] is not None else "disc"
    return int(outside.sum()), (
        f"vehicles[{i}].{WHICH[which]}",
        f"{noun} leaves workspace [{bounds}]",
    )


def _extent(
    poses: np.ndarray,
    workspace: tuple[float, float, float, float] | None,
    obstacles: Sequence[Circle | Polygon],
) -> Finding:
    """The scene (``poses`` ``(V, 2, 2)``, the workspace, the obstacles) at most
    ``SCENE_EXTENT_MAX_M`` across; the field named is the point farthest from the median of
    the starts and goals."""
    points = [poses.reshape(-1, 2)]
    fields = [f"vehicles[{i}].{w}" for i in range(poses.shape[0]) for w in ("start", "goal")]
    if workspace is not None:
        points.append(np.array([workspace[:2], workspace[2:]], dtype=float))
        fields += ["workspace", "workspace"]
    for k, obstacle in enumerate(obstacles):
        if isinstance(obstacle, Circle):
            c, r = np.asarray(obstacle.center, dtype=float), float(obstacle.radius)
            corners = np.array([c - r, c + r])
        else:
            corners = np.asarray(obstacle.vertices, dtype=float)
        points.append(corners)
        fields += [f"obstacles[{k}]"] * len(corners)
    xy = np.concatenate(points)  # (N, 2)
    across = xy.max(axis=0) - xy.min(axis=0)  # (2,); inf when it overflows
    if not (across.max() > SCENE_EXTENT_MAX_M):
        return 0, None
    centre = np.median(poses.reshape(-1, 2), axis=0)
    off = np.abs(xy - centre)
    n, axis = np.unravel_index(int(np.argmax(off)), off.shape)
    width = float(across[axis])
    width_text = fmt(width) if math.isfinite(width) else f"over {fmt(np.finfo(float).max)}"
    return 1, (
        fields[n],
        (
            f"{'xy'[axis]} = {xy[n, axis]:.6g} m puts the scene {width_text} m across, over the "
            f"limit of {fmt(SCENE_EXTENT_MAX_M)} m (the search's memory grows with the distance "
            "driven; plan a large site in parts)"
        ),
    )


def _drive_time(
    poses: np.ndarray, vehicles: Sequence[Vehicle], limits: Sequence[Limits]
) -> Finding:
    """Every vehicle's least drive time (``poses`` ``(V, 2, 2)``) at most ``DRIVE_TIME_MAX_S``;
    the field named is the limit that makes it long (the vehicle's override, else the default)."""
    slow = []
    for i, lim in enumerate(limits):
        d = float(np.hypot(*(poses[i, 1] - poses[i, 0])))
        by_speed, by_accel = d / lim.v_max, 2.0 * math.sqrt(d / lim.a_t_max)
        if max(by_speed, by_accel) > DRIVE_TIME_MAX_S:
            slow.append((i, d, by_speed >= by_accel))
    if not slow:
        return 0, None
    i, d, speed = slow[0]
    name = "v_max" if speed else "a_t_max"
    override = vehicles[i].limits
    own = override is not None and getattr(override, name) is not None
    value = getattr(limits[i], name)
    took = d / value if speed else 2.0 * math.sqrt(d / value)
    return len(slow), (
        f"vehicles[{i}].limits.{name}" if own else f"limits.{name}",
        (
            f"{fmt(value)} makes vehicles[{i}]'s {fmt(d)} m drive take at least {took:.3g} s, over "
            f"the limit of {fmt(DRIVE_TIME_MAX_S)} s (the search's memory grows with the time "
            "driven)"
        ),
    )


def _obstacles(
    bodies: Bodies, obstacles: Sequence[Circle | Polygon], site: SiteMap | None = None
) -> Finding:
    """Start and goal bodies clear of every obstacle (touching is allowed)."""
    if not obstacles:
        return 0, None
    overlap = np.zeros(bodies.poses.shape[:2] + (len(obstacles),), dtype=bool)  # (V, 2, O)
    circles = [k for k, o in enumerate(obstacles) if isinstance(o, Circle)]
    if circles:
        centres = np.array([obstacles[k].center for k in circles], dtype=float)  # (C, 2)
        reach = np.array([obstacles[k].radius for k in circles])[None, None, :]
        gaps = bodies.core_gaps(centres)  # (V, 2, C)
        overlap[..., circles] = gaps < reach + bodies.radii[:, None, None]
    polygons = [k for k, o in enumerate(obstacles) if isinstance(o, Polygon)]
    if polygons:
        cores = bodies.cores.ravel()
        grown = np.repeat(bodies.radii, 2)
        for k in polygons:
            shape = obstacles[k].shapely()
            hit = shapely.distance(cores, shape) < grown
            hit |= shapely.intersects(cores, shape) & ~shapely.touches(cores, shape)
            overlap[..., k] = hit.reshape(bodies.poses.shape[:2])
    if not overlap.any():
        return 0, None
    i, which, k = np.argwhere(overlap)[0]
    field = f"vehicles[{i}].{WHICH[which]}"
    if site is not None and k >= len(obstacles) - len(site.polygons):
        reason = _on_map(bodies.poses[i, which, :2], bodies.noun(i), site)
        return int(overlap.sum()), (field, reason)
    return int(overlap.sum()), (field, f"{bodies.noun(i)} overlaps obstacles[{k}]")


def _on_map(xy: np.ndarray, noun: str, site: SiteMap) -> str:
    """Why a body posed at ``xy`` ``(2,)`` overlapping a map polygon is refused, in map terms."""
    blocked = site.blocked_cell(xy)
    if blocked is not None:
        kind, (cx, cy) = blocked
        return f"in an {kind} map cell at ({fmt(cx)}, {fmt(cy)})"
    return (
        f"{noun} overlaps the map's obstacles (occupied cells grown by "
        f"at most {fmt(1.16 * site.tolerance)} m)"
    )


class _PairRules:
    """The pairwise checks of starts (or goals): the pose rule for every pair, the body rule for
    pairs with a rectangle."""

    def __init__(self, bodies: Bodies, min_separation: float | None, min_clearance: float) -> None:
        self.bodies = bodies
        self.min_separation = min_separation
        self.min_clearance = float(min_clearance)
        self.rect = bodies.rectangles
        self.required = separation_matrix(
            bodies.radii, min_separation, self.min_clearance, self.rect
        )

    def pose_rule(self, which: Literal["start", "goal"]) -> Finding:
        """Starts (or goals) at least :func:`separation_matrix` apart."""
        p = self.bodies.poses[:, WHICH.index(which), :2]  # (V, 2)
        gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])  # (V, V)
        # Lower triangle: row j > column i, so the first hit names the later vehicle.
        close = np.tril(gap < self.required - SEPARATION_TOLERANCE_M, k=-1)
        if not close.any():
            return 0, None
        j, i = np.argwhere(close)[0]
        d_text, s_text = fmt_apart(float(gap[j, i]), float(self.required[j, i]))
        return int(close.sum()), (
            f"vehicles[{j}].{which}",
            f"{d_text} m from vehicles[{i}].{which}, closer than {self._rule(i, j)} {s_text} m",
        )

    def _rule(self, i: int, j: int) -> str:
        """What sets the required pose distance of the pair, in words."""
        if self.rect[i] or self.rect[j]:
            return "min_separation"
        sum_of_radii = self.bodies.radii[i] + self.bodies.radii[j] + self.min_clearance
        if self.min_separation is not None and self.min_separation >= sum_of_radii:
            return "min_separation"
        return "the sum of radii plus min_clearance" if self.min_clearance else "the sum of radii"

    def body_rule(self, which: Literal["start", "goal"]) -> Finding:
        """Bodies of pairs with a rectangle at least ``min_clearance`` apart, never overlapping."""
        w = WHICH.index(which)
        jj, ii = self._candidates(w)
        if len(jj) == 0:
            return 0, None
        cores = self.bodies.cores[:, w]
        a, b = cores[jj], cores[ii]
        gap = shapely.distance(a, b) - self.bodies.radii[jj] - self.bodies.radii[ii]
        overlap = (gap < 0) | (shapely.intersects(a, b) & ~shapely.touches(a, b))
        bad = overlap | (gap < self.min_clearance - SEPARATION_TOLERANCE_M)
        if not bad.any():
            return 0, None
        k = int(np.argmax(bad))
        j, i = int(jj[k]), int(ii[k])
        if overlap[k]:
            reason = f"body overlaps the body of vehicles[{i}].{which}"
        else:
            d_text, c_text = fmt_apart(float(gap[k]), self.min_clearance)
            reason = (
                f"body {d_text} m from the body of vehicles[{i}].{which}, "
                f"closer than min_clearance {c_text} m"
            )
        return int(bad.sum()), (f"vehicles[{j}].{which}", reason)

    def _candidates(self, w: int) -> tuple[np.ndarray, np.ndarray]:
        """Pairs ``(j, i)``, ``j > i``, with a rectangle whose bodies may be closer than
        ``min_clearance``: their poses are closer than both reaches and the clearance."""
        p = self.bodies.poses[:, w, :2]
        gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
        reach = self.bodies.reach
        near = gap <= reach[:, None] + reach[None, :] + self.min_clearance + 1e-6
        with_rect = self.rect[:, None] | self.rect[None, :]
        return np.nonzero(np.tril(near & with_rect, k=-1))
