"""A bounded-curvature route with reverse gear for one car alone: hybrid A* plus Reeds-Shepp.

The route seeds the swarm's cubic pieces (:mod:`fleetplan.geometry.bezier`): it is a chain of body
poses ``(x, y, heading)`` such that the path between two consecutive poses is one primitive, a
straight segment or a circular arc of at most 90 degrees, driven in one direction. Cusps
(changes between forward and reverse) therefore happen only at poses, and every arc has the
planning radius, so each piece has a close cubic approximation (``CarRoute.d``).

Search (Dolgov et al., "Path planning for autonomous vehicles in unknown semi-structured
environments", IJRR 2010): A* over cells of ``(x, y, heading, direction)``, each cell keeping
one continuous pose. Motion primitives are arcs at exactly the planning radius and straight
segments, forward and (optionally) in reverse; a primitive blocked part of the way is tried
at a third of its length, which lets the car shuffle round in pockets narrower than a step.
The heuristic is the largest of the Euclidean distance, the Reeds-Shepp (or, forward only,
the Dubins) length ignoring obstacles, and a grid distance around the obstacles ignoring the
heading, weighted by :data:`HEURISTIC_WEIGHT` for speed. Every few expansions the current
pose is joined to the goal by the cheapest obstacle-free path word ("analytic expansion"); such
joins are the only way the search ends, so the route ends exactly at the goal pose. Last,
runs of the route are replaced by single words where that is no dearer (:meth:`_Search.shortcut`),
which removes the lattice's zig-zags.

Path words: Reeds & Shepp, "Optimal paths for a car that goes both forwards and backwards",
Pacific J. Math. 145 (1990), Section 8, formulas 8.1-8.11, in the five families CSC, CCC,
CCCC, CCSC and CCSCC with their time-flip, reflection and backward variants (44 words; the
formulas as arranged by OMPL's ``ReedsSheppStateSpace``). Dubins words (LSL, RSR, LSR, RSL,
RLR, LRL): Shkel & Lumelsky, "Classification of the Dubins set", RAS 34 (2001).

Conventions: a *segment* is a row ``(steer, length)`` with ``steer`` +1 (left: the centre of
rotation on the body's left), 0 (straight) or -1 (right) and a signed ``length`` in m,
negative when driven in reverse. Reversing moves the body along ``heading + pi``; its heading
still turns with the motion, so the pose after a segment is the same function of the signed
length either way (the heading changes by ``steer * length / turn_radius``).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from fleetplan import kernels
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance

FloatArray = NDArray[np.float64]

__all__ = [
    "CarRoute",
    "car_route",
    "dubins_length",
    "dubins_path",
    "reeds_shepp_length",
    "reeds_shepp_path",
    "segment_poses",
]

#: Heading bins of the search's cells (5 degrees each).
HEADING_BINS = 72
#: Largest spacing (m) of the collision samples along any primitive.
SAMPLE_SPACING_M = 0.25
#: A primitive blocked on the way is tried at 1/this of its length.
SHORT_FRACTION_DEN = 3
#: Pieces shorter than this (m) are merged into a neighbour driven the same way, where the
#: merged piece is still a single primitive to within :data:`MERGE_TOLERANCE_M`; path words
#: with segments this short cost :data:`SHORT_SEGMENT_COST_M` extra, so they are rare.
SHORT_PIECE_M = 0.05
MERGE_TOLERANCE_M = 0.002
SHORT_SEGMENT_COST_M = 1.0
#: Largest turn of one piece (rad): a cubic approximates such an arc closely.
MAX_PIECE_TURN = 0.5 * math.pi

_TWO_PI = 2.0 * math.pi
# Tolerance of the word formulas' sign conditions (OMPL uses 10 machine epsilons).
_ZERO = 10.0 * np.finfo(float).eps
# Slack of the formulas' existence conditions (a touching circle is a solution, whatever the
# rounding).
_EDGE = 1e-10
# Segments shorter than this (m) are numerical noise of the word formulas, not motions.
_NOISE_M = 1e-7
# Analytic expansion: the cheapest few words are tried for collisions, no more.
_WORDS_TRIED = 4
# A small cost (m) for each change of steering: of equally long routes it prefers the one with
# fewer pieces, which the swarm then has fewer variables for.
_STEER_CHANGE_COST_M = 0.2
#: Weight of the heuristic (weighted A*): far fewer cells are expanded than with weight 1, for
#: routes that cost a few per cent more at most on the benchmarks.
HEURISTIC_WEIGHT = 1.5
#: After the first route is found the search goes on for this many more expansions, or as
#: many as it took to find it if more, for a cheaper one.
EXTRA_EXPANSIONS = 100


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CarRoute:
    """A route of single-primitive pieces between body poses.

    ``poses`` ``(K, 3)``: ``(x m, y m, heading rad)``, ``poses[0]`` the start and ``poses[-1]``
    the goal exactly as given (K = 1, the start alone, when the two coincide to 1e-9); inner
    headings in ``(-pi, pi]`` and always the body's heading, also on reverse pieces. ``directions`` ``(K-1,)``: +1 forward, -1 reverse, per piece.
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


# --------------------------------------------------------------------------------------------
# Segments
# --------------------------------------------------------------------------------------------


def segment_poses(start: ArrayLike, segments: ArrayLike, turn_radius: float) -> FloatArray:
    """Poses at the ends of consecutive segments ``(S, 2)`` from ``start`` ``(3,)``: ``(S+1, 3)``.

    Headings are accumulated, not wrapped.
    """
    pose = np.asarray(start, dtype=float)
    seg = np.asarray(segments, dtype=float).reshape(-1, 2)
    out = np.empty((len(seg) + 1, 3))
    out[0] = pose
    for i, (steer, length) in enumerate(seg):
        out[i + 1] = _advance(out[i], steer, length, turn_radius)
    return out


def _advance(pose: FloatArray, steer: float, length: float, r: float) -> FloatArray:
    """Pose ``(3,)`` after one segment (exact)."""
    dth = steer * length / r
    # Chord of the arc: length * sin(dth/2) / (dth/2), along the mean heading.
    chord = length * np.sinc(dth / _TWO_PI)
    mid = pose[2] + 0.5 * dth
    return np.array(
        [pose[0] + chord * math.cos(mid), pose[1] + chord * math.sin(mid), pose[2] + dth]
    )


def _sample_words(
    pose: FloatArray, steer: FloatArray, lengths: FloatArray, r: float, spacing: float
) -> FloatArray:
    """Points ``(B, M, 2)`` along B paths from ``pose`` ``(3,)``, at most ``spacing`` apart.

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
        chord = s[:, None] * f * np.sinc(dth / _TWO_PI)
        mid = th[:, None] + 0.5 * dth
        px = x[:, None] + chord * np.cos(mid)
        py = y[:, None] + chord * np.sin(mid)
        chunks.append(np.stack([px, py], -1))
        x, y, th = px[:, -1], py[:, -1], th + dth[:, -1]
    return np.concatenate(chunks, axis=1)


def _mod2pi(a: FloatArray) -> FloatArray:
    """Angles to ``[-pi, pi]`` (OMPL's ``mod2pi`` but for ties at exactly odd multiples of pi)."""
    return a - _TWO_PI * np.rint(a / _TWO_PI)


def _wrap(a: FloatArray | float) -> Any:
    """Angles to ``(-pi, pi]``."""
    return math.pi - np.mod(math.pi - np.asarray(a, dtype=float), _TWO_PI)


def _relative(start: FloatArray, goal: FloatArray, r: float) -> tuple[FloatArray, ...]:
    """Goal ``(..., 3)`` in the frame of start ``(..., 3)``, lengths in units of ``r``."""
    dx = goal[..., 0] - start[..., 0]
    dy = goal[..., 1] - start[..., 1]
    c, s = np.cos(start[..., 2]), np.sin(start[..., 2])
    return (c * dx + s * dy) / r, (c * dy - s * dx) / r, goal[..., 2] - start[..., 2]


# --------------------------------------------------------------------------------------------
# Reeds-Shepp words (unit turning radius; start at the origin facing +x; goal (x, y, phi))
# --------------------------------------------------------------------------------------------

_L, _S, _R = 1, 0, -1
# Steering of each formula's base word and whether its backward variants exist, in the order
# :func:`_rs_words` evaluates them (Reeds & Shepp 1990, Section 8).
_RS_BASES = (
    ((_L, _S, _L), False),  # 8.1  L+S+L+          (CSC)
    ((_L, _S, _R), False),  # 8.2  L+S+R+
    ((_L, _R, _L), True),  # 8.3/8.4  L+R-L     (C|C|C, C|CC and, backward, CC|C)
    ((_L, _R, _L, _R), False),  # 8.7  L+R+L-R-  (CCu|CuC)
    ((_L, _R, _L, _R), False),  # 8.8  L+R-L-R+  (C|CuCu|C)
    ((_L, _R, _S, _L), True),  # 8.9  L+R-S-L-   (C|C(pi/2)SC and backward)
    ((_L, _R, _S, _R), True),  # 8.10 L+R-S-R-
    ((_L, _R, _S, _L, _R), False),  # 8.11 L+R-S-L-R+ (C|C(pi/2)SC(pi/2)|C)
)
# Each formula solves for goals in a base position; the other words come from symmetries
# (Section 8 of the paper): time flip, goal (-x, y, -phi), lengths negated; reflection, goal
# (x, -y, -phi), left and right swapped; backward (the path driven from the goal), goal
# (x cos phi + y sin phi, x sin phi - y cos phi, phi), segments in reverse order. Variant rows:
# identity, flip, reflection, both; then the same four backward.
_VARIANT_FLIP = np.array([False, True, False, True] * 2)
_VARIANT_REFLECT = np.array([False, False, True, True] * 2)


def _build_rs_table() -> NDArray[np.int_]:
    rows = []
    for pattern, has_backward in _RS_BASES:
        for v in range(8 if has_backward else 4):
            steer = list(pattern[::-1] if v >= 4 else pattern)
            steer = [-s for s in steer] if _VARIANT_REFLECT[v] else steer
            rows.append(steer + [0] * (5 - len(steer)))
    return np.array(rows, dtype=int)


#: Steering of the 44 Reeds-Shepp words ``(W, 5)``; shorter words padded with zero-length S.
RS_STEER = _build_rs_table()


def _tau_omega(
    u: FloatArray, v: FloatArray, xi: FloatArray, eta: FloatArray, phi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    delta = _mod2pi(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = _mod2pi(np.where(t2 < 0.0, t1 + math.pi, t1))
    return tau, _mod2pi(tau - u + v - phi)


def _rs_words(
    x: FloatArray, y: FloatArray, phi: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Signed segment lengths ``(N, W, 5)`` (unit radius) and validity ``(N, W)`` of every word.

    ``x``, ``y``, ``phi`` ``(N,)``: goals in the start's frame, lengths in turning radii. All
    eight variants of all formulas are evaluated in one pass over ``(8, N)`` arrays.
    """
    n = x.shape[0]
    fast = kernels.compiled()
    if fast is not None:
        lengths = np.zeros((n, len(RS_STEER), 5))
        valid = np.empty((n, len(RS_STEER)), dtype=bool)
        fast.rs_words(
            *(np.ascontiguousarray(a, dtype=float) for a in (x, y, phi)),
            _ZERO,
            _EDGE,
            lengths,
            valid,
        )
        return lengths, valid
    c, s = np.cos(phi), np.sin(phi)
    xb = x * c + y * s
    yb = x * s - y * c
    X = np.stack([x, -x, x, -x, xb, -xb, xb, -xb])  # (8, N)
    Y = np.stack([y, y, -y, -y, yb, yb, -yb, -yb])
    P = np.stack([phi, -phi, -phi, phi] * 2)
    sin_p = np.stack([s, -s, -s, s] * 2)
    cos_p = np.broadcast_to(c, (8, n))
    # The two circle centres the formulas measure from: left of the goal (xa, ya) and right.
    xa, ya = X - sin_p, Y - 1.0 + cos_p
    xp, yp = X + sin_p, Y - 1.0 - cos_p
    ra, ta = np.hypot(xa, ya), np.arctan2(ya, xa)
    rp2 = xp * xp + yp * yp
    rp = np.sqrt(rp2)
    z = _ZERO
    half = np.full((8, n), -0.5 * math.pi)
    words: list[tuple[list[FloatArray], NDArray[np.bool_]]] = []
    with np.errstate(invalid="ignore", divide="ignore"):
        # 8.1
        v = _mod2pi(P - ta)
        words.append(([ta, ra, v], (ta >= -z) & (v >= -z)))
        # 8.2
        u = np.sqrt(np.maximum(rp2 - 4.0, 0.0))
        t = _mod2pi(np.arctan2(yp, xp) + np.arctan2(2.0, u))
        v = _mod2pi(t - P)
        words.append(([t, u, v], (rp2 >= 4.0 - _EDGE) & (t >= -z) & (v >= -z)))
        # 8.3 / 8.4 (with OMPL's correction of the paper's typo)
        u = -2.0 * np.arcsin(np.minimum(0.25 * ra, 1.0))
        t = _mod2pi(ta + 0.5 * u + math.pi)
        v = _mod2pi(P - t + u)
        words.append(([t, u, v], (ra <= 4.0 + _EDGE) & (t >= -z) & (u <= z)))
        # 8.7
        rho = 0.25 * (2.0 + rp)
        u = np.arccos(np.minimum(rho, 1.0))
        t, v = _tau_omega(u, -u, xp, yp, P)
        words.append(([t, u, -u, v], (rho <= 1.0 + _EDGE) & (t >= -z) & (v <= z)))
        # 8.8
        rho = (20.0 - rp2) / 16.0
        u = -np.arccos(np.clip(rho, -1.0, 1.0))
        t, v = _tau_omega(u, u, xp, yp, P)
        ok = (rho >= -_EDGE) & (rho <= 1.0 + _EDGE) & (u >= -0.5 * math.pi)
        words.append(([t, u, u, v], ok & (t >= -z) & (v >= -z)))
        # 8.9
        root = np.sqrt(np.maximum(ra * ra - 4.0, 0.0))
        u = 2.0 - root
        t = _mod2pi(ta + np.arctan2(root, -2.0))
        v = _mod2pi(P - 0.5 * math.pi - t)
        words.append(([t, half, u, v], (ra >= 2.0 - _EDGE) & (t >= -z) & (u <= z) & (v <= z)))
        # 8.10
        t = np.arctan2(xp, -yp)
        u = 2.0 - rp
        v = _mod2pi(t + 0.5 * math.pi - P)
        words.append(([t, half, u, v], (rp >= 2.0 - _EDGE) & (t >= -z) & (u <= z) & (v <= z)))
        # 8.11
        u = 4.0 - np.sqrt(np.maximum(rp2 - 4.0, 0.0))
        t = _mod2pi(np.arctan2((4.0 - u) * xp - 2.0 * yp, -2.0 * xp + (u - 4.0) * yp))
        v = _mod2pi(t - P)
        ok = (rp >= 2.0 - _EDGE) & (u <= z) & (t >= -z) & (v >= -z)
        words.append(([t, half, u, half, v], ok))
    lengths = np.zeros((n, len(RS_STEER), 5))
    valid = np.zeros((n, len(RS_STEER)), dtype=bool)
    sign = np.where(_VARIANT_FLIP, -1.0, 1.0)[:, None, None]
    w = 0
    for (segs, ok), (pattern, has_backward) in zip(words, _RS_BASES):
        rows, k = (8 if has_backward else 4), len(pattern)
        block = np.stack(segs, axis=-1)[:rows] * sign[:rows]  # (rows, N, k)
        if has_backward:
            block[4:] = block[4:, :, ::-1]
        lengths[:, w : w + rows, :k] = block.transpose(1, 0, 2)
        valid[:, w : w + rows] = ok[:rows].T
        w += rows
    valid &= np.all(np.isfinite(lengths), axis=-1)
    return lengths, valid


# --------------------------------------------------------------------------------------------
# Dubins words (forward only)
# --------------------------------------------------------------------------------------------

#: Steering of the six Dubins words ``(6, 3)``: LSL, RSR, LSR, RSL, RLR, LRL.
DUBINS_STEER = np.array(
    [[_L, _S, _L], [_R, _S, _R], [_L, _S, _R], [_R, _S, _L], [_R, _L, _R], [_L, _R, _L]]
)


def _dubins_words(
    x: FloatArray, y: FloatArray, phi: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Segment lengths ``(N, 6, 3)`` (unit radius, all >= 0) and validity ``(N, 6)``."""
    d = np.hypot(x, y)
    th = np.arctan2(y, x)
    a = np.mod(-th, _TWO_PI)
    b = np.mod(phi - th, _TWO_PI)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    out = np.zeros((x.shape[0], 6, 3))
    ok = np.zeros((x.shape[0], 6), dtype=bool)

    def mod(v: FloatArray) -> FloatArray:
        # To [0, 2 pi), but an angle a rounding error short of 2 pi is 0: not a full loop.
        m = np.mod(v, _TWO_PI)
        return np.where(m > _TWO_PI - 1e-9, m - _TWO_PI, m)

    with np.errstate(invalid="ignore"):
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)  # LSL
        tmp = np.arctan2(cb - ca, d + sa - sb)
        out[:, 0] = np.stack([mod(tmp - a), np.sqrt(np.maximum(p2, 0)), mod(b - tmp)], -1)
        ok[:, 0] = p2 >= -_EDGE
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)  # RSR
        tmp = np.arctan2(ca - cb, d - sa + sb)
        out[:, 1] = np.stack([mod(a - tmp), np.sqrt(np.maximum(p2, 0)), mod(tmp - b)], -1)
        ok[:, 1] = p2 >= -_EDGE
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)  # LSR
        p = np.sqrt(np.maximum(p2, 0))
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        out[:, 2] = np.stack([mod(tmp - a), p, mod(tmp - b)], -1)
        ok[:, 2] = p2 >= -_EDGE
        p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)  # RSL
        p = np.sqrt(np.maximum(p2, 0))
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        out[:, 3] = np.stack([mod(a - tmp), p, mod(b - tmp)], -1)
        ok[:, 3] = p2 >= -_EDGE
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0  # RLR
        p = mod(_TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
        t = mod(a - np.arctan2(ca - cb, d - sa + sb) + 0.5 * p)
        out[:, 4] = np.stack([t, p, mod(a - b - t + p)], -1)
        ok[:, 4] = np.abs(c) <= 1.0 + _EDGE
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0  # LRL
        p = mod(_TWO_PI - np.arccos(np.clip(c, -1.0, 1.0)))
        t = mod(-a - np.arctan2(ca - cb, d + sa - sb) + 0.5 * p)
        out[:, 5] = np.stack([t, p, mod(b - a - t + p)], -1)
        ok[:, 5] = np.abs(c) <= 1.0 + _EDGE
    return out, ok


def _words(
    start: FloatArray, goal: FloatArray, r: float, reverse: bool
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.int_]]:
    """All words from start ``(N, 3)`` to goal ``(N, 3)``: lengths ``(N, W, k)`` in m, validity
    ``(N, W)`` and steering ``(W, k)``."""
    x, y, phi = _relative(start, goal, r)
    if reverse:
        lengths, ok = _rs_words(x, y, phi)
        return lengths * r, ok, RS_STEER
    lengths, ok = _dubins_words(x, y, phi)
    return lengths * r, ok, DUBINS_STEER


def _shortest(start: ArrayLike, goal: ArrayLike, r: float, reverse: bool) -> FloatArray:
    s = np.asarray(start, dtype=float).reshape(1, 3)
    g = np.asarray(goal, dtype=float).reshape(1, 3)
    lengths, ok, steer = _words(s, g, r, reverse)
    total = np.where(ok[0], np.abs(lengths[0]).sum(-1), np.inf)
    w = int(np.argmin(total))
    keep = np.abs(lengths[0, w]) > _NOISE_M
    return np.stack([steer[w][keep].astype(float), lengths[0, w][keep]], axis=-1)


def _length(start: ArrayLike, goal: ArrayLike, r: float, reverse: bool) -> FloatArray:
    s, g = np.broadcast_arrays(np.asarray(start, dtype=float), np.asarray(goal, dtype=float))
    shape = s.shape[:-1]
    lengths, ok, _ = _words(s.reshape(-1, 3), g.reshape(-1, 3), r, reverse)
    total = np.where(ok, np.abs(lengths).sum(-1), np.inf).min(-1)
    return total.reshape(shape)


def reeds_shepp_path(start: ArrayLike, goal: ArrayLike, turn_radius: float) -> FloatArray:
    """The shortest Reeds-Shepp path from pose ``start`` ``(3,)`` to ``goal`` ``(3,)``.

    Returns segments ``(S, 2)`` of ``(steer, signed length m)`` (module docstring), S <= 5,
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


# --------------------------------------------------------------------------------------------
# Collisions
# --------------------------------------------------------------------------------------------


class _Collider:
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
        fast = kernels.compiled()
        if fast is not None:
            free = np.empty(points.shape[0] * (points.shape[1] - 1), dtype=bool)
            fast.segments_clear(
                np.ascontiguousarray(points[:, :-1].reshape(-1, 2)),
                np.ascontiguousarray(points[:, 1:].reshape(-1, 2)),
                np.ascontiguousarray(self.centers[near]),
                np.ascontiguousarray(self.reach[near]),
                free,
            )
            return free.reshape(points.shape[0], points.shape[1] - 1)
        dist = segment_point_distance(
            points[:, :-1, None, :], points[:, 1:, None, :], self.centers[near]
        )  # (B, M-1, C near)
        return np.all(dist >= self.reach[near], axis=-1)


# --------------------------------------------------------------------------------------------
# Grid heuristic: distance around the obstacles, heading ignored
# --------------------------------------------------------------------------------------------

_GRID_MAX_CELLS = 200  # per side: keeps the wavefront cheap on large maps


class _GridDistance:
    """Grid distance (m) to the goal around the obstacles for the disc's centre, heading ignored.

    Two 8-connected wavefronts from the goal's cell. The guide blocks every cell whose centre
    is not free; it steers the search well but can close a passage narrower than a cell. The
    bound blocks a cell only when no point in it is free (its centre deeper inside an inflated
    obstacle than half its diagonal), so two cells joined by a free path are joined on it: a
    pose it cannot join to the goal cannot reach it at all. A pose gets the guide's distance
    where that is finite, else the bound's (inf: unreachable).
    """

    def __init__(
        self,
        obstacles: ObstacleField,
        reach: float,
        goal: FloatArray,
        start: FloatArray,
        cell: float,
        pad: float,
    ) -> None:
        # The grid covers start and goal with a margin (a search rarely strays farther), and
        # no more than the workspace; outside it the other bounds guide alone.
        (x0, y0), (x1, y1) = (
            np.minimum(start[:2], goal[:2]) - pad,
            np.maximum(start[:2], goal[:2]) + pad,
        )
        if obstacles.workspace is not None:
            wx0, wy0, wx1, wy1 = obstacles.workspace
            x0, y0, x1, y1 = max(x0, wx0), max(y0, wy0), min(x1, wx1), min(y1, wy1)
        cell = max(cell, (x1 - x0) / _GRID_MAX_CELLS, (y1 - y0) / _GRID_MAX_CELLS)
        nx = max(1, math.ceil((x1 - x0) / cell))
        ny = max(1, math.ceil((y1 - y0) / cell))
        self.origin = (x0, y0)
        self.cell = cell
        self.shape = (nx, ny)
        cx = x0 + (np.arange(nx) + 0.5) * cell
        cy = y0 + (np.arange(ny) + 0.5) * cell
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        # Signed distance (m) of each cell centre to the nearest obstacle, known up to `reach`.
        clear = np.full((nx, ny), np.inf)
        for c, rad in zip(obstacles.centers, obstacles.radii):
            # Only the cells within reach of the circle's bounding box are measured.
            lim = rad + reach
            i0, i1 = np.searchsorted(cx, [c[0] - lim, c[0] + lim])
            j0, j1 = np.searchsorted(cy, [c[1] - lim, c[1] + lim])
            if i1 > i0 and j1 > j0:
                w = (slice(i0, i1), slice(j0, j1))
                clear[w] = np.minimum(clear[w], np.hypot(gx[w] - c[0], gy[w] - c[1]) - rad)
        if obstacles.polygons:
            flat = np.stack([gx.ravel(), gy.ravel()], -1)
            points = shapely.points(flat)
            for poly in obstacles.polygons:
                dist = shapely.distance(poly.exterior, points)
                inside = shapely.contains_xy(poly, flat[:, 0], flat[:, 1])
                clear = np.minimum(clear, np.where(inside, -dist, dist).reshape(nx, ny))
        if obstacles.workspace is not None:
            wx0, wy0, wx1, wy1 = obstacles.workspace
            edge = np.minimum(np.minimum(gx - wx0, wx1 - gx), np.minimum(gy - wy0, wy1 - gy))
            clear = np.minimum(clear, edge)
        gi, gj = self.index(goal[None, :2])
        goal_cell = (int(gi[0]), int(gj[0]))
        self.guide = _wavefront(clear < reach, goal_cell, cell)
        self.bound = _wavefront(clear < reach - 0.5 * math.sqrt(2.0) * cell, goal_cell, cell)

    def index(self, xy: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        i = np.floor((xy[..., 0] - self.origin[0]) / self.cell).astype(np.intp)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.cell).astype(np.intp)
        return i, j

    def __call__(self, xy: FloatArray) -> FloatArray:
        """Grid distance of points ``(N, 2)`` -> ``(N,)``; 0 outside the grid (no information)."""
        i, j = self.index(xy)
        inside = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        out = np.zeros(xy.shape[0])
        guide = self.guide[i[inside], j[inside]]
        out[inside] = np.where(np.isfinite(guide), guide, self.bound[i[inside], j[inside]])
        return out


def _wavefront(blocked: NDArray[np.bool_], goal: tuple[int, int], cell: float) -> FloatArray:
    """8-connected grid distance (m) to ``goal`` through the open cells of ``blocked`` ``(X, Y)``.

    Repeated relaxation over the eight neighbour shifts, in place so that each sweep carries
    distances as far as it can: converges in about as many sweeps as the longest shortest path
    has bends.
    """
    nx, ny = blocked.shape
    add = np.where(blocked, np.inf, 0.0)
    dist = np.full((nx, ny), np.inf)
    if 0 <= goal[0] < nx and 0 <= goal[1] < ny:
        dist[goal] = 0.0
    diag = math.sqrt(2.0) * cell
    hi, lo, every = slice(1, None), slice(None, -1), slice(None)
    # (target rows, source rows, target columns, source columns, step length)
    shifts = [
        (hi, lo, every, every, cell),
        (lo, hi, every, every, cell),
        (every, every, hi, lo, cell),
        (every, every, lo, hi, cell),
        (hi, lo, hi, lo, diag),
        (lo, hi, lo, hi, diag),
        (hi, lo, lo, hi, diag),
        (lo, hi, hi, lo, diag),
    ]
    for _ in range(nx * ny):
        before = dist.copy()
        for ti, si, tj, sj, step in shifts:
            dist[ti, tj] = np.minimum(dist[ti, tj], dist[si, sj] + step + add[ti, tj])
        if np.array_equal(before, dist):
            break
    return dist


# --------------------------------------------------------------------------------------------
# Search
# --------------------------------------------------------------------------------------------


def _word_costs(
    lengths: FloatArray,
    ok: NDArray[np.bool_],
    arrival: ArrayLike,
    rev_pen: float,
    sw_pen: float,
    exit_dir: ArrayLike = 0,
) -> FloatArray:
    """Search cost (m) of words ``lengths`` ``(..., W, k)`` valid where ``ok`` ``(..., W)``.

    The car arrives driving ``arrival`` and leaves driving ``exit_dir`` (``(...)`` or scalars,
    0: at rest); every change of direction on the way costs ``sw_pen``. Invalid words: inf.
    """
    a = np.abs(lengths)
    sign = np.sign(lengths) * (a > _NOISE_M)
    cost = np.where(lengths < 0.0, rev_pen * a, a).sum(-1)
    cost += SHORT_SEGMENT_COST_M * ((a > _NOISE_M) & (a < SHORT_PIECE_M)).sum(-1)
    last = np.broadcast_to(np.asarray(arrival, dtype=float)[..., None], cost.shape)
    switches = np.zeros(cost.shape)
    for j in range(lengths.shape[-1]):
        s = sign[..., j]
        switches += (s != 0) & (last != 0) & (s != last)
        last = np.where(s != 0, s, last)
    ex = np.asarray(exit_dir, dtype=float)[..., None]
    switches += (ex != 0) & (last != 0) & (ex != last)
    return np.where(ok, cost + sw_pen * switches, np.inf)


def _candidate_words(
    x: FloatArray, y: FloatArray, phi: FloatArray, reverse: bool, rs: tuple[FloatArray, Any] | None
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.int_]]:
    """Words worth trying to goals ``(N,)`` in the start frame (unit radius): lengths
    ``(N, W, 5)``, validity ``(N, W)``, steering ``(W, 5)``.

    With reverse gear: the Reeds-Shepp words (``rs``, if already computed) and the Dubins
    words driven all forward or all in reverse; a forward C C C is never a shortest
    Reeds-Shepp word, but without a cusp it can be the cheapest. Forward only: Dubins.
    """
    if not reverse:
        dl, dok = _dubins_words(x, y, phi)
        return np.pad(dl, ((0, 0), (0, 0), (0, 2))), dok, np.pad(DUBINS_STEER, ((0, 0), (0, 2)))
    lengths, ok = rs if rs is not None else _rs_words(x, y, phi)
    n = x.shape[0]
    # All in reverse = the time flip of a forward word: goal (-x, y, -phi), lengths negated.
    dl, dok = _dubins_words(np.r_[x, -x], np.r_[y, y], np.r_[phi, -phi])
    extra = np.zeros((n, 12, 5))
    extra[:, :6, :3], extra[:, 6:, :3] = dl[:n], -dl[n:]
    steer = np.pad(DUBINS_STEER, ((0, 0), (0, 2)))
    return (
        np.concatenate([lengths, extra], axis=1),
        np.concatenate([ok, dok[:n], dok[n:]], axis=1),
        np.concatenate([RS_STEER, steer, steer]),
    )


class _Search:
    """Hybrid A*; :meth:`run` returns the segments ``(S, 2)`` from start to goal, or None."""

    def __init__(
        self,
        start: FloatArray,
        goal: FloatArray,
        r: float,
        collider: _Collider,
        grid: _GridDistance,
        resolution: float,
        reverse: bool,
        max_expansions: int,
        rev_pen: float,
        sw_pen: float,
    ) -> None:
        self.start, self.goal, self.r = start, goal, r
        self.collider, self.grid = collider, grid
        self.res = resolution
        self.reverse = reverse
        self.max_expansions = max_expansions
        self.rev_pen, self.sw_pen = rev_pen, sw_pen
        #: Counters of the last run: expanded cells, and at which expansion a route was first found.
        self.stats: dict[str, int] = {"expansions": 0, "first_route": -1}
        step = 1.5 * resolution
        dirs = (1, -1) if reverse else (1,)
        self.prims = np.array([(k, d * step) for d in dirs for k in (_L, _S, _R)], dtype=float)
        # A primitive blocked part of the way may still be driven for its first third: in a
        # pocket narrower than a full step that is what lets the car turn round by shuffling.
        self.n_short = max(1, math.ceil(step / (SHORT_FRACTION_DEN * SAMPLE_SPACING_M)))
        n = SHORT_FRACTION_DEN * self.n_short
        f = np.arange(n + 1) / n
        k, s = self.prims[:, :1], self.prims[:, 1:]
        dth = k * s * f / r  # (P, n+1)
        chord = s * f * np.sinc(dth / _TWO_PI)
        # Samples of every primitive in the frame of the pose it starts from.
        self.local_x = chord * np.cos(0.5 * dth)
        self.local_y = chord * np.sin(0.5 * dth)
        self.local_th = dth

    def words(self, poses: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Words from poses ``(N, 3)`` to the goal: lengths ``(N, W, k)`` (m), validity ``(N, W)``."""
        x, y, phi = _relative(poses, np.broadcast_to(self.goal, poses.shape), self.r)
        lengths, ok = (_rs_words if self.reverse else _dubins_words)(x, y, phi)
        return lengths * self.r, ok

    def heuristic(
        self, poses: FloatArray, lengths: FloatArray, ok: NDArray[np.bool_]
    ) -> FloatArray:
        """Estimates of the remaining length (m) from poses ``(N, 3)`` with words to the goal
        ``lengths`` ``(N, W, k)``: the largest of Euclid, the shortest word and the grid (the
        first two are lower bounds; the grid's guide can exceed the true length where it closes
        a passage narrower than a cell)."""
        g = self.goal
        euclid = np.hypot(poses[:, 0] - g[0], poses[:, 1] - g[1])
        word = np.where(ok, np.abs(lengths).sum(-1), np.inf).min(-1)
        return np.maximum(np.maximum(euclid, word), self.grid(poses[:, :2]))

    def analytic(
        self, pose: FloatArray, arrival: int, rs: tuple[FloatArray, NDArray[np.bool_]]
    ) -> tuple[float, FloatArray] | None:
        """The cheapest collision-free word from ``pose`` to the goal: (cost, segments ``(S, 2)``).

        ``rs``: the Reeds-Shepp (or Dubins) words from ``pose``, lengths ``(W, k)`` in m and
        validity ``(W,)``, as the heuristic computed them.
        """
        x, y, phi = _relative(pose[None], self.goal[None], self.r)
        cached = (rs[0][None] / self.r, rs[1][None]) if self.reverse else None
        lengths, ok, steer = _candidate_words(x, y, phi, self.reverse, cached)
        lengths, ok = lengths[0] * self.r, ok[0]
        cost = _word_costs(lengths, ok, arrival, self.rev_pen, self.sw_pen)
        order = np.argsort(cost, kind="stable")[:_WORDS_TRIED]
        order = order[np.isfinite(cost[order])]
        if not order.size:
            return None
        pts = _sample_words(pose, steer[order], lengths[order], self.r, SAMPLE_SPACING_M)
        free = self.collider.free(pts)
        if not free.any():
            return None
        w = order[int(np.argmax(free))]  # the cheapest free one: order is sorted by cost
        keep = np.abs(lengths[w]) > _NOISE_M
        return float(cost[w]), np.stack([steer[w][keep].astype(float), lengths[w][keep]], -1)

    def shortcut(self, segments: FloatArray) -> FloatArray:
        """Segments ``(S, 2)`` with runs of them replaced by cheaper collision-free words.

        Greedy from the start: from each kept pose, the farthest later pose that one free word
        reaches at less cost (length, reverse and switch penalties) than the segments between
        them replaces those. This removes the lattice's zig-zags; the end poses are unchanged.
        """
        r = self.r
        poses = segment_poses(self.start, segments, r)
        dirs = np.sign(segments[:, 1])
        base = np.where(dirs < 0, self.rev_pen, 1.0) * np.abs(segments[:, 1])
        cum = np.r_[0.0, np.cumsum(base)]
        switch = np.r_[0.0, dirs[1:] != dirs[:-1]]  # switch[m]: before segment m
        cum_sw = np.cumsum(switch)
        out: list[FloatArray] = []
        i, n_seg, arrival = 0, len(segments), 0.0
        while i < n_seg:
            j = np.arange(i + 2, n_seg + 1)  # candidate end poses
            best = None
            if j.size:
                exit_dir = np.where(j < n_seg, dirs[np.minimum(j, n_seg - 1)], 0.0)
                # Cost of the segments i .. j-1 as driven now, with the switches into and out.
                inner = cum_sw[j - 1] - cum_sw[i]
                into = float(arrival != 0 and arrival != dirs[i])
                out_sw = np.where(j < n_seg, switch[np.minimum(j, n_seg - 1)], 0.0)
                now = cum[j] - cum[i] + self.sw_pen * (inner + into + out_sw)
                x, y, phi = _relative(np.broadcast_to(poses[i], (j.size, 3)), poses[j], r)
                lengths, ok, steer = _candidate_words(x, y, phi, self.reverse, None)
                lengths = lengths * r
                cost = _word_costs(lengths, ok, arrival, self.rev_pen, self.sw_pen, exit_dir)
                w = np.argmin(cost, axis=-1)  # (J,) the cheapest word to each pose
                c = cost[np.arange(j.size), w]
                good = np.flatnonzero(c <= now - 1e-9)
                if good.size:
                    lw = lengths[good, w[good]]
                    pts = _sample_words(poses[i], steer[w[good]], lw, r, SAMPLE_SPACING_M)
                    free = self.collider.free(pts)
                    if free.any():
                        g = good[np.flatnonzero(free)[-1]]  # the farthest pose reached
                        keep = np.abs(lengths[g, w[g]]) > _NOISE_M
                        best = (
                            int(j[g]),
                            np.stack([steer[w[g]][keep], lengths[g, w[g]][keep]], -1),
                        )
            if best is None:
                out.append(segments[i : i + 1])
                arrival = dirs[i]
                i += 1
            else:
                out.append(best[1].astype(float))
                moving = best[1][:, 1]
                arrival = float(np.sign(moving[-1])) if moving.size else arrival
                i = best[0]
        return np.concatenate(out) if out else segments

    def key(self, x: float, y: float, th: float, direction: int) -> tuple[int, int, int, int]:
        """The search cell of a pose reached driving ``direction`` (+1, -1; 0 at the start)."""
        return (
            math.floor(x / self.res),
            math.floor(y / self.res),
            round(th * (HEADING_BINS / _TWO_PI)) % HEADING_BINS,
            direction,
        )

    def run(self) -> FloatArray | None:
        start, goal = self.start, self.goal
        if (
            np.allclose(start[:2], goal[:2], atol=1e-9, rtol=0)
            and abs(_wrap(goal[2] - start[2])) < 1e-9
        ):
            return np.zeros((0, 2))
        prims = self.prims
        lx, ly, lth = self.local_x, self.local_y, self.local_th
        free_chords = self.collider.free_chords
        n_short = self.n_short
        rev_pen, sw_pen = self.rev_pen, self.sw_pen
        # Nodes: pose, cost so far, arriving direction, steering of the last primitive, parent,
        # motion from the parent (segments) and the words from the pose to the goal, kept from
        # the heuristic for the analytic expansion.
        lengths0, ok0 = self.words(start[None])
        h0 = float(self.heuristic(start[None], lengths0, ok0)[0])
        if not np.isfinite(h0):
            return None
        poses: list[FloatArray] = [start]
        cost_g: list[float] = [0.0]
        arrive: list[int] = [0]
        steer_of: list[float] = [np.nan]
        parent: list[int] = [-1]
        motion: list[FloatArray] = [np.zeros((0, 2))]
        words: list[tuple[FloatArray, NDArray[np.bool_]]] = [(lengths0[0], ok0[0])]
        heap: list[tuple[float, int, int]] = [(HEURISTIC_WEIGHT * h0, 0, 0)]
        best_g: dict[tuple[int, int, int, int], float] = {self.key(*start, 0): 0.0}
        closed: set[tuple[int, int, int, int]] = set()
        goal_node, best_total = -1, math.inf
        expansions, counter = 0, 1
        stop_at = self.max_expansions
        while heap:
            f, _, node = heapq.heappop(heap)
            if node == goal_node:
                return self._segments(node, parent, motion)
            if f >= best_total or node > 0 and words[node] is None:
                continue  # cannot improve on the route found, or a superseded route
            pose = poses[node]
            key = self.key(pose[0], pose[1], pose[2], arrive[node])
            if key in closed:
                continue
            closed.add(key)
            expansions += 1
            self.stats["expansions"] = expansions
            if expansions > min(self.max_expansions, stop_at):
                break
            g = cost_g[node]
            # Analytic expansion: at every expansion near the goal, more rarely far away (a word
            # from far off is rarely free, and trying one costs about as much as an expansion).
            h_here = (f - g) / HEURISTIC_WEIGHT
            every = max(2, min(8, int(h_here / (3.0 * self.r))))
            if expansions % every == 0 or expansions == 1:
                found = self.analytic(pose, arrive[node], words[node])
                if found is not None and g + found[0] < best_total:
                    if goal_node < 0:
                        self.stats["first_route"] = expansions
                        # Improving on a first route pays only for so long.
                        stop_at = expansions + max(EXTRA_EXPANSIONS, expansions)
                    best_total = g + found[0]
                    poses.append(goal)
                    cost_g.append(best_total)
                    arrive.append(0)
                    steer_of.append(np.nan)
                    parent.append(node)
                    motion.append(found[1])
                    words.append(None)  # type: ignore[arg-type]  # marks a route's end
                    goal_node = len(poses) - 1
                    heapq.heappush(heap, (best_total, counter, goal_node))
                    counter += 1
            c, s = math.cos(pose[2]), math.sin(pose[2])
            px = pose[0] + c * lx - s * ly
            py = pose[1] + s * lx + c * ly
            chords = free_chords(np.stack([px, py], -1))  # (P, n)
            full = chords.all(axis=-1)
            short = ~full & chords[:, :n_short].all(axis=-1)
            idx = np.flatnonzero(full | short)
            if not idx.size:
                continue
            end = np.where(full[idx], lth.shape[1] - 1, n_short)
            child = np.stack([px[idx, end], py[idx, end], pose[2] + lth[idx, end]], -1)
            lengths, wok = self.words(child)
            h = HEURISTIC_WEIGHT * self.heuristic(child, lengths, wok)
            for j, i in enumerate(idx):
                if not np.isfinite(h[j]):
                    continue
                k, step = prims[i]
                if short[i]:
                    step /= SHORT_FRACTION_DEN
                d = 1 if step > 0 else -1
                g_new = g + (rev_pen * -step if d < 0 else step)
                if arrive[node] != 0 and arrive[node] != d:
                    g_new += sw_pen
                if steer_of[node] != k and not math.isnan(steer_of[node]):
                    g_new += _STEER_CHANGE_COST_M
                ck = self.key(child[j, 0], child[j, 1], child[j, 2], d)
                if ck in closed or g_new >= best_g.get(ck, math.inf):
                    continue
                best_g[ck] = g_new
                poses.append(child[j])
                cost_g.append(g_new)
                arrive.append(d)
                steer_of.append(k)
                parent.append(node)
                motion.append(np.array([[k, step]]))
                words.append((lengths[j], wok[j]))
                heapq.heappush(heap, (g_new + float(h[j]), counter, len(poses) - 1))
                counter += 1
        if goal_node >= 0:
            return self._segments(goal_node, parent, motion)
        return None

    @staticmethod
    def _segments(node: int, parent: list[int], motion: list[FloatArray]) -> FloatArray:
        """Segments ``(S, 2)`` from the start to ``node``."""
        chain = []
        while node >= 0:
            chain.append(motion[node])
            node = parent[node]
        return np.concatenate(chain[::-1])


# --------------------------------------------------------------------------------------------
# Segments -> pieces -> route
# --------------------------------------------------------------------------------------------


def _pieces(segments: FloatArray, r: float) -> list[list[tuple[float, float]]]:
    """Group segments into pieces: maximal runs, short runs merged, turns split to <= 90 deg.

    Each piece is a list of ``(steer, signed length)`` sharing one driving direction. A run
    shorter than :data:`SHORT_PIECE_M` is merged into a neighbour driven the same way (the
    previous one first) only where the merged piece stays within :data:`MERGE_TOLERANCE_M` of
    the one arc or straight its end poses define; so every piece is one primitive to within
    that.
    """
    runs: list[list[float]] = []
    for steer, length in segments:
        if abs(length) <= _NOISE_M:
            continue
        if runs and runs[-1][0] == steer and (runs[-1][1] > 0) == (length > 0):
            runs[-1][1] += length
        else:
            runs.append([float(steer), float(length)])
    pieces: list[list[tuple[float, float]]] = [[(s, ln)] for s, ln in runs]
    i = 0
    while i < len(pieces) and len(pieces) > 1:
        if sum(abs(ln) for _, ln in pieces[i]) >= SHORT_PIECE_M:
            i += 1
            continue
        forward = pieces[i][0][1] > 0
        if i > 0 and (pieces[i - 1][0][1] > 0) == forward:
            merged = pieces[i - 1] + pieces[i]
            if _deviation(merged, r) <= MERGE_TOLERANCE_M:
                pieces[i - 1 : i + 1] = [merged]
                continue
        if i + 1 < len(pieces) and (pieces[i + 1][0][1] > 0) == forward:
            merged = pieces[i] + pieces[i + 1]
            if _deviation(merged, r) <= MERGE_TOLERANCE_M:
                pieces[i : i + 2] = [merged]
                continue
        i += 1
    # Split pieces that turn by more than 90 degrees into equal turns.
    out: list[list[tuple[float, float]]] = []
    for piece in pieces:
        turn = sum(abs(s * ln) / r for s, ln in piece)
        m = math.ceil(turn / MAX_PIECE_TURN - 1e-9)
        if m <= 1:
            out.append(piece)
            continue
        out.extend(_split_turn(piece, turn / m, m, r))
    return out


def _deviation(piece: list[tuple[float, float]], r: float) -> float:
    """How far (m) the path of ``piece`` strays from the single arc (radius >= r) or straight
    that leaves its start tangentially and ends at its end; inf if that arc is too tight."""
    seg = np.array(piece, dtype=float)
    start = np.zeros(3)
    end = segment_poses(start, seg, r)[-1]
    pts = _sample_words(start, seg[None, :, 0], seg[None, :, 1], r, 0.01)[0]
    tau0 = 0.0 if seg[:, 1].sum() > 0 else math.pi  # travel direction at the start
    delta = float(_wrap(end[2]))
    chord = float(np.hypot(end[0], end[1]))
    if abs(delta) < 1e-9:
        u = np.array([math.cos(tau0), math.sin(tau0)])
        return float(np.abs(pts[:, 1] * u[0] - pts[:, 0] * u[1]).max())
    radius = chord / (2.0 * abs(math.sin(0.5 * delta)))
    if radius < r * (1.0 - 1e-9):
        return math.inf
    centre = math.copysign(radius, delta) * np.array([-math.sin(tau0), math.cos(tau0)])
    return float(np.abs(np.hypot(pts[:, 0] - centre[0], pts[:, 1] - centre[1]) - radius).max())


def _split_turn(
    piece: list[tuple[float, float]], turn_each: float, m: int, r: float
) -> list[list[tuple[float, float]]]:
    """Cut ``piece`` into ``m`` parts turning ``turn_each`` rad each (a straight stays in the
    part it starts in)."""
    parts: list[list[tuple[float, float]]] = [[]]
    need = turn_each
    for steer, length in piece:
        rest = length
        if steer != 0:
            while len(parts) < m and abs(rest) / r > need + 1e-12:
                cut = math.copysign(need * r, rest)
                if abs(cut) > _NOISE_M:
                    parts[-1].append((steer, cut))
                rest -= cut
                parts.append([])
                need = turn_each
            need -= abs(rest) / r
        if abs(rest) > _NOISE_M:
            parts[-1].append((steer, rest))
    return [p for p in parts if p]


def _route(start: FloatArray, goal: FloatArray, segments: FloatArray, r: float) -> CarRoute:
    """The route of segments ``(S, 2)`` from ``start`` ``(3,)`` to ``goal`` ``(3,)``."""
    pieces = _pieces(segments, r)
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
    out[1:-1, 2] = _wrap(out[1:-1, 2])
    out[-1] = goal
    out.flags.writeable = False
    d.flags.writeable = False
    return CarRoute(out, tuple(directions), d, float(np.abs(segments[:, 1]).sum()))


# --------------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------------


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
    :class:`_Collider`). ``allow_reverse``: whether reverse gear may be used. ``resolution``
    (m): the search's cell size, default ``turn_radius / 3``; primitives are 1.5 cells long.
    The search cost is the length driven, times ``reverse_penalty`` in reverse, plus
    ``switch_penalty`` (m) per change of direction. ``from_goal`` (with reverse gear only)
    searches from the goal to the start and returns that route reversed
    (:meth:`CarRoute.reversed`): the search finds its way out of a tight pocket by shuffling,
    but rarely into one, so a pocket at the goal is best searched from.

    Every piece between consecutive poses of the result is one arc (at most 90 degrees) or
    straight driven one way; a run shorter than :data:`SHORT_PIECE_M` is merged into a
    neighbour driven the same way where the merged piece stays within
    :data:`MERGE_TOLERANCE_M` of one such primitive. Returns None when the start or goal pose
    is not free or no route was found within ``max_expansions`` expanded cells.
    Deterministic: no randomness is involved.

    Raises ``ValueError`` (``TypeError`` for a wrong type) naming a bad argument.
    """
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

    if from_goal:
        if not allow_reverse:
            raise ValueError(
                "from_goal: needs allow_reverse (a forward-only route is not reversible)"
            )
        back = car_route(
            g,
            s,
            r,
            obstacles,
            vehicle_radius,
            allow_reverse=True,
            clearance=clearance,
            resolution=res,
            max_expansions=max_expansions,
            reverse_penalty=reverse_penalty,
            switch_penalty=switch_penalty,
        )
        return None if back is None else back.reversed()
    sagitta = SAMPLE_SPACING_M**2 / (8.0 * r)
    ends = np.stack([s[:2], g[:2]])[:, None, :]  # (2, 1, 2): each pose alone
    if not _Collider(obstacles, reach, 0.0).free(ends).all():
        return None
    collider = _Collider(obstacles, reach, sagitta)
    # A pose in a pocket (every primitive blocked within a few decimetres) is left by
    # shuffling first; the search then runs between the poses the shuffles reach.
    out_of_start = out_of_goal = np.zeros((0, 2))
    a, b = s, g
    if allow_reverse:
        step = 1.5 * res
        if free_room(s, r, collider, True, ESCAPE_ROOM_M) < min(POCKET_ROOM_M, step):
            out_of_start = shuffle_out(s, r, collider)
            if out_of_start is None:
                return None
            a = segment_poses(s, out_of_start, r)[-1]
        if free_room(g, r, collider, True, ESCAPE_ROOM_M) < min(POCKET_ROOM_M, step):
            out_of_goal = shuffle_out(g, r, collider)
            if out_of_goal is None:
                return None
            b = segment_poses(g, out_of_goal, r)[-1]
    pad = max(4.0 * r + reach, 10.0, 0.5 * float(np.hypot(*(b[:2] - a[:2]))))
    grid = _GridDistance(obstacles, reach, b, a, res, pad=pad)
    search = _Search(
        a, b, r, collider, grid, res, allow_reverse, int(max_expansions), rev_pen, sw_pen
    )
    segments = search.run()
    if segments is None:
        return None
    segments = search.shortcut(segments)
    # Into the goal's pocket: its shuffles driven backwards, last one first.
    into_goal = out_of_goal[::-1] * np.array([1.0, -1.0])
    return _route(s, g, np.concatenate([out_of_start, segments, into_goal]), r)


#: A pose from which no primitive (left, straight, right; forward or reverse) is clear for
#: this far (m), nor for a step of the search, is in a pocket: the route leaves it by
#: :func:`shuffle_out` first, until a primitive is clear for ESCAPE_ROOM_M. (Before, no car of
#: CL-CBS with less than 0.65 m along every arc was planned except by the tight route.)
POCKET_ROOM_M = 0.75
ESCAPE_ROOM_M = 1.5
#: Longest move of a shuffle (m), and most moves tried.
SHUFFLE_MOVE_M = 1.5
SHUFFLE_MOVES = 60
#: Collision samples (m) of the clear-length tests (free_room, the shuffles, whose moves stop
#: one sample short of contact, and routing.free_travel).
CLEAR_SPACING_M = 0.025


def _clear_length(
    pose: FloatArray, steer: FloatArray, length: FloatArray, r: float, collider: _Collider
) -> FloatArray:
    """How far (m) along each primitive ``steer``, signed ``length`` ``(A,)`` from ``pose`` the
    chords stay clear, in steps of at most :data:`CLEAR_SPACING_M`: ``(A,)``."""
    pts = _sample_words(pose, steer[:, None], length[:, None], r, CLEAR_SPACING_M)
    ok = collider.free_chords(pts)  # (A, S)
    first = np.where(ok.all(axis=1), ok.shape[1], np.argmin(ok, axis=1))
    return first * (np.abs(length) / ok.shape[1])


def free_room(pose: FloatArray, r: float, collider: _Collider, reverse: bool, cap: float) -> float:
    """The longest clear start (m, at most ``cap``) of the six primitives from ``pose``
    (left, straight and right arcs of radius ``r``, forward and with ``reverse`` backward)."""
    signs = (1.0, -1.0) if reverse else (1.0,)
    steer = np.tile([1.0, 0.0, -1.0], len(signs))
    length = np.repeat(signs, 3) * cap
    return float(_clear_length(pose, steer, length, r, collider).max())


def shuffle_out(pose: FloatArray, r: float, collider: _Collider) -> FloatArray | None:
    """Segments ``(S, 2)`` that shuffle a car out of a pocket at ``pose``, or None.

    Like a driver turning in a narrow street: forward and reverse arcs in turn, each as long as
    it stays clear (at most :data:`SHUFFLE_MOVE_M`), steered so that every one turns the
    heading the same way (left forward, right in reverse, or the mirror), until a primitive is
    clear for :data:`ESCAPE_ROOM_M`. Of the four ways (turning left or right, forward or
    reverse first), the one that gets out in the fewest moves; deterministic.
    """
    best: FloatArray | None = None
    for turn in (1.0, -1.0):
        for first in (1.0, -1.0):
            cur = np.asarray(pose, dtype=float)
            segs: list[tuple[float, float]] = []
            drive = first
            for _ in range(SHUFFLE_MOVES):
                if best is not None and len(segs) >= len(best):
                    break
                steer = turn * drive  # heading turns by turn x length / r either way
                room = _clear_length(
                    cur, np.array([steer]), np.array([drive * SHUFFLE_MOVE_M]), r, collider
                )[0]
                length = room - CLEAR_SPACING_M
                if length < 2 * CLEAR_SPACING_M:
                    break
                segs.append((steer, drive * length))
                cur = _advance(cur, steer, drive * length, r)
                drive = -drive
                if free_room(cur, r, collider, True, ESCAPE_ROOM_M) >= ESCAPE_ROOM_M:
                    if best is None or len(segs) < len(best):
                        best = np.array(segs)
                    break
    return best
