"""Rectangular vehicle bodies: exact distances, and the continuous-time bound between samples.

A body is the rectangle x in [-rear, front], y in [-width/2, width/2] of the body frame (x
along the body heading, the pose at the origin); a disc vehicle is the zero-size rectangle at
its pose grown by its radius. Corners are counter-clockwise: (front, -w/2), (front, w/2),
(-rear, w/2), (-rear, -w/2). Signed distances are the Euclidean distance when apart and minus
the penetration depth (the least translation that separates them) when they overlap.

Between samples k and k + 1 (step h, headings th0, th1, dth = th1 - th0 wrapped) a body lies
inside the rigid rectangle at the mid heading th0 + dth / 2 translated along the chord of its
pose, grown by a disc of radius (the brief's bound)

    delta = a_bound h^2 / 8 + reach * 2 sin(|dth| / 4)                                  (B1)

(the pose's distance from its chord, and a point at most ``reach`` from the pose turned by at
most |dth| / 2 from the mid heading). Two such rigid shapes translating along their chords are
closest where the relative chord comes closest to their Minkowski difference
(:func:`translating_distance`); obstacles meet the swept hull of the rectangle at the two ends
(:func:`obstacle_clearances`). Pair and obstacle tests run exactly only where bounding boxes of
short blocks of steps come near (a sort-and-sweep broad phase, :func:`pair_clearances`).

Shapes are samples first: poses ``(..., 2)``, corners ``(..., 4, 2)``, a fleet's steps
``(V, S, ...)`` with ``S = K - 1`` steps of ``K`` samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance

__all__ = [
    "BLOCK_STEPS",
    "WORKSPACE_TOLERANCE_M",
    "PairContacts",
    "StepClearance",
    "SweptBodies",
    "body_corners",
    "body_reach",
    "disc_rectangle_distance",
    "motion_bound",
    "obstacle_clearances",
    "pair_clearances",
    "point_rectangle_distance",
    "rectangle_distance",
    "swept_point_distance",
    "translating_distance",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Steps per broad-phase block (each vehicle's block is one bounding box).
BLOCK_STEPS = 16
#: A body may reach this far (m) past the workspace edge (corners exactly on the map edge).
WORKSPACE_TOLERANCE_M = 1e-6
#: Bounding boxes this much (m) beyond reach are still tested exactly (rounding).
SLACK_M = 1e-6
#: Exact tests run in chunks of this many (pair, step) candidates to bound memory.
CHUNK = 65536


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _perp(u: FloatArray) -> FloatArray:
    """``u`` ``(..., 2)`` turned by +90 degrees."""
    return np.stack([-u[..., 1], u[..., 0]], axis=-1)


def _unit(u: FloatArray) -> FloatArray:
    norm = np.hypot(u[..., 0], u[..., 1])[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        return u / norm


def _local_corners(front: float, rear: float, width: float) -> FloatArray:
    """Body-frame corners ``(4, 2)``, counter-clockwise (see the module docstring)."""
    w = 0.5 * width
    return np.array([[front, -w], [front, w], [-rear, w], [-rear, -w]], dtype=float)


def _rotate(local: FloatArray, direction: FloatArray) -> FloatArray:
    """Body-frame points ``local`` ``(..., n, 2)`` turned to unit ``direction`` ``(..., 2)``
    (cos, sin of the heading) -> ``(..., n, 2)``."""
    c = direction[..., None, 0]
    s = direction[..., None, 1]
    x, y = local[..., 0], local[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def body_reach(front: float, rear: float, width: float) -> float:
    """Largest distance (m) from the pose to a point of the body: hypot(max(front, rear), w/2)."""
    return float(np.hypot(max(front, rear), 0.5 * width))


def body_corners(
    positions: FloatArray, headings: FloatArray, front: float, rear: float, width: float
) -> FloatArray:
    """World corners ``(..., 4, 2)`` of bodies at ``positions`` ``(..., 2)`` (m) with
    ``headings`` ``(...,)`` (rad, CCW from x), counter-clockwise."""
    headings = np.asarray(headings, dtype=float)
    direction = np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    local = np.broadcast_to(_local_corners(front, rear, width), (*headings.shape, 4, 2))
    return _rotate(local, direction) + np.asarray(positions, dtype=float)[..., None, :]


def _edge_axes(corners: FloatArray) -> FloatArray:
    """The two edge normals ``(..., 2, 2)`` of rectangles ``corners`` ``(..., 4, 2)``."""
    return np.stack(
        [
            _perp(_unit(corners[..., 1, :] - corners[..., 0, :])),
            _perp(_unit(corners[..., 2, :] - corners[..., 1, :])),
        ],
        axis=-2,
    )


def _project(points: FloatArray, axes: FloatArray) -> FloatArray:
    """Projections ``(..., a, n)`` of ``points`` ``(..., n, 2)`` on ``axes`` ``(..., a, 2)``."""
    return _dot(points[..., None, :, :], axes[..., :, None, :])


def _vertex_edge_distance(a: FloatArray, b: FloatArray) -> FloatArray:
    """Least vertex-to-edge distance ``(...)`` between polygons ``a`` ``(..., n, 2)`` and ``b``
    ``(..., m, 2)`` (vertices in order): their distance when they are disjoint and convex."""
    a_next = np.roll(a, -1, axis=-2)
    b_next = np.roll(b, -1, axis=-2)
    ab = segment_point_distance(b[..., None, :, :], b_next[..., None, :, :], a[..., :, None, :])
    ba = segment_point_distance(a[..., None, :, :], a_next[..., None, :, :], b[..., :, None, :])
    return np.minimum(ab.min(axis=(-2, -1)), ba.min(axis=(-2, -1)))


def rectangle_distance(a: FloatArray, b: FloatArray) -> FloatArray:
    """Signed distance ``(...)`` (m) between rectangles ``a`` and ``b`` ``(..., 4, 2)``.

    Separating axes: two rectangles are disjoint exactly when their projections on one of the
    four edge normals are; then the distance is the least vertex-edge distance, otherwise it is
    minus the least overlap of the projections (the penetration depth: the normals of the
    Minkowski difference of two rectangles are their edge normals).
    """
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    axes = np.concatenate([_edge_axes(a), _edge_axes(b)], axis=-2)  # (..., 4, 2)
    pa, pb = _project(a, axes), _project(b, axes)  # (..., 4, 4)
    overlap = np.minimum(pa.max(-1) - pb.min(-1), pb.max(-1) - pa.min(-1)).min(axis=-1)
    return np.where(overlap > 0.0, -overlap, _vertex_edge_distance(a, b))


def point_rectangle_distance(points: FloatArray, corners: FloatArray) -> FloatArray:
    """Signed distance ``(...)`` (m) from ``points`` ``(..., 2)`` to rectangles ``corners``
    ``(..., 4, 2)`` (counter-clockwise): minus the distance to the boundary inside."""
    p = np.asarray(points, dtype=float)[..., None, :]
    start = np.asarray(corners, dtype=float)
    end = np.roll(start, -1, axis=-2)
    edge = segment_point_distance(start, end, p).min(axis=-1)
    inside = (_cross(end - start, p - start) >= 0.0).all(axis=-1)
    return np.where(inside, -edge, edge)


def disc_rectangle_distance(
    centers: FloatArray, radius: float | FloatArray, corners: FloatArray
) -> FloatArray:
    """Signed distance ``(...)`` (m) between discs of ``radius`` at ``centers`` ``(..., 2)`` and
    rectangles ``corners`` ``(..., 4, 2)``."""
    return point_rectangle_distance(centers, corners) - np.asarray(radius, dtype=float)


def motion_bound(
    a_bound: float | FloatArray, h: FloatArray, dth: FloatArray, reach: float | FloatArray
) -> FloatArray:
    """Eq. (B1): how far (m) a body strays from its rigid mid-heading shape along the chord
    over a step of ``h`` s turning by ``dth`` rad; broadcasting."""
    a_bound, reach = np.asarray(a_bound, dtype=float), np.asarray(reach, dtype=float)
    return a_bound * h * h / 8.0 + reach * 2.0 * np.sin(np.abs(dth) / 4.0)


@dataclass(frozen=True)
class SweptBodies:
    """The bodies of ``V`` vehicles over the ``S`` steps of a common time grid (eq. B1).

    ``positions`` ``(V, K, 2)`` poses at the samples (K = S + 1); ``direction`` ``(V, S, 2)``
    unit vector of each step's mid heading; ``local`` ``(V, 4, 2)`` body-frame corners (zeros:
    a disc vehicle); ``reach`` ``(V,)`` m; ``grow`` ``(V, S)`` m: disc radius plus the bound
    delta. At any time of step s, vehicle v's body lies inside its corners turned to
    ``direction[v, s]`` on the chord of its pose, grown by ``grow[v, s]``.
    """

    positions: FloatArray
    direction: FloatArray
    local: FloatArray
    reach: FloatArray
    grow: FloatArray

    @classmethod
    def of(
        cls,
        positions: FloatArray,
        headings: FloatArray,
        times: FloatArray,
        a_bound: FloatArray,
        footprints: Sequence[tuple[float, float, float] | None],
        radii: FloatArray,
    ) -> SweptBodies:
        """Bodies of tracks ``positions`` ``(V, K, 2)``, ``headings`` ``(V, K)`` (rad) at
        ``times`` ``(K,)`` (s), acceleration bounds ``a_bound`` ``(V,)`` (m/s^2), one
        ``footprint`` (front, rear, width) per vehicle or None for a disc of ``radii[v]``. A
        single sample is one step of length 0 (the bodies at rest)."""
        pos = np.asarray(positions, dtype=float)
        head = np.asarray(headings, dtype=float)
        t = np.asarray(times, dtype=float)
        if pos.shape[1] < 2:  # one sample: one step of length 0 from it to itself
            pos, head, t = pos[:, [0, 0]], head[:, [0, 0]], t[[0, 0]]
        local = np.zeros((pos.shape[0], 4, 2))
        for v, fp in enumerate(footprints):
            if fp is not None:
                local[v] = _local_corners(*fp)
        reach = np.hypot(local[..., 0], local[..., 1]).max(axis=-1)
        dth = np.angle(np.exp(1j * (head[:, 1:] - head[:, :-1])))  # wrapped to (-pi, pi]
        # A disc has no heading to speak of: heading 0, so that a NaN one cannot hide a contact.
        mid = np.where(reach[:, None] > 0.0, head[:, :-1] + 0.5 * dth, 0.0)
        dth = np.where(reach[:, None] > 0.0, dth, 0.0)
        direction = np.stack([np.cos(mid), np.sin(mid)], axis=-1)
        delta = motion_bound(np.asarray(a_bound)[:, None], np.diff(t)[None], dth, reach[:, None])
        # Two identical samples are a stop (waiting, parked at the goal): at rest in between,
        # or a body touching a wall at its start could never pass by a h^2 / 8.
        still = np.all(pos[:, 1:] == pos[:, :-1], axis=-1) & (head[:, 1:] == head[:, :-1])
        delta = np.where(still, 0.0, delta)
        grow = np.asarray(radii, dtype=float)[:, None] + delta
        return cls(pos, direction, local, reach, grow)

    @property
    def steps(self) -> int:
        return self.direction.shape[1]

    def offsets(self, v: IntArray, s: IntArray) -> FloatArray:
        """Corners ``(N, 4, 2)`` of vehicles ``v`` at steps ``s`` (``(N,)`` each) relative to
        their poses, turned to the steps' mid headings."""
        return _rotate(self.local[v], self.direction[v, s])

    def hull_points(self, v: IntArray, s: IntArray) -> FloatArray:
        """The 8 points ``(N, 8, 2)`` whose convex hull is the rigid body swept along step
        ``s``'s chord: the corners at both ends."""
        off = self.offsets(v, s)
        start = self.positions[v, s][:, None]
        end = self.positions[v, s + 1][:, None]
        return np.concatenate([start + off, end + off], axis=1)


def translating_distance(
    q0: FloatArray,
    q1: FloatArray,
    pa: FloatArray,
    pb: FloatArray,
    ua: FloatArray,
    ub: FloatArray,
) -> FloatArray:
    """Least signed distance ``(N,)`` (m) between two rigid rectangles translating linearly.

    Rectangle A is ``pa`` ``(N, 4, 2)`` about its pose a(tau), B is ``pb`` about b(tau), tau in
    [0, 1]; ``q0``, ``q1`` ``(N, 2)`` are a - b at tau = 0 and 1 and ``ua``, ``ub`` ``(N, 2)``
    the unit headings (their edge directions; any unit vector for a zero-size shape). The
    bodies overlap at tau when q(tau) lies in the Minkowski difference M = B - A, so the least
    distance over the step is the distance from the segment q to M. Separating axes (the four
    normals of M and the segment's normal) tell whether the segment meets M; if not, the
    distance is the least vertex-edge distance between the swept A (the hull of A at q0 and
    q1) and B, else minus the greatest penetration depth along the segment
    (:func:`_deepest_along`).
    """
    normals = np.stack([ua, _perp(ua), ub, _perp(ub)], axis=-2)  # (N, 4, 2)
    sa, sb = _project(pa, normals), _project(pb, normals)  # (N, 4, 4)
    hi = sb.max(-1) - sa.min(-1)  # support of M on each normal
    lo = sb.min(-1) - sa.max(-1)
    s0, s1 = _dot(normals, q0[:, None]), _dot(normals, q1[:, None])
    gap = np.maximum(np.minimum(s0, s1) - hi, lo - np.maximum(s0, s1)).max(axis=-1)
    m = _unit(_perp(q1 - q0))  # NaN for a chord of length 0: the four normals decide
    mb, ma = _dot(pb, m[:, None]), _dot(pa, m[:, None])
    c = _dot(m, q0)
    chord_gap = np.maximum(c - (mb.max(-1) - ma.min(-1)), (mb.min(-1) - ma.max(-1)) - c)
    apart = (gap > 0.0) | (chord_gap > 0.0)
    out = np.empty(q0.shape[0])
    if apart.any():
        sweep = np.concatenate([q0[apart, None] + pa[apart], q1[apart, None] + pa[apart]], axis=1)
        out[apart] = _hull_edge_distance(sweep, pb[apart])
    meet = ~apart
    if meet.any():
        out[meet] = -_deepest_along(hi[meet] - s0[meet], s0[meet] - lo[meet], s1[meet] - s0[meet])
    return out


def swept_point_distance(
    points: FloatArray,
    start: FloatArray,
    end: FloatArray,
    offsets: FloatArray,
    direction: FloatArray,
) -> FloatArray:
    """Signed distance ``(N,)`` (m) from ``points`` ``(N, 2)`` to the hull of rectangles
    ``offsets`` ``(N, 4, 2)`` (about their poses, edges along unit ``direction`` ``(N, 2)``) at
    poses ``start`` and ``end`` ``(N, 2)``: :func:`translating_distance` against a still point,
    with only the rectangle's two normals and the chord's for the separating axes, and the 12
    segments holding the hull's boundary for the distance."""
    q0, q1 = start - points, end - points
    normals = np.stack([direction, _perp(direction)], axis=-2)  # (N, 2, 2)
    sa = _project(offsets, normals)  # (N, 2, 4)
    hi, lo = -sa.min(-1), -sa.max(-1)  # support of M = -A
    s0, s1 = _dot(normals, q0[:, None]), _dot(normals, q1[:, None])
    gap = np.maximum(np.minimum(s0, s1) - hi, lo - np.maximum(s0, s1)).max(axis=-1)
    m = _unit(_perp(q1 - q0))
    ma, c = _dot(offsets, m[:, None]), _dot(m, q0)
    chord_gap = np.maximum(c + ma.min(-1), -ma.max(-1) - c)
    apart = (gap > 0.0) | (chord_gap > 0.0)
    first, last = start[:, None] + offsets, end[:, None] + offsets
    starts = np.concatenate([first, last, first], axis=1)  # (N, 12, 2)
    ends = np.concatenate([np.roll(first, -1, axis=1), np.roll(last, -1, axis=1), last], axis=1)
    out = segment_point_distance(starts, ends, points[:, None]).min(axis=-1)
    meet = ~apart
    if meet.any():
        out[meet] = -_deepest_along(hi[meet] - s0[meet], s0[meet] - lo[meet], s1[meet] - s0[meet])
    return out


def _hull_edge_distance(sweep: FloatArray, b: FloatArray) -> FloatArray:
    """Distance ``(N,)`` between the hull of ``sweep`` ``(N, 8, 2)`` (a rectangle's corners at
    two ends of a translation, each in order) and rectangles ``b`` ``(N, 4, 2)``, when they are
    disjoint: the least vertex-edge distance over the 8 points against b's edges and b's
    corners against the 12 segments that hold the hull's boundary (both rectangles' edges and
    the 4 corner paths; all lie inside the hull, so the extra ones never undercut)."""
    b_next = np.roll(b, -1, axis=-2)
    d1 = segment_point_distance(b[:, None], b_next[:, None], sweep[:, :, None]).min(axis=(1, 2))
    first, last = sweep[:, :4], sweep[:, 4:]
    starts = np.concatenate([first, last, first], axis=1)  # (N, 12, 2)
    ends = np.concatenate([np.roll(first, -1, axis=1), np.roll(last, -1, axis=1), last], axis=1)
    d2 = segment_point_distance(starts[:, None], ends[:, None], b[:, :, None]).min(axis=(1, 2))
    return np.minimum(d1, d2)


def _deepest_along(c_pos: FloatArray, c_neg: FloatArray, slope: FloatArray) -> FloatArray:
    """Greatest penetration depth ``(N,)`` of the segment q(tau), tau in [0, 1], into M.

    The depth of a point q of M is min over the outward normals n of h_M(n) - n.q; with the
    normals and their opposites that is the least of the lines c_n - tau s_n in tau
    (``c_pos`` = h_M(n) - n.q0, ``c_neg`` = h_M(-n) + n.q0, ``slope`` = n.(q1 - q0), all
    ``(N, a)`` for ``a`` normals), a concave function: its maximum is at tau = 0, 1 or where two lines cross.
    """
    c = np.concatenate([c_pos, c_neg], axis=-1)  # (N, 8)
    s = np.concatenate([slope, -slope], axis=-1)
    i, j = np.triu_indices(c.shape[-1], k=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cross = (c[:, i] - c[:, j]) / (s[:, i] - s[:, j])  # (N, 28): where two lines cross
    tau = np.concatenate([np.zeros((c.shape[0], 2)), cross], axis=-1)
    tau[:, 1] = 1.0
    tau = np.clip(np.where(np.isfinite(tau), tau, 0.0), 0.0, 1.0)
    depth = (c[:, None, :] - tau[:, :, None] * s[:, None, :]).min(axis=-1)  # (N, 30)
    return np.maximum(depth.max(axis=-1), 0.0)


# -- broad phase --------------------------------------------------------------------------------
def _ranges(begin: IntArray, end: IntArray) -> tuple[IntArray, IntArray]:
    """Row and column indices of the ranges [begin[r], end[r]) ``(n,)`` -> ``(M,)`` each."""
    counts = np.maximum(end - begin, 0)
    rows = np.repeat(np.arange(begin.size), counts)
    cols = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) + begin[rows]
    return rows, cols


def _self_overlaps(lo: FloatArray, hi: FloatArray) -> tuple[IntArray, IntArray]:
    """Pairs (i, j), i != j, of intervals ``lo``, ``hi`` ``(n,)`` that overlap (sort and sweep:
    each interval with those starting inside it)."""
    order = np.argsort(lo, kind="stable")
    first = lo[order]
    end = np.searchsorted(first, hi[order], side="right")
    a, b = _ranges(np.arange(1, lo.size + 1), end)
    return order[a], order[b]


def _cross_overlaps(
    lo_a: FloatArray, hi_a: FloatArray, lo_b: FloatArray, hi_b: FloatArray
) -> tuple[IntArray, IntArray]:
    """Pairs (i of a, j of b) of intervals ``(n,)`` / ``(m,)`` that overlap: those where b
    starts inside a, and those where a starts strictly inside b."""
    ob = np.argsort(lo_b, kind="stable")
    ia, jb = _ranges(
        np.searchsorted(lo_b[ob], lo_a, side="left"), np.searchsorted(lo_b[ob], hi_a, "right")
    )
    oa = np.argsort(lo_a, kind="stable")
    jb2, ia2 = _ranges(
        np.searchsorted(lo_a[oa], lo_b, side="right"), np.searchsorted(lo_a[oa], hi_b, "right")
    )
    return np.concatenate([ia, oa[ia2]]), np.concatenate([ob[jb], jb2])


def _box_gap(lo_a: FloatArray, hi_a: FloatArray, lo_b: FloatArray, hi_b: FloatArray) -> FloatArray:
    """Least distance (m) between boxes ``(..., 2)`` (0 when they overlap)."""
    gap = np.maximum(np.maximum(lo_b - hi_a, lo_a - hi_b), 0.0)
    return np.hypot(gap[..., 0], gap[..., 1])


@dataclass(frozen=True)
class _Blocks:
    """Per vehicle and block of ``width`` steps: the bounding box ``lo``, ``hi`` ``(V, B, 2)``
    of its poses and the most any body point strays from them ``grow`` ``(V, B)`` (m)."""

    lo: FloatArray
    hi: FloatArray
    grow: FloatArray
    width: int

    @classmethod
    def of(cls, bodies: SweptBodies, width: int = BLOCK_STEPS) -> _Blocks:
        pos = bodies.positions
        starts = np.arange(0, bodies.steps, width)
        lo = np.minimum.reduceat(pos, starts, axis=1)
        hi = np.maximum.reduceat(pos, starts, axis=1)
        # reduceat stops before the next start; a block's last sample is the next one's first.
        nxt = np.minimum(starts + width, bodies.steps)
        lo, hi = np.minimum(lo, pos[:, nxt]), np.maximum(hi, pos[:, nxt])
        grow = np.maximum.reduceat(bodies.grow, starts, axis=1) + bodies.reach[:, None]
        return cls(lo, hi, grow, width)

    def steps_of(self, block: IntArray, total: int) -> tuple[IntArray, IntArray]:
        """The steps of blocks ``block`` ``(n,)``: (which block entry, step), ``(M,)`` each."""
        rows, cols = _ranges(np.zeros_like(block), np.full_like(block, self.width))
        step = block[rows] * self.width + cols
        keep = step < total
        return rows[keep], step[keep]


def _near_block_pairs(
    blocks: _Blocks, allowed: NDArray[np.bool_], clearance: float
) -> tuple[IntArray, IntArray, IntArray]:
    """(i, j, block) ``(M,)`` each, i < j ``allowed``, whose grown boxes come within
    ``clearance`` (m): sort and sweep along x over every block at once (each block's boxes
    offset along x by more than the whole span, so that blocks never mix)."""
    nb = blocks.lo.shape[1]
    reach = blocks.grow + 0.5 * clearance + SLACK_M  # (V, B)
    lo_x, hi_x = blocks.lo[..., 0] - reach, blocks.hi[..., 0] + reach
    finite = np.isfinite(lo_x) & np.isfinite(hi_x)  # NaN poses are never near (never flagged)
    base = float(lo_x[finite].min()) if finite.any() else 0.0
    span = (float(hi_x[finite].max()) if finite.any() else 0.0) - base + 1.0
    offset = np.arange(nb)[None, :] * span - base
    a, b = _self_overlaps((lo_x + offset).ravel(), (hi_x + offset).ravel())
    i, blk = np.divmod(a, nb)
    j = b // nb
    lo_i, hi_i = np.minimum(i, j), np.maximum(i, j)
    keep = allowed[lo_i, hi_i] & (lo_i < hi_i)
    lo_i, hi_i, blk = lo_i[keep], hi_i[keep], blk[keep]
    gap = _box_gap(
        blocks.lo[lo_i, blk], blocks.hi[lo_i, blk], blocks.lo[hi_i, blk], blocks.hi[hi_i, blk]
    )
    near = ~(gap >= blocks.grow[lo_i, blk] + blocks.grow[hi_i, blk] + clearance + SLACK_M)
    return lo_i[near], hi_i[near], blk[near]


# -- pairs ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PairContacts:
    """Per pair (``i`` < ``j``, ``(M,)`` each) whose bodies may come closer than required:
    the step ``k`` where the bound is least and the bound ``distance`` (m) there."""

    i: IntArray
    j: IntArray
    k: IntArray
    distance: FloatArray


def pair_clearances(
    bodies: SweptBodies, allowed: NDArray[np.bool_], clearance: float
) -> PairContacts:
    """Every pair of ``bodies`` ``allowed`` ``(V, V)`` (read where i < j) whose bodies come
    closer than ``clearance`` (m) over a step, by the bound (eq. B1 and
    :func:`translating_distance`, minus both vehicles' ``grow``), with its least step.

    Broad phase: block boxes grown by reach and bound (:func:`_near_block_pairs`), then each
    step's pose chords against reach; exact tests where those come within ``clearance``.
    """
    empty = np.zeros(0, dtype=np.intp)
    if bodies.positions.shape[0] < 2:
        return PairContacts(empty, empty, empty, np.zeros(0))
    blocks = _Blocks.of(bodies)
    bi, bj, blk = _near_block_pairs(blocks, allowed, clearance)
    row, s = blocks.steps_of(blk, bodies.steps)
    i, j = bi[row], bj[row]
    q0 = bodies.positions[i, s] - bodies.positions[j, s]
    q1 = bodies.positions[i, s + 1] - bodies.positions[j, s + 1]
    chord = segment_point_distance(q0, q1, np.zeros(2))
    room = bodies.reach[i] + bodies.reach[j] + bodies.grow[i, s] + bodies.grow[j, s]
    near = ~(chord >= room + clearance + SLACK_M)
    i, j, s, q0, q1 = i[near], j[near], s[near], q0[near], q1[near]
    dist = np.empty(i.size)
    for a in range(0, i.size, CHUNK):
        z = slice(a, a + CHUNK)
        exact = translating_distance(
            q0[z],
            q1[z],
            bodies.offsets(i[z], s[z]),
            bodies.offsets(j[z], s[z]),
            bodies.direction[i[z], s[z]],
            bodies.direction[j[z], s[z]],
        )
        dist[z] = exact - bodies.grow[i[z], s[z]] - bodies.grow[j[z], s[z]]
    miss = dist < clearance - 1e-9
    return _least_per_pair(i[miss], j[miss], s[miss], dist[miss])


def _least_per_pair(i: IntArray, j: IntArray, k: IntArray, dist: FloatArray) -> PairContacts:
    """Each pair's least ``dist`` (the earliest step of it), pairs in (i, j) order."""
    if not i.size:
        return PairContacts(i, j, k, dist)
    order = np.lexsort((k, dist, j, i))
    first = order[np.unique(np.stack([i[order], j[order]]), axis=1, return_index=True)[1]]
    return PairContacts(i[first], j[first], k[first], dist[first])


# -- obstacles and the workspace ----------------------------------------------------------------
@dataclass(frozen=True)
class StepClearance:
    """Per vehicle and step ``(V, S)``: the least ``obstacle`` clearance by the bound (m,
    negative: the body may enter it; inf: nothing near) and ``which`` obstacle (the field's
    code: circles, then polygons; -2: nothing near), and the ``workspace`` margin (m, negative:
    the body may leave it)."""

    obstacle: FloatArray
    which: IntArray
    workspace: FloatArray


def obstacle_clearances(
    field: ObstacleField, bodies: SweptBodies, vehicles: IntArray
) -> StepClearance:
    """Clearance of ``vehicles`` ``(n,)`` of ``bodies`` over every step ``(n, S)`` each: the
    swept hull of the mid-heading rectangle (its corners at both chord ends) against the circles
    (:func:`translating_distance` with a still point) and polygons (shapely), minus the bound;
    the workspace against the 8 corners grown by the bound. Exact tests only where a block's
    grown box comes near an obstacle's box."""
    vehicles = np.asarray(vehicles, dtype=np.intp)
    n, steps = vehicles.size, bodies.steps
    best = np.full((n, steps), np.inf)
    which = np.full((n, steps), -2, dtype=np.intp)
    blocks = _Blocks.of(bodies)
    if len(field.radii):
        rows, s, code, value = _circle_steps(field, bodies, blocks, vehicles)
        _keep_least(best, which, rows, s, code, value)
    if field.polygons:
        rows, s, code, value = _polygon_steps(field, bodies, blocks, vehicles)
        _keep_least(best, which, rows, s, code, value)
    margin = np.full((n, steps), np.inf)
    if field.workspace is not None:
        margin = _workspace_margin(field.workspace, bodies, vehicles)
    return StepClearance(best, which, margin)


def _workspace_margin(
    workspace: tuple[float, float, float, float], bodies: SweptBodies, vehicles: IntArray
) -> FloatArray:
    """Least margin ``(n, S)`` (m) of the 8 hull corners of each step inside ``workspace``
    (x0, y0, x1, y1), less the bound: per axis the pose's extreme chord end plus the turned
    rectangle's extreme offset, max(c F, -c B) + |s| W / 2 along x (c, s: cos and sin of the
    mid heading), max(s F, -s B) + |c| W / 2 along y."""
    x0, y0, x1, y1 = workspace
    local = bodies.local[vehicles]
    front, rear, half = local[:, 0, 0, None], -local[:, 2, 0, None], local[:, 1, 1, None]
    c, s = bodies.direction[vehicles, :, 0], bodies.direction[vehicles, :, 1]
    pos = bodies.positions[vehicles]
    low = np.minimum(pos[:, :-1], pos[:, 1:])  # (n, S, 2)
    high = np.maximum(pos[:, :-1], pos[:, 1:])
    along_x = np.abs(s) * half
    along_y = np.abs(c) * half
    edge = np.minimum.reduce(
        [
            low[..., 0] + np.minimum(c * front, -c * rear) - along_x - x0,
            x1 - high[..., 0] - np.maximum(c * front, -c * rear) - along_x,
            low[..., 1] + np.minimum(s * front, -s * rear) - along_y - y0,
            y1 - high[..., 1] - np.maximum(s * front, -s * rear) - along_y,
        ]
    )
    return edge - bodies.grow[vehicles]


def _near_obstacle_steps(
    blocks: _Blocks, vehicles: IntArray, lo: FloatArray, hi: FloatArray, total: int
) -> tuple[IntArray, IntArray, IntArray]:
    """(row of ``vehicles``, step, obstacle) ``(M,)`` each whose block box, grown, comes near an
    obstacle's box ``lo``, ``hi`` ``(C, 2)``."""
    nb = blocks.lo.shape[1]
    grow = blocks.grow[vehicles] + SLACK_M  # (n, B)
    blo, bhi = blocks.lo[vehicles], blocks.hi[vehicles]
    a, c = _cross_overlaps(
        (blo[..., 0] - grow).ravel(), (bhi[..., 0] + grow).ravel(), lo[:, 0], hi[:, 0]
    )
    r, b = np.divmod(a, nb)
    gap = _box_gap(blo[r, b], bhi[r, b], lo[c], hi[c])
    near = ~(gap >= grow[r, b])
    r, b, c = r[near], b[near], c[near]
    entry, step = blocks.steps_of(b, total)
    return r[entry], step, c[entry]


def _circle_steps(
    field: ObstacleField, bodies: SweptBodies, blocks: _Blocks, vehicles: IntArray
) -> tuple[IntArray, IntArray, IntArray, FloatArray]:
    """(row, step, circle, clearance) ``(M,)`` each where a circle comes near: the signed
    distance of its centre from the swept hull (:func:`swept_point_distance`), less its radius
    and the bound."""
    lo = field.centers - field.radii[:, None]
    hi = field.centers + field.radii[:, None]
    r, s, c = _near_obstacle_steps(blocks, vehicles, lo, hi, bodies.steps)
    v = vehicles[r]
    # Each step's pose chord against the centre: farther than reach and bound, no exact test.
    chord = segment_point_distance(
        bodies.positions[v, s], bodies.positions[v, s + 1], field.centers[c]
    )
    near = ~(chord >= bodies.reach[v] + bodies.grow[v, s] + field.radii[c] + SLACK_M)
    r, s, c, v = r[near], s[near], c[near], v[near]
    value = np.empty(r.size)
    for a in range(0, r.size, CHUNK):
        z = slice(a, a + CHUNK)
        vz, sz, cz = v[z], s[z], c[z]
        exact = swept_point_distance(
            field.centers[cz],
            bodies.positions[vz, sz],
            bodies.positions[vz, sz + 1],
            bodies.offsets(vz, sz),
            bodies.direction[vz, sz],
        )
        value[z] = exact - field.radii[cz] - bodies.grow[vz, sz]
    return r, s, c, value


def _polygon_steps(
    field: ObstacleField, bodies: SweptBodies, blocks: _Blocks, vehicles: IntArray
) -> tuple[IntArray, IntArray, IntArray, FloatArray]:
    """(row, step, polygon code, clearance) ``(M,)`` each where a polygon comes near: the
    shapely distance of the swept hull, or where they meet minus how deep the hull's corners
    and the polygon's vertices reach into each other (a lower bound on the depth)."""
    polys = np.array(field.polygons, dtype=object)
    bounds = shapely.bounds(polys).reshape(-1, 4)
    r, s, p = _near_obstacle_steps(blocks, vehicles, bounds[:, :2], bounds[:, 2:], bodies.steps)
    v = vehicles[r]
    value = np.empty(r.size)
    for a in range(0, r.size, CHUNK):
        z = slice(a, a + CHUNK)
        pts = bodies.hull_points(v[z], s[z])
        hulls = shapely.convex_hull(shapely.multipoints(pts))
        dist = shapely.distance(hulls, polys[p[z]])
        meet = dist <= 0.0
        if meet.any():
            dist[meet] = -_overlap_depth(hulls[meet], polys[p[z][meet]], pts[meet])
        value[z] = dist - bodies.grow[v[z], s[z]]
    return r, s, p + len(field.radii), value


def _overlap_depth(
    hulls: NDArray[np.object_], polys: NDArray[np.object_], pts: FloatArray
) -> FloatArray:
    """How deep (m) the hull points ``pts`` ``(N, 8, 2)`` reach into ``polys``, and the polygons'
    vertices into ``hulls`` (``(N,)`` geometries each): the greater, ``(N,)``."""
    n = pts.shape[0]
    flat = pts.reshape(-1, 2)
    owner = np.repeat(polys, 8)
    inside = shapely.contains_xy(owner, flat[:, 0], flat[:, 1])
    reach = np.zeros(flat.shape[0])
    if inside.any():
        into = shapely.boundary(owner[inside])
        reach[inside] = shapely.distance(into, shapely.points(flat[inside]))
    depth = reach.reshape(n, 8).max(axis=-1)
    # Per polygon: its vertices against every hull it meets, (hulls, vertices) at once.
    for poly in {id(q): q for q in polys}.values():
        rows = np.flatnonzero([q is poly for q in polys])
        verts = shapely.get_coordinates(poly.exterior)[:-1]  # (m, 2)
        inner = shapely.contains_xy(hulls[rows, None], verts[None, :, 0], verts[None, :, 1])
        if inner.any():
            r, m = np.nonzero(inner)
            deep = np.zeros(inner.shape)
            ring = shapely.boundary(hulls[rows[r]])
            deep[r, m] = shapely.distance(ring, shapely.points(verts[m]))
            depth[rows] = np.maximum(depth[rows], deep.max(axis=-1))
    return depth


def _keep_least(
    best: FloatArray,
    which: IntArray,
    rows: IntArray,
    steps: IntArray,
    code: IntArray,
    value: FloatArray,
) -> None:
    """Fold candidates (``(M,)`` each) into ``best`` / ``which`` ``(n, S)``: per (row, step)
    the least value and its obstacle (ties: the first code)."""
    if not rows.size:
        return
    flat = rows * best.shape[1] + steps
    order = np.lexsort((code, value, flat))
    _, first = np.unique(flat[order], return_index=True)
    pick = order[first]
    cell = flat[pick]
    better = value[pick] < best.ravel()[cell]
    best.ravel()[cell[better]] = value[pick][better]
    which.ravel()[cell[better]] = code[pick][better]
