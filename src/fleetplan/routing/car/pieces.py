"""From segments to a car route: pieces that are one primitive each, so one cubic each.

The route seeds the swarm's cubic pieces (:mod:`fleetplan.geometry.bezier`): a chain of body
poses such that the path between two consecutive poses is one primitive, a straight segment or
a circular arc of at most 90 degrees, driven in one direction. Cusps (changes between forward
and reverse) therefore happen only at poses, and every arc has the planning radius, so each
piece has a close cubic approximation (:attr:`CarRoute.d`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fleetplan.routing.car.segments import (
    NOISE_M,
    FloatArray,
    sample_paths,
    segment_poses,
    wrap_angle,
)

#: Pieces shorter than this (m) are merged into a neighbour driven the same way, where the
#: merged piece is still a single primitive to within :data:`MERGE_TOLERANCE_M`; path words
#: with segments this short cost extra in the search (``joins.SHORT_SEGMENT_COST_M``), so they
#: are rare.
SHORT_PIECE_M = 0.05
MERGE_TOLERANCE_M = 0.002
#: Largest turn of one piece (rad): a cubic approximates such an arc closely.
MAX_PIECE_TURN = 0.5 * math.pi

#: A piece: its segments ``(steer, signed length m)``, all driven one way.
Piece = list[tuple[float, float]]


@dataclass(frozen=True)
class CarRoute:
    """A route of single-primitive pieces between body poses.

    ``poses`` ``(K, 3)``: ``(x m, y m, heading rad)``, ``poses[0]`` the start and ``poses[-1]``
    the goal exactly as given (K = 1, the start alone, when the two coincide to 1e-9); inner
    headings in ``(-pi, pi]`` and always the body's heading, also on reverse pieces.
    ``directions`` ``(K-1,)``: +1 forward, -1 reverse, per piece.
    ``d`` ``(K-1, 2)``: inner control distances ``(d1, d2)`` (m) of each piece's cubic with
    control points ``p0 + d1 t0``, ``p1 - d2 t1``, where ``t`` is the unit travel direction at
    the pose (the heading forward, heading + pi in reverse): ``(4/3) tan(phi/4) R`` for an arc
    of radius R through phi, ``L/3`` for a straight piece of length L. ``length``: total path
    length (m).
    """

    poses: FloatArray
    directions: tuple[int, ...]
    d: FloatArray
    length: float

    @property
    def cusps(self) -> int:
        """Number of changes of driving direction (each at a pose)."""
        return sum(a != b for a, b in zip(self.directions[:-1], self.directions[1:]))

    def reversed(self) -> CarRoute:
        """The same curve driven from its end back to its start.

        A car is time-reversible: every piece is driven the other way (forward becomes reverse)
        with the same body headings. The travel direction at each pose flips, so a piece's
        inner control points stay put when its (d1, d2) swap.
        """
        poses = self.poses[::-1].copy()
        d = self.d[::-1, ::-1].copy()
        poses.flags.writeable = False
        d.flags.writeable = False
        return CarRoute(poses, tuple(-k for k in self.directions[::-1]), d, self.length)


def route_from_segments(
    start: FloatArray, goal: FloatArray, segments: FloatArray, r: float
) -> CarRoute:
    """The route of segments ``(S, 2)`` from ``start`` ``(3,)`` to ``goal`` ``(3,)`` on arcs of
    radius ``r`` (m)."""
    pieces = split_pieces(segments, r)
    if not pieces:
        return CarRoute(start[None].copy(), (), np.zeros((0, 2)), 0.0)
    poses = [start.copy()]
    d = np.empty((len(pieces), 2))
    directions = []
    for i, piece in enumerate(pieces):
        seg = np.array(piece, dtype=float)
        poses.append(segment_poses(poses[-1], seg, r)[-1])
        length = float(np.abs(seg[:, 1]).sum())
        turn = abs(float((seg[:, 0] * seg[:, 1]).sum()) / r)
        # (4/3) tan(phi/4) R for an arc of radius R = L/phi; tends to L/3 for a straight.
        d[i] = length / 3.0 if turn < 1e-9 else (4.0 / 3.0) * math.tan(0.25 * turn) * length / turn
        directions.append(1 if seg[:, 1].sum() > 0 else -1)
    out = np.array(poses)
    out[1:-1, 2] = wrap_angle(out[1:-1, 2])
    out[-1] = goal
    out.flags.writeable = False
    d.flags.writeable = False
    return CarRoute(out, tuple(directions), d, float(np.abs(segments[:, 1]).sum()))


def split_pieces(segments: FloatArray, r: float) -> list[Piece]:
    """Group segments ``(S, 2)`` into pieces: maximal runs, short runs merged, turns split to
    <= 90 deg.

    Each piece is a list of ``(steer, signed length)`` sharing one driving direction. A run
    shorter than :data:`SHORT_PIECE_M` is merged into a neighbour driven the same way (the
    previous one first) only where the merged piece stays within :data:`MERGE_TOLERANCE_M` of
    the one arc or straight its end poses define; so every piece is one primitive to within
    that.
    """
    runs: list[list[float]] = []
    for steer, length in segments:
        if abs(length) <= NOISE_M:
            continue
        if runs and runs[-1][0] == steer and (runs[-1][1] > 0) == (length > 0):
            runs[-1][1] += length
        else:
            runs.append([float(steer), float(length)])
    pieces: list[Piece] = [[(s, ln)] for s, ln in runs]
    i = 0
    while i < len(pieces) and len(pieces) > 1:
        short = sum(abs(ln) for _, ln in pieces[i]) < SHORT_PIECE_M
        if not (short and _merge_into_neighbour(pieces, i, r)):
            i += 1
    # Split pieces that turn by more than 90 degrees into equal turns.
    out: list[Piece] = []
    for piece in pieces:
        turn = sum(abs(s * ln) / r for s, ln in piece)
        m = math.ceil(turn / MAX_PIECE_TURN - 1e-9)
        if m <= 1:
            out.append(piece)
            continue
        out.extend(_split_turn(piece, turn / m, m, r))
    return out


def _merge_into_neighbour(pieces: list[Piece], i: int, r: float) -> bool:
    """Merges the short piece ``pieces[i]`` into the previous or else the next piece, in place,
    where that is driven the same way and the merged piece stays one primitive; whether it
    did."""
    forward = pieces[i][0][1] > 0
    if i > 0 and (pieces[i - 1][0][1] > 0) == forward:
        merged = pieces[i - 1] + pieces[i]
        if _deviation(merged, r) <= MERGE_TOLERANCE_M:
            pieces[i - 1 : i + 1] = [merged]
            return True
    if i + 1 < len(pieces) and (pieces[i + 1][0][1] > 0) == forward:
        merged = pieces[i] + pieces[i + 1]
        if _deviation(merged, r) <= MERGE_TOLERANCE_M:
            pieces[i : i + 2] = [merged]
            return True
    return False


def _deviation(piece: Piece, r: float) -> float:
    """How far (m) the path of ``piece`` strays from the single arc (radius >= r) or straight
    that leaves its start tangentially and ends at its end; inf if that arc is too tight."""
    seg = np.array(piece, dtype=float)
    start = np.zeros(3)
    end = segment_poses(start, seg, r)[-1]
    pts = sample_paths(start, seg[None, :, 0], seg[None, :, 1], r, 0.01)[0]
    tau0 = 0.0 if seg[:, 1].sum() > 0 else math.pi  # travel direction at the start
    delta = float(wrap_angle(end[2]))
    chord = float(np.hypot(end[0], end[1]))
    if abs(delta) < 1e-9:
        u = np.array([math.cos(tau0), math.sin(tau0)])
        return float(np.abs(pts[:, 1] * u[0] - pts[:, 0] * u[1]).max())
    radius = chord / (2.0 * abs(math.sin(0.5 * delta)))
    if radius < r * (1.0 - 1e-9):
        return math.inf
    centre = math.copysign(radius, delta) * np.array([-math.sin(tau0), math.cos(tau0)])
    return float(np.abs(np.hypot(pts[:, 0] - centre[0], pts[:, 1] - centre[1]) - radius).max())


def _split_turn(piece: Piece, turn_each: float, m: int, r: float) -> list[Piece]:
    """Cut ``piece`` into ``m`` parts turning ``turn_each`` rad each (a straight stays in the
    part it starts in)."""
    parts: list[Piece] = [[]]
    need = turn_each
    for steer, length in piece:
        rest = length
        if steer != 0:
            while len(parts) < m and abs(rest) / r > need + 1e-12:
                cut = math.copysign(need * r, rest)
                if abs(cut) > NOISE_M:
                    parts[-1].append((steer, cut))
                rest -= cut
                parts.append([])
                need = turn_each
            need -= abs(rest) / r
        if abs(rest) > NOISE_M:
            parts[-1].append((steer, rest))
    return [p for p in parts if p]
