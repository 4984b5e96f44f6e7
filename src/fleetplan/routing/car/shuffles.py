"""Out of a pocket by shuffling: forward and reverse arcs in turn, as a driver turns in a narrow
street, from a pose where every primitive is blocked within a few decimetres."""

from __future__ import annotations

import numpy as np

from fleetplan.routing.car.collision import CLEAR_SPACING_M, Collider, clear_length
from fleetplan.routing.car.segments import FloatArray, advance

#: A pose from which no primitive (left, straight, right; forward or reverse) is clear for
#: this far (m), nor for a step of the search, is in a pocket: the route leaves it by
#: :func:`shuffle_out` first, until a primitive is clear for ESCAPE_ROOM_M. (Before, no car of
#: CL-CBS with less than 0.65 m along every arc was planned except by the tight route.)
POCKET_ROOM_M = 0.75
ESCAPE_ROOM_M = 1.5
#: Longest move of a shuffle (m), and most moves tried.
SHUFFLE_MOVE_M = 1.5
SHUFFLE_MOVES = 60


def free_room(pose: FloatArray, r: float, collider: Collider, reverse: bool, cap: float) -> float:
    """The longest clear start (m, at most ``cap``) of the six primitives from ``pose`` ``(3,)``
    (left, straight and right arcs of radius ``r``, forward and with ``reverse`` backward)."""
    signs = (1.0, -1.0) if reverse else (1.0,)
    steer = np.tile([1.0, 0.0, -1.0], len(signs))
    length = np.repeat(signs, 3) * cap
    return float(clear_length(pose, steer, length, r, collider).max())


def shuffle_out(pose: FloatArray, r: float, collider: Collider) -> FloatArray | None:
    """Segments ``(S, 2)`` that shuffle a car out of a pocket at ``pose`` ``(3,)``, or None.

    Like a driver turning in a narrow street: forward and reverse arcs of radius ``r`` in turn,
    each as long as it stays clear (at most :data:`SHUFFLE_MOVE_M`), steered so that every one
    turns the heading the same way (left forward, right in reverse, or the mirror), until a
    primitive is clear for :data:`ESCAPE_ROOM_M`. Of the four ways (turning left or right,
    forward or reverse first), the one that gets out in the fewest moves; deterministic.
    """
    best: FloatArray | None = None
    for turn in (1.0, -1.0):
        for first in (1.0, -1.0):
            moves = _shuffle(pose, r, collider, turn, first, None if best is None else len(best))
            if moves is not None:
                best = moves
    return best


def _shuffle(
    pose: FloatArray, r: float, collider: Collider, turn: float, first: float, fewer: int | None
) -> FloatArray | None:
    """One way out: segments ``(S, 2)``, turning the heading by sign ``turn`` and driving
    direction ``first`` first, in fewer than ``fewer`` moves (None: any number); or None."""
    cur = np.asarray(pose, dtype=float)
    segs: list[tuple[float, float]] = []
    drive = first
    for _ in range(SHUFFLE_MOVES):
        if fewer is not None and len(segs) >= fewer:
            return None
        steer = turn * drive  # heading turns by turn x length / r either way
        room = clear_length(
            cur, np.array([steer]), np.array([drive * SHUFFLE_MOVE_M]), r, collider
        )[0]
        length = room - CLEAR_SPACING_M
        if length < 2 * CLEAR_SPACING_M:
            return None
        segs.append((steer, drive * length))
        cur = advance(cur, steer, drive * length, r)
        drive = -drive
        if free_room(cur, r, collider, True, ESCAPE_ROOM_M) >= ESCAPE_ROOM_M:
            return np.array(segs) if fewer is None or len(segs) < fewer else None
    return None
