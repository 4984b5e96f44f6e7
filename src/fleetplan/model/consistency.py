"""The scenario's cross-field checks: unique ids, a move for every vehicle, start and goal discs
inside the workspace, a scene at most ``SCENE_EXTENT_MAX_M`` across, start and goal discs clear
of the obstacles and apart from each other.

Every check counts its problems and names the first, so one message can say
``vehicles[1].start: ... (and 3 more problems)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
import shapely

from fleetplan.model.errors import fail, fmt, fmt_apart, short
from fleetplan.model.obstacles import Circle, Polygon
from fleetplan.model.vehicle import Vehicle

if TYPE_CHECKING:
    from fleetplan.model.limits import Limits
    from fleetplan.model.sitemap import SiteMap

__all__ = ["DRIVE_TIME_MAX_S", "SCENE_EXTENT_MAX_M", "check_consistency", "separation_matrix"]

# Two starts (or goals) exactly at the separation distance are allowed; this absorbs the rounding
# of coordinates written with a few decimals.
SEPARATION_TOLERANCE_M = 1e-9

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


def check_consistency(
    vehicles: Sequence[Vehicle],
    workspace: tuple[float, float, float, float] | None,
    obstacles: Sequence[Circle | Polygon],
    min_separation: float | None,
    site: SiteMap | None = None,
    limits: Sequence[Limits] = (),
) -> None:
    """Run every check (inside a model validator); the first problem fails validation.

    ``limits`` are the vehicles' own limits (defaults with overrides applied), one per vehicle,
    for the drive-time bound; without them that check is skipped.

    ``site`` is the scenario's map, whose polygons are the last of ``obstacles``: a start or goal
    on them is reported in map terms (``in an occupied map cell at (x, y)``).
    """
    with np.errstate(over="ignore", invalid="ignore"):  # huge but finite coordinates
        poses = np.array([[v.start[:2], v.goal[:2]] for v in vehicles], dtype=float)  # (V, 2, 2)
        radii = np.array([v.radius for v in vehicles], dtype=float)  # (V,)
        required = separation_matrix(radii, min_separation)
        findings = (
            _ids(vehicles),
            _moves(vehicles),
            _workspace(poses, radii, workspace),
            _extent(poses, workspace, obstacles),
            _drive_time(poses, vehicles, limits),
            _obstacles(poses, radii, obstacles, site),
            _separation(poses[:, 0], required, "start", min_separation),
            _separation(poses[:, 1], required, "goal", min_separation),
        )
    total = sum(count for count, _ in findings)
    first = next((problem for _, problem in findings if problem is not None), None)
    if first is not None:
        fail(first[1], field=first[0], more=total - 1)


def separation_matrix(radii: np.ndarray, min_separation: float | None) -> np.ndarray:
    """Least allowed centre distance (m) of every pair; shape ``(V, V)``, zero diagonal.

    ``min_separation`` when given, otherwise the sum of the two radii (discs may touch).
    """
    if min_separation is not None:
        required = np.full((len(radii),) * 2, min_separation, dtype=float)
    else:
        required = radii[:, None] + radii[None, :]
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


def _workspace(
    poses: np.ndarray, radii: np.ndarray, workspace: tuple[float, float, float, float] | None
) -> Finding:
    """Start and goal discs (``poses`` ``(V, 2, 2)``, ``radii`` ``(V,)``) inside the bounds."""
    if workspace is None:
        return 0, None
    xmin, ymin, xmax, ymax = workspace
    r = radii[:, None]
    outside = (
        (poses[..., 0] - r < xmin)
        | (poses[..., 0] + r > xmax)
        | (poses[..., 1] - r < ymin)
        | (poses[..., 1] + r > ymax)
    )  # (V, 2)
    if not outside.any():
        return 0, None
    i, which = np.argwhere(outside)[0]
    bounds = ", ".join(fmt(b) for b in workspace)
    return int(outside.sum()), (
        f"vehicles[{i}].{('start', 'goal')[which]}",
        f"disc leaves workspace [{bounds}]",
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
    poses: np.ndarray,
    radii: np.ndarray,
    obstacles: Sequence[Circle | Polygon],
    site: SiteMap | None = None,
) -> Finding:
    """Start and goal discs clear of every obstacle (touching is allowed)."""
    if not obstacles:
        return 0, None
    r = radii[:, None]
    overlap = np.zeros(poses.shape[:2] + (len(obstacles),), dtype=bool)  # (V, 2, O)
    for k, obstacle in enumerate(obstacles):
        if isinstance(obstacle, Circle):
            gap = np.hypot(poses[..., 0] - obstacle.center[0], poses[..., 1] - obstacle.center[1])
            overlap[..., k] = gap < obstacle.radius + r
        else:
            shape = obstacle.shapely()
            flat = poses.reshape(-1, 2)
            inside = shapely.contains_xy(shape, flat[:, 0], flat[:, 1])
            gap = shapely.distance(shape, shapely.points(flat))
            overlap[..., k] = (inside | (gap < np.repeat(r, 2, axis=1).ravel())).reshape(
                poses.shape[:2]
            )
    if not overlap.any():
        return 0, None
    i, which, k = np.argwhere(overlap)[0]
    field = f"vehicles[{i}].{('start', 'goal')[which]}"
    if site is not None and k >= len(obstacles) - len(site.polygons):
        return int(overlap.sum()), (field, _on_map(poses[i, which], radii[i], site))
    return int(overlap.sum()), (field, f"disc of radius {fmt(radii[i])} m overlaps obstacles[{k}]")


def _on_map(xy: np.ndarray, radius: float, site: SiteMap) -> str:
    """Why a disc at ``xy`` ``(2,)`` overlapping a map polygon is refused, in map terms."""
    blocked = site.blocked_cell(xy)
    if blocked is not None:
        kind, (cx, cy) = blocked
        return f"in an {kind} map cell at ({fmt(cx)}, {fmt(cy)})"
    return (
        f"disc of radius {fmt(radius)} m overlaps the map's obstacles (occupied cells grown by "
        f"at most {fmt(1.16 * site.tolerance)} m)"
    )


def _separation(
    p: np.ndarray,
    required: np.ndarray,
    which: Literal["start", "goal"],
    min_separation: float | None,
) -> Finding:
    """Starts (or goals) ``p`` ``(V, 2)`` at least ``required`` ``(V, V)`` apart."""
    gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])  # (V, V)
    # Lower triangle: row j > column i, so the first hit names the later vehicle.
    close = np.tril(gap < required - SEPARATION_TOLERANCE_M, k=-1)
    if not close.any():
        return 0, None
    j, i = np.argwhere(close)[0]
    d_text, s_text = fmt_apart(float(gap[j, i]), float(required[j, i]))
    rule = (
        f"min_separation {s_text} m"
        if min_separation is not None
        else f"the sum of radii {s_text} m"
    )
    return int(close.sum()), (
        f"vehicles[{j}].{which}",
        f"{d_text} m from vehicles[{i}].{which}, closer than {rule}",
    )
