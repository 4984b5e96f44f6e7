"""The scenario's cross-field checks: unique ids, a move for every vehicle, start and goal discs
inside the workspace, clear of the obstacles, and apart from each other.

Every check counts its problems and names the first, so one message can say
``vehicles[1].start: ... (and 3 more problems)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
import shapely

from fleetplan.model.errors import fail, fmt, fmt_apart, short
from fleetplan.model.obstacles import Circle, Polygon
from fleetplan.model.vehicle import Vehicle

__all__ = ["check_consistency", "separation_matrix"]

# Two starts (or goals) exactly at the separation distance are allowed; this absorbs the rounding
# of coordinates written with a few decimals.
SEPARATION_TOLERANCE_M = 1e-9

#: (field, reason) of the first problem a check found.
Problem = tuple[str, str]
#: How many problems a check found, and the first of them.
Finding = tuple[int, Problem | None]


def check_consistency(
    vehicles: Sequence[Vehicle],
    workspace: tuple[float, float, float, float] | None,
    obstacles: Sequence[Circle | Polygon],
    min_separation: float | None,
) -> None:
    """Run every check (inside a model validator); the first problem fails validation."""
    with np.errstate(over="ignore", invalid="ignore"):  # huge but finite coordinates
        poses = np.array([[v.start[:2], v.goal[:2]] for v in vehicles], dtype=float)  # (V, 2, 2)
        radii = np.array([v.radius for v in vehicles], dtype=float)  # (V,)
        required = separation_matrix(radii, min_separation)
        findings = (
            _ids(vehicles),
            _moves(vehicles),
            _workspace(poses, radii, workspace),
            _obstacles(poses, radii, obstacles),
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


def _obstacles(
    poses: np.ndarray, radii: np.ndarray, obstacles: Sequence[Circle | Polygon]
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
    return int(overlap.sum()), (
        f"vehicles[{i}].{('start', 'goal')[which]}",
        f"disc of radius {fmt(radii[i])} m overlaps obstacles[{k}]",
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
