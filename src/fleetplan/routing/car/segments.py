"""Segments, the vocabulary of every car path, and the poses they reach.

A *segment* is a row ``(steer, length)`` with ``steer`` +1 (left: the centre of rotation on the
body's left), 0 (straight) or -1 (right) and a signed ``length`` in m, negative when driven in
reverse. Reversing moves the body along ``heading + pi``; its heading still turns with the
motion, so the pose after a segment is the same function of the signed length either way (the
heading changes by ``steer * length / turn_radius``). A pose is ``(x m, y m, heading rad)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Steering of a segment: left, straight, right.
LEFT, STRAIGHT, RIGHT = 1, 0, -1
TWO_PI = 2.0 * math.pi
#: Segments shorter than this (m) are numerical noise of the word formulas, not motions.
NOISE_M = 1e-7
#: Slack of the word formulas' existence conditions (a touching circle is a solution, whatever
#: the rounding).
EDGE = 1e-10


def segment_poses(start: ArrayLike, segments: ArrayLike, turn_radius: float) -> FloatArray:
    """Poses at the ends of consecutive segments ``(S, 2)`` from ``start`` ``(3,)``: ``(S+1, 3)``.

    Headings are accumulated, not wrapped.
    """
    pose = np.asarray(start, dtype=float)
    seg = np.asarray(segments, dtype=float).reshape(-1, 2)
    out = np.empty((len(seg) + 1, 3))
    out[0] = pose
    for i, (steer, length) in enumerate(seg):
        out[i + 1] = advance(out[i], steer, length, turn_radius)
    return out


def advance(pose: FloatArray, steer: float, length: float, r: float) -> FloatArray:
    """Pose ``(3,)`` after one segment from ``pose`` ``(3,)`` on arcs of radius ``r`` (exact)."""
    dth = steer * length / r
    # Chord of the arc: length * sin(dth/2) / (dth/2), along the mean heading.
    chord = length * np.sinc(dth / TWO_PI)
    mid = pose[2] + 0.5 * dth
    return np.array(
        [pose[0] + chord * math.cos(mid), pose[1] + chord * math.sin(mid), pose[2] + dth]
    )


def sample_paths(
    pose: FloatArray, steer: FloatArray, lengths: FloatArray, r: float, spacing: float
) -> FloatArray:
    """Points ``(B, M, 2)`` along B paths from ``pose`` ``(3,)``, at most ``spacing`` (m) apart.

    ``steer``, ``lengths`` ``(B, k)``: the paths' segments (zero-length ones allowed). Every
    segment's end is a sample, so a cusp is never cut off by a chord.
    """
    b = lengths.shape[0]
    x, y, th = np.full(b, pose[0]), np.full(b, pose[1]), np.full(b, pose[2])
    chunks = [np.stack([x, y], -1)[:, None, :]]
    for j in range(lengths.shape[1]):
        s = lengths[:, j]
        n = max(1, math.ceil(float(np.abs(s).max()) / spacing))
        f = np.arange(1, n + 1) / n
        dth = (steer[:, j] * s / r)[:, None] * f  # (B, n)
        chord = s[:, None] * f * np.sinc(dth / TWO_PI)
        mid = th[:, None] + 0.5 * dth
        px = x[:, None] + chord * np.cos(mid)
        py = y[:, None] + chord * np.sin(mid)
        chunks.append(np.stack([px, py], -1))
        x, y, th = px[:, -1], py[:, -1], th + dth[:, -1]
    return np.concatenate(chunks, axis=1)


def wrap_angle(a: FloatArray | float) -> Any:
    """Angles (rad) to ``(-pi, pi]``."""
    return math.pi - np.mod(math.pi - np.asarray(a, dtype=float), TWO_PI)


def goal_in_start_frame(
    start: FloatArray, goal: FloatArray, r: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Goal ``(..., 3)`` in the frame of start ``(..., 3)``: ``x``, ``y`` in units of ``r``, and
    the heading change (rad), each ``(...)``."""
    dx = goal[..., 0] - start[..., 0]
    dy = goal[..., 1] - start[..., 1]
    c, s = np.cos(start[..., 2]), np.sin(start[..., 2])
    return (c * dx + s * dy) / r, (c * dy - s * dx) / r, goal[..., 2] - start[..., 2]
