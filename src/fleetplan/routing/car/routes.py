"""A bounded-curvature route with reverse gear for one car alone: the public entry point.

:func:`car_route` checks its arguments, shuffles out of pockets at either end
(:mod:`.shuffles`), runs the hybrid A* between the poses reached (:mod:`.hybrid_astar`),
shortens its result by single words (:mod:`.joins`) and cuts it into pieces of one primitive
each (:mod:`.pieces`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.collision import SAMPLE_SPACING_M, Collider
from fleetplan.routing.car.heuristic import GridDistance
from fleetplan.routing.car.hybrid_astar import Search
from fleetplan.routing.car.pieces import CarRoute, route_from_segments
from fleetplan.routing.car.segments import FloatArray, segment_poses
from fleetplan.routing.car.shuffles import ESCAPE_ROOM_M, POCKET_ROOM_M, free_room, shuffle_out


@dataclass(frozen=True)
class _Query:
    """The checked arguments of :func:`car_route`; ``reach`` (m): vehicle radius plus
    clearance; ``resolution`` (m): the cell size."""

    start: FloatArray
    goal: FloatArray
    r: float
    obstacles: ObstacleField
    reach: float
    resolution: float
    allow_reverse: bool
    max_expansions: int
    reverse_penalty: float
    switch_penalty: float


def _pose(value: Any, name: str) -> FloatArray:
    try:
        pose = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a pose (x, y, heading), got {value!r}") from None
    if pose.shape != (3,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"{name}: must be 3 finite numbers (x, y, heading), got {value!r}")
    return pose


def _positive(value: Any, name: str, *, zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not zero):
        raise ValueError(
            f"{name}: must be a finite number {'>=' if zero else '>'} 0, got {value!r}"
        )
    return v


def _query(
    start: ArrayLike,
    goal: ArrayLike,
    turn_radius: float,
    obstacles: ObstacleField,
    vehicle_radius: float,
    *,
    allow_reverse: Any,
    clearance: Any,
    resolution: Any,
    max_expansions: Any,
    reverse_penalty: Any,
    switch_penalty: Any,
) -> _Query:
    """The arguments of :func:`car_route` checked, in the order of its signature."""
    s = _pose(start, "start")
    g = _pose(goal, "goal")
    r = _positive(turn_radius, "turn_radius")
    if not isinstance(obstacles, ObstacleField):
        raise TypeError(f"obstacles: must be an ObstacleField, got {type(obstacles).__name__}")
    reach = _positive(vehicle_radius, "vehicle_radius", zero=True)
    reach += _positive(clearance, "clearance", zero=True)
    res = r / 3.0 if resolution is None else _positive(resolution, "resolution")
    if not isinstance(allow_reverse, bool):
        raise TypeError(f"allow_reverse: must be True or False, got {allow_reverse!r}")
    if isinstance(max_expansions, bool) or not isinstance(max_expansions, (int, np.integer)):
        raise TypeError(f"max_expansions: must be an integer, got {max_expansions!r}")
    if max_expansions < 1:
        raise ValueError(f"max_expansions: must be >= 1, got {max_expansions!r}")
    rev_pen = _positive(reverse_penalty, "reverse_penalty")
    sw_pen = _positive(switch_penalty, "switch_penalty", zero=True)
    return _Query(
        s, g, r, obstacles, reach, res, allow_reverse, int(max_expansions), rev_pen, sw_pen
    )


def car_route(
    start: ArrayLike,
    goal: ArrayLike,
    turn_radius: float,
    obstacles: ObstacleField,
    vehicle_radius: float,
    *,
    allow_reverse: bool = True,
    clearance: float = 0.1,
    resolution: float | None = None,
    max_expansions: int = 20000,
    reverse_penalty: float = 1.5,
    switch_penalty: float = 3.0,
    from_goal: bool = False,
) -> CarRoute | None:
    """A collision-free route of arcs of ``turn_radius`` and straights from ``start`` to ``goal``.

    ``start``, ``goal``: body poses ``(3,)`` ``(x m, y m, heading rad)``. ``turn_radius`` (m):
    the radius of every arc. A pose is free when the disc of ``vehicle_radius + clearance`` (m)
    about it overlaps no circle or polygon of ``obstacles`` and lies inside its workspace;
    every primitive is checked at samples at most 0.25 m apart (chords between them, see
    :class:`.collision.Collider`). ``allow_reverse``: whether reverse gear may be used.
    ``resolution`` (m): the search's cell size, default ``turn_radius / 3``; primitives are 1.5
    cells long. The search cost is the length driven, times ``reverse_penalty`` in reverse, plus
    ``switch_penalty`` (m) per change of direction. ``from_goal`` (with reverse gear only)
    searches from the goal to the start and returns that route reversed
    (:meth:`CarRoute.reversed`): the search finds its way out of a tight pocket by shuffling,
    but rarely into one, so a pocket at the goal is best searched from.

    Every piece between consecutive poses of the result is one arc (at most 90 degrees) or
    straight driven one way; a run shorter than :data:`.pieces.SHORT_PIECE_M` is merged into a
    neighbour driven the same way where the merged piece stays within
    :data:`.pieces.MERGE_TOLERANCE_M` of one such primitive. Returns None when the start or goal
    pose is not free or no route was found within ``max_expansions`` expanded cells.
    Deterministic: no randomness is involved.

    Raises ``ValueError`` (``TypeError`` for a wrong type) naming a bad argument.
    """
    q = _query(
        start,
        goal,
        turn_radius,
        obstacles,
        vehicle_radius,
        allow_reverse=allow_reverse,
        clearance=clearance,
        resolution=resolution,
        max_expansions=max_expansions,
        reverse_penalty=reverse_penalty,
        switch_penalty=switch_penalty,
    )
    if not from_goal:
        return _search_route(q)
    if not allow_reverse:
        raise ValueError("from_goal: needs allow_reverse (a forward-only route is not reversible)")
    back = _search_route(dataclasses.replace(q, start=q.goal, goal=q.start))
    return None if back is None else back.reversed()


def _pocket_exit(
    pose: FloatArray, r: float, collider: Collider, step: float, allow_reverse: bool
) -> FloatArray | None:
    """Shuffles ``(S, 2)`` out of a pocket at ``pose`` ``(3,)``: none (``(0, 2)``) when a
    primitive is clear for :data:`.shuffles.POCKET_ROOM_M` or a ``step`` (m) of the search, or
    without reverse gear; None when stuck."""
    if not allow_reverse:
        return np.zeros((0, 2))
    room = free_room(pose, r, collider, True, ESCAPE_ROOM_M)
    return shuffle_out(pose, r, collider) if room < min(POCKET_ROOM_M, step) else np.zeros((0, 2))


def _search_route(q: _Query) -> CarRoute | None:
    """:func:`car_route` from ``q.start`` to ``q.goal``."""
    s, g, r, reach = q.start, q.goal, q.r, q.reach
    sagitta = SAMPLE_SPACING_M**2 / (8.0 * r)
    ends = np.stack([s[:2], g[:2]])[:, None, :]  # (2, 1, 2): each pose alone
    if not Collider(q.obstacles, reach, 0.0).free(ends).all():
        return None
    collider = Collider(q.obstacles, reach, sagitta)
    # A pose in a pocket (every primitive blocked within a few decimetres) is left by
    # shuffling first; the search then runs between the poses the shuffles reach.
    step = 1.5 * q.resolution
    out_of_start = _pocket_exit(s, r, collider, step, q.allow_reverse)
    if out_of_start is None:
        return None
    out_of_goal = _pocket_exit(g, r, collider, step, q.allow_reverse)
    if out_of_goal is None:
        return None
    a = segment_poses(s, out_of_start, r)[-1] if len(out_of_start) else s
    b = segment_poses(g, out_of_goal, r)[-1] if len(out_of_goal) else g
    pad = max(4.0 * r + reach, 10.0, 0.5 * float(np.hypot(*(b[:2] - a[:2]))))
    grid = GridDistance(q.obstacles, reach, b, a, q.resolution, pad=pad)
    search = Search(
        a,
        b,
        r,
        collider,
        grid,
        q.resolution,
        q.allow_reverse,
        q.max_expansions,
        q.reverse_penalty,
        q.switch_penalty,
    )
    segments = search.run()
    if segments is None:
        return None
    segments = search.shortcut(segments)
    # Into the goal's pocket: its shuffles driven backwards, last one first.
    into_goal = out_of_goal[::-1] * np.array([1.0, -1.0])
    return route_from_segments(s, g, np.concatenate([out_of_start, segments, into_goal]), r)
