"""Vehicle bodies between samples: the continuous-time bound for rectangles (issue 16).

A body is a rectangle ``x in [-rear, front]``, ``y in [-width/2, width/2]`` about the pose (x
along the sample's ``heading``), or a disc of ``radius`` about the pose.  Between samples ``k``
and ``k+1`` (step ``h``, headings ``th0``, ``th1``, ``dth = wrap(th1 - th0)``) the heading is
taken to stay between ``th0`` and ``th1`` (:mod:`.headings` bounds ``|dth|``) and ``|a|`` to stay
within ``a_bound = hypot(a_t_max, a_r_max)`` (:mod:`.dynamics`).  Then at every instant of the
step the body lies inside the *rigid* body at the mid heading ``thm = th0 + dth / 2``, translated
along the chord ``p0 -> p1`` of the pose, grown by a disc of radius

    delta = a_bound h^2 / 8 + reach * 2 sin(|dth| / 4)                                   (B1)

(the pose's distance from its chord, :mod:`.approach`; and the farthest a point at most ``reach``
from the pose moves when the body turns by at most ``|dth| / 2`` away from ``thm``).  A disc
vehicle is a point body of ``radius`` whose ``delta`` is the first term alone. A step whose two
samples are identical (position and heading) is a stop, ``delta = 0`` (B1'): the result promises
that a vehicle is at rest while it waits, and leaving and coming back to the very same pose within
one step would take a reversal inside it; without this a body that touches a wall or another body
at its start (allowed by the scenario) could never pass.

* Two bodies (B2): both rigid bodies translate, so their distance over the step is the distance
  from the relative chord ``D(s) = p_j(s) - p_i(s)``, ``s in [0, 1]``, to the Minkowski difference
  ``S_i - S_j`` (the convex hull of the vertex differences), less both radii and both deltas.
* One body and a fixed set (B3): the rigid body swept along its chord is the convex hull of the
  body at ``p0`` and at ``p1``; its distance to the set, less ``delta``.

Only numpy and shapely.  Arrays are samples first: ``K`` samples, ``K-1`` steps, ``4`` vertices
(a disc's four "vertices" all sit at its pose), ``(..., 2)`` planar points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from fleetplan.model.scenario import Scenario
from fleetplan.verification.approach import max_acceleration
from fleetplan.verification.vectors import norm, wrap

__all__ = [
    "BODY_NEAR",
    "Body",
    "PairGaps",
    "StepBodies",
    "body_of",
    "closest_body_gaps",
    "minkowski_hulls",
    "sampled_gaps",
    "segments",
    "swept_hulls",
]

#: m: gaps are measured exactly (B2, B3) up to the required distance plus this; farther ones are
#: only known to exceed it (the broad phase skips them).
BODY_NEAR = 0.5
_BLOCK = 64  # steps per box of the first broad phase
_BUDGET = 1_000_000  # elements per numpy chunk of the broad phase
_NARROW_CHUNK = 100_000  # steps per shapely chunk of the narrow phase
_PER_ROUND = 32  # steps per pair measured in one round of the narrow phase
# m: a step whose lower bound comes within this of the pair's least gap found so far is not
# measured; the least gap reported is then exact to this (far below any tolerance).
_PRUNE_M = 1e-10


@dataclass(frozen=True)
class Body:
    """One vehicle's body: ``corners`` ``(4, 2)`` in the body frame (counter-clockwise; all zero
    for a disc), the disc ``radius`` (m, 0 for a rectangle) and ``a_bound`` (m/s^2) of (B1)."""

    corners: np.ndarray
    radius: float
    a_bound: float

    @property
    def is_rectangle(self) -> bool:
        return bool(np.any(self.corners != 0.0))

    @property
    def reach(self) -> float:
        """Farthest distance (m) of a body point from the pose."""
        return float(np.max(norm(self.corners))) + self.radius

    @property
    def centre(self) -> np.ndarray:
        """The rectangle's centre in the body frame ``(2,)`` (a disc's: the pose)."""
        return self.corners.mean(axis=0)

    @property
    def half(self) -> np.ndarray:
        """Half the length and half the width ``(2,)`` (m; zero for a disc)."""
        c = self.corners
        return 0.5 * np.array([norm(c[0] - c[3]), norm(c[1] - c[0])])

    @property
    def rho(self) -> float:
        """Radius (m) of the disc about the body's centre that holds the body."""
        return float(np.max(norm(self.corners - self.centre))) + self.radius

    def centres(self, p: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """The body's centre at poses ``p`` ``(m, 2)``, ``heading`` ``(m,)``: ``(m, 2)``."""
        return p + _rotated(self.centre[None, :], heading)[:, 0, :]


def body_of(sc: Scenario, i: int) -> Body:
    """The body of ``sc.vehicles[i]``, built from the footprint's three lengths."""
    fp = sc.vehicle_footprint(i)
    a_bound = max_acceleration(sc.vehicle_limits(i))
    if fp is None:
        return Body(np.zeros((4, 2)), float(sc.vehicles[i].radius), a_bound)
    front, rear, half = float(fp.front), float(fp.rear), float(fp.width) / 2.0
    corners = np.array([[front, -half], [front, half], [-rear, half], [-rear, -half]])
    return Body(corners, 0.0, a_bound)


def _rotated(corners: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """``corners`` ``(n, 2)`` turned by every ``heading`` ``(m,)``: ``(m, n, 2)``."""
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    u, v = corners[:, 0][None, :], corners[:, 1][None, :]
    return np.stack([c * u - s * v, s * u + c * v], axis=-1)


@dataclass(frozen=True)
class StepBodies:
    """One vehicle over its ``K-1`` steps under (B1): the rigid mid-heading body ``p + offsets``
    for ``p`` on the chord ``p0 -> p1``, grown by ``radius + delta``."""

    body: Body
    p0: np.ndarray  # (K-1, 2) pose at the step's start, m
    p1: np.ndarray  # (K-1, 2) pose at its end, m
    heading: np.ndarray  # (K-1,) mid heading, rad
    offsets: np.ndarray  # (K-1, 4, 2) vertices about the pose at the mid heading, m
    delta: np.ndarray  # (K-1,) growth (B1), m

    @property
    def radius(self) -> float:
        """The disc radius (m; 0 for a rectangle)."""
        return self.body.radius

    @classmethod
    def of(cls, body: Body, t: np.ndarray, p: np.ndarray, heading: np.ndarray) -> StepBodies:
        """From the samples ``t`` ``(K,)``, ``p`` ``(K, 2)``, ``heading`` ``(K,)``."""
        h = np.diff(t)
        dth = np.asarray(wrap(np.diff(heading)), dtype=float)
        delta = body.a_bound * h**2 / 8.0  # (B1), first term
        if body.is_rectangle:
            delta = delta + body.reach * 2.0 * np.sin(np.abs(dth) / 4.0)
        still = np.all(p[1:] == p[:-1], axis=-1) & (heading[1:] == heading[:-1])
        delta = np.where(still, 0.0, delta)  # (B1'): a stop
        mid = heading[:-1] + dth / 2.0
        return cls(body, p[:-1], p[1:], mid, _rotated(body.corners, mid), delta)


def segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Geometries ``(m,)`` of the segments ``a -> b`` ``(m, 2)`` each; a point where they meet
    (GEOS trees do not index a zero-length line)."""
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    same = np.all(a == b, axis=1)
    if np.any(same):
        lines[same] = shapely.points(a[same])
    return lines


def minkowski_hulls(off_i: np.ndarray, off_j: np.ndarray) -> np.ndarray:
    """Polygons ``(m,)``: ``S_i - S_j``, the hull of the 16 differences of the vertices
    ``off_i``, ``off_j`` ``(m, 4, 2)`` (B2)."""
    diff = (off_i[:, :, None, :] - off_j[:, None, :, :]).reshape(-1, 16, 2)
    return shapely.convex_hull(shapely.linestrings(diff))


def swept_hulls(p0: np.ndarray, p1: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Polygons ``(m,)``: the rigid body of vertices ``offsets`` ``(m, 4, 2)`` swept along the
    chords ``p0 -> p1`` ``(m, 2)`` (B3), the hull of its 8 vertices at both ends."""
    pts = np.concatenate([p0[:, None, :] + offsets, p1[:, None, :] + offsets], axis=1)
    return shapely.convex_hull(shapely.linestrings(pts))


def sampled_gaps(
    bodies: tuple[Body, Body], p: tuple[np.ndarray, np.ndarray], heading: tuple[np.ndarray, ...]
) -> np.ndarray:
    """Signed distance (m) of two bodies at sample poses ``p`` ``(m, 2)`` and ``heading``
    ``(m,)`` of each: the gap when apart, minus the penetration depth when they overlap."""
    hulls = minkowski_hulls(
        _rotated(bodies[0].corners, heading[0]), _rotated(bodies[1].corners, heading[1])
    )
    points = shapely.points(p[1] - p[0])
    apart = shapely.distance(points, hulls)
    # Inside a convex set the depth is the distance to its boundary.
    depth = shapely.distance(points, shapely.boundary(hulls))
    return np.where(apart > 0.0, apart, -depth) - bodies[0].radius - bodies[1].radius


@dataclass(frozen=True)
class PairGaps:
    """Per pair ``(P,)``: the least body gap over every step (B2), the step and the fraction
    ``s`` of it where it occurs.  A pair that never comes within ``threshold`` has gap
    ``threshold`` (a lower bound), step ``-1``."""

    gap: np.ndarray  # (P,) m
    step: np.ndarray  # (P,) int
    s: np.ndarray  # (P,) in [0, 1]
    threshold: float  # m


def closest_body_gaps(
    steps: list[StepBodies], ii: np.ndarray, jj: np.ndarray, threshold: float
) -> PairGaps:
    """The least gap of bodies ``steps[ii[q]]``, ``steps[jj[q]]`` over every step, for every pair
    ``q``; exact (B2) below ``threshold`` (m).

    A broad phase in numpy (:class:`_Broad`) keeps the steps that may come within ``threshold``,
    with a lower bound on each one's gap.  Shapely then measures them by rounds, for every pair
    the :data:`_PER_ROUND` of lowest bound first; after each round a step whose bound is not
    below the pair's least gap so far (less :data:`_PRUNE_M`) cannot lower it and is dropped.
    """
    gap = np.full(ii.size, float(threshold))
    step = np.full(ii.size, -1, dtype=int)
    if ii.size == 0:
        return PairGaps(gap, step, np.zeros(0), float(threshold))
    q, k, lower = _Broad.of(steps).near_steps(ii, jj, threshold)
    order = np.lexsort((lower, q))  # by pair, then bound
    q, k, lower = q[order], k[order], lower[order]
    stacked = _Stacked.of(steps)
    while q.size:
        first = np.r_[True, q[1:] != q[:-1]]
        rank = np.arange(q.size) - np.maximum.accumulate(np.where(first, np.arange(q.size), 0))
        now = rank < _PER_ROUND
        for lo in range(0, int(np.sum(now)), _NARROW_CHUNK):
            qc = q[now][lo : lo + _NARROW_CHUNK]
            kc = k[now][lo : lo + _NARROW_CHUNK]
            _keep_least(gap, step, qc, kc, stacked.gaps(ii[qc], jj[qc], kc))
        q, k, lower = q[~now], k[~now], lower[~now]
        alive = lower < gap[q] - _PRUNE_M
        q, k, lower = q[alive], k[alive], lower[alive]
    s = np.zeros(ii.size)
    hit = np.flatnonzero(step >= 0)
    if hit.size:
        s[hit] = stacked.fraction(ii[hit], jj[hit], step[hit])
    return PairGaps(gap, step, s, float(threshold))


def _keep_least(
    gap: np.ndarray, step: np.ndarray, q: np.ndarray, k: np.ndarray, g: np.ndarray
) -> None:
    """Lower ``gap`` ``(P,)`` (and set ``step``) where pair ``q`` at step ``k`` has gap ``g``
    below it; ``q``, ``k``, ``g`` ``(m,)``."""
    order = np.lexsort((g, q))  # by pair, then gap: the first of each pair is its least
    first = order[np.r_[True, q[order][1:] != q[order][:-1]]]
    better = first[g[first] < gap[q[first]]]
    gap[q[better]] = g[better]
    step[q[better]] = k[better]


@dataclass(frozen=True)
class _Stacked:
    """Every vehicle's :class:`StepBodies` stacked: vehicle axis first."""

    p0: np.ndarray  # (n, K-1, 2)
    p1: np.ndarray  # (n, K-1, 2)
    offsets: np.ndarray  # (n, K-1, 4, 2)
    grow: np.ndarray  # (n, K-1) radius + delta

    @classmethod
    def of(cls, steps: list[StepBodies]) -> _Stacked:
        return cls(
            np.stack([s.p0 for s in steps]),
            np.stack([s.p1 for s in steps]),
            np.stack([s.offsets for s in steps]),
            np.stack([s.radius + s.delta for s in steps]),
        )

    def _shapes(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, ...]:
        hulls = minkowski_hulls(self.offsets[i, k], self.offsets[j, k])
        return segments(self.p0[j, k] - self.p0[i, k], self.p1[j, k] - self.p1[i, k]), hulls

    def gaps(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Gap lower bound (B2) of vehicles ``i``, ``j`` over steps ``k``, all ``(m,)``."""
        chords, hulls = self._shapes(i, j, k)
        return shapely.distance(chords, hulls) - self.grow[i, k] - self.grow[j, k]

    def fraction(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Where along the steps ``k`` ``(m,)`` the relative chord is nearest (one of the points
        where it meets the hull when it does), as a fraction in [0, 1]."""
        chords, hulls = self._shapes(i, j, k)
        near = shapely.get_coordinates(shapely.shortest_line(chords, hulls)).reshape(-1, 2, 2)
        d0 = self.p0[j, k] - self.p0[i, k]
        e = self.p1[j, k] - self.p1[i, k] - d0
        ee = np.einsum("mj,mj->m", e, e)
        along = np.einsum("mj,mj->m", near[:, 0] - d0, e)
        return np.clip(np.divide(along, ee, out=np.zeros_like(ee), where=ee > 0), 0.0, 1.0)


@dataclass(frozen=True)
class _Broad:
    """The broad phase: every rigid body (B1) as its centre moving along a chord, its body axes
    and half sizes, and its growth; vehicle axis first.

    Lower bounds on a pair's gap over a step, cheapest first: boxes over blocks of
    :data:`_BLOCK` steps; then, per step, the larger of the discs of radius ``rho`` about the
    centres (the closest approach of two linear motions) and the separating axes (the four body
    axes: along each, the gap of the two projections is linear in time, so its least over the
    step is at an end, or 0 where it changes sign).
    """

    c0: np.ndarray  # (n, K-1, 2) centre at the step's start, m
    c1: np.ndarray  # (n, K-1, 2) centre at its end, m
    axes: np.ndarray  # (n, K-1, 2, 2) unit body x and y at the mid heading
    half: np.ndarray  # (n, 2) half length and half width, m
    rho: np.ndarray  # (n,) radius of the disc about the centre holding the rigid body, m
    grow: np.ndarray  # (n, K-1) radius + delta, m

    @classmethod
    def of(cls, steps: list[StepBodies]) -> _Broad:
        heading = np.stack([s.heading for s in steps])  # (n, K-1)
        c, s = np.cos(heading), np.sin(heading)
        axes = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], axis=-2)
        centre = np.stack([st.body.centre for st in steps])  # (n, 2) body frame
        shift = np.einsum("na,nkaj->nkj", centre, axes)  # (n, K-1, 2)
        return cls(
            np.stack([st.p0 for st in steps]) + shift,
            np.stack([st.p1 for st in steps]) + shift,
            axes,
            np.stack([st.body.half for st in steps]),
            np.array([st.body.rho - st.body.radius for st in steps]),
            np.stack([st.radius + st.delta for st in steps]),
        )

    def near_steps(
        self, ii: np.ndarray, jj: np.ndarray, threshold: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pair q, step k, lower bound m)`` of every step whose lower bound on the gap is
        below ``threshold``; three ``(m,)`` arrays."""
        qb, kb = self._near_blocks(ii, jj, threshold)
        n_steps = self.grow.shape[1]
        out_q, out_k = [np.zeros(0, dtype=int)], [np.zeros(0, dtype=int)]
        out_lower = [np.zeros(0)]
        per = max(1, _BUDGET // _BLOCK)
        for lo in range(0, qb.size, per):
            q = np.repeat(qb[lo : lo + per], _BLOCK)
            k = (kb[lo : lo + per, None] * _BLOCK + np.arange(_BLOCK)[None, :]).ravel()
            keep = k < n_steps
            q, k = q[keep], k[keep]
            lower = self._lower(ii[q], jj[q], k)
            near = lower < threshold
            out_q.append(q[near])
            out_k.append(k[near])
            out_lower.append(lower[near])
        return np.concatenate(out_q), np.concatenate(out_k), np.concatenate(out_lower)

    def _lower(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Lower bound ``(m,)`` on the gap of the grown bodies ``i``, ``j`` over steps ``k``."""
        d0 = self.c0[j, k] - self.c0[i, k]
        d1 = self.c1[j, k] - self.c1[i, k]
        e = d1 - d0
        ee = np.einsum("mj,mj->m", e, e)
        s = np.clip(
            np.divide(-np.einsum("mj,mj->m", d0, e), ee, out=np.zeros_like(ee), where=ee > 0),
            0.0,
            1.0,
        )
        lower = norm(d0 + e * s[:, None]) - self.rho[i] - self.rho[j]
        ai, aj = self.axes[i, k], self.axes[j, k]  # (m, 2, 2)
        hi, hj = self.half[i], self.half[j]  # (m, 2)
        for n in (ai[:, 0], ai[:, 1], aj[:, 0], aj[:, 1]):
            a, b = np.einsum("mj,mj->m", n, d0), np.einsum("mj,mj->m", n, d1)
            apart = np.where(a * b > 0.0, np.minimum(np.abs(a), np.abs(b)), 0.0)
            lower = np.maximum(lower, apart - _extent(n, ai, hi) - _extent(n, aj, hj))
        return lower - self.grow[i, k] - self.grow[j, k]

    def _near_blocks(
        self, ii: np.ndarray, jj: np.ndarray, threshold: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(pair q, block b)`` whose bounding boxes (of the grown bodies over the block's
        steps) come within ``threshold``; block ``b`` holds steps ``b * _BLOCK`` onwards."""
        boxes = _block_boxes(self.c0, self.c1, self.rho[:, None] + self.grow)  # (n, nb, 4)
        per = max(1, _BUDGET // boxes.shape[1])
        out_q, out_b = [], []
        for lo in range(0, ii.size, per):
            bi, bj = boxes[ii[lo : lo + per]], boxes[jj[lo : lo + per]]  # (c, nb, 4)
            gx = np.maximum(np.maximum(bj[..., 0] - bi[..., 2], bi[..., 0] - bj[..., 2]), 0.0)
            gy = np.maximum(np.maximum(bj[..., 1] - bi[..., 3], bi[..., 1] - bj[..., 3]), 0.0)
            q, b = np.nonzero(np.hypot(gx, gy) < threshold)
            out_q.append(q + lo)
            out_b.append(b)
        return np.concatenate(out_q), np.concatenate(out_b)


def _extent(n: np.ndarray, axes: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Half the width ``(m,)`` of rectangles (unit ``axes`` ``(m, 2, 2)``, ``half`` ``(m, 2)``)
    projected on unit directions ``n`` ``(m, 2)``."""
    return np.sum(half * np.abs(np.einsum("mj,maj->ma", n, axes)), axis=1)


def _block_boxes(c0: np.ndarray, c1: np.ndarray, grow: np.ndarray) -> np.ndarray:
    """``(n, nb, 4)`` boxes ``(xmin, ymin, xmax, ymax)`` holding the discs of radius ``grow``
    ``(n, K-1)`` about the chords ``c0 -> c1`` ``(n, K-1, 2)`` of each block of steps."""
    n_steps = grow.shape[1]
    n_blocks = -(-n_steps // _BLOCK)
    pad = ((0, 0), (0, n_blocks * _BLOCK - n_steps), (0, 0))
    shape = (grow.shape[0], n_blocks, _BLOCK, 2)
    lo = np.pad(np.minimum(c0, c1) - grow[..., None], pad, mode="edge").reshape(shape)
    hi = np.pad(np.maximum(c0, c1) + grow[..., None], pad, mode="edge").reshape(shape)
    return np.concatenate([lo.min(axis=2), hi.max(axis=2)], axis=-1)
