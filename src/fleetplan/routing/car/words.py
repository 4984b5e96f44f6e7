"""Path words between two poses, ignoring obstacles: Reeds-Shepp with reverse gear
(:mod:`.reeds_shepp`), Dubins forward only (:mod:`.dubins`); the shortest of them and its length.

Poses ``(x m, y m, heading rad)``; paths as segments ``(steer, signed length m)``
(:mod:`.segments`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fleetplan.routing.car.dubins import DUBINS_STEER, dubins_words
from fleetplan.routing.car.reeds_shepp import RS_STEER, rs_words
from fleetplan.routing.car.segments import NOISE_M, FloatArray, goal_in_start_frame


def path_words(
    start: FloatArray, goal: FloatArray, r: float, reverse: bool
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.int_]]:
    """All words from start ``(N, 3)`` to goal ``(N, 3)`` on arcs of radius ``r`` (m): lengths
    ``(N, W, k)`` in m, validity ``(N, W)`` and steering ``(W, k)``; Reeds-Shepp with
    ``reverse``, else Dubins."""
    x, y, phi = goal_in_start_frame(start, goal, r)
    if reverse:
        lengths, ok = rs_words(x, y, phi)
        return lengths * r, ok, RS_STEER
    lengths, ok = dubins_words(x, y, phi)
    return lengths * r, ok, DUBINS_STEER


def _shortest(start: ArrayLike, goal: ArrayLike, r: float, reverse: bool) -> FloatArray:
    s = np.asarray(start, dtype=float).reshape(1, 3)
    g = np.asarray(goal, dtype=float).reshape(1, 3)
    lengths, ok, steer = path_words(s, g, r, reverse)
    total = np.where(ok[0], np.abs(lengths[0]).sum(-1), np.inf)
    w = int(np.argmin(total))
    keep = np.abs(lengths[0, w]) > NOISE_M
    return np.stack([steer[w][keep].astype(float), lengths[0, w][keep]], axis=-1)


def _length(start: ArrayLike, goal: ArrayLike, r: float, reverse: bool) -> FloatArray:
    s, g = np.broadcast_arrays(np.asarray(start, dtype=float), np.asarray(goal, dtype=float))
    shape = s.shape[:-1]
    lengths, ok, _ = path_words(s.reshape(-1, 3), g.reshape(-1, 3), r, reverse)
    total = np.where(ok, np.abs(lengths).sum(-1), np.inf).min(-1)
    return total.reshape(shape)


def reeds_shepp_path(start: ArrayLike, goal: ArrayLike, turn_radius: float) -> FloatArray:
    """The shortest Reeds-Shepp path from pose ``start`` ``(3,)`` to ``goal`` ``(3,)``.

    Returns segments ``(S, 2)`` of ``(steer, signed length m)`` (:mod:`.segments`), S <= 5,
    zero-length segments left out.
    """
    return _shortest(start, goal, float(turn_radius), True)


def reeds_shepp_length(start: ArrayLike, goal: ArrayLike, turn_radius: float) -> FloatArray:
    """Length (m) of the shortest Reeds-Shepp path; poses ``(..., 3)`` broadcast -> ``(...)``."""
    return _length(start, goal, float(turn_radius), True)


def dubins_path(start: ArrayLike, goal: ArrayLike, turn_radius: float) -> FloatArray:
    """The shortest forward-only (Dubins) path, as segments ``(S, 2)``, S <= 3."""
    return _shortest(start, goal, float(turn_radius), False)


def dubins_length(start: ArrayLike, goal: ArrayLike, turn_radius: float) -> FloatArray:
    """Length (m) of the shortest Dubins path; poses ``(..., 3)`` broadcast -> ``(...)``."""
    return _length(start, goal, float(turn_radius), False)
