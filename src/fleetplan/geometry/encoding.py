"""Decision variables of one vehicle and how they become a path and a timing.

Per vehicle, the swarm searches (layout of its slice of the particle vector)::

    [d1_0, d2_0, d1_1, d2_1, ..., (x, y, heading) of via-point 1, ..., delay, scale]

* ``d1_k, d2_k``: the inner control point distances of piece k (paper eqs. 6-7);
* via-points (Section III-B): poses where two pieces join with a common heading (G1);
* ``delay`` >= 0 (s): departure after t = 0; ``scale`` in (0, 1]: the minimum-time profile
  driven uniformly slower (both only when the encoding has ``timing``).

Headings are body headings. A piece driven in reverse (direction -1) has its path tangent
opposite to the body heading, so its Bezier is built from the headings turned by pi.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fleetplan.geometry.bezier import control_points_from_poses

FloatArray = NDArray[np.float64]

#: Inner control distances are searched in [D_MIN_FRACTION, D_MAX_FRACTION] x the piece's chord.
D_MIN_FRACTION = 0.02
D_MAX_FRACTION = 1.5
#: Speed scales are searched down to this (a slower run only helps to give way).
SCALE_MIN = 0.4


@dataclass(frozen=True)
class VehicleEncoding:
    """How one vehicle's slice of a particle maps to its path and timing.

    ``start``, ``goal`` ``(3,)`` body poses; ``via`` ``(n_via, 3)`` the initial via-point poses;
    ``via_half_width`` ``(n_via, 3)`` how far each via-point coordinate may move (m, m, rad);
    ``directions`` one +1/-1 per piece; ``delay_max`` (s) bounds the departure delay when
    ``timing`` is on; ``d_initial`` ``(pieces, 2)`` the first guess of every piece's (d1, d2)
    when the route came with one (a car route's arcs), else a third of each chord.
    """

    start: FloatArray
    goal: FloatArray
    via: FloatArray
    via_half_width: FloatArray
    directions: tuple[int, ...]
    timing: bool = False
    delay_max: float = 0.0
    min_scale: float = 0.0  # m, see chords()
    d_initial: FloatArray | None = None

    @classmethod
    def direct(
        cls,
        start: FloatArray,
        goal: FloatArray,
        *,
        timing: bool = False,
        delay_max: float = 0.0,
        direction: int = 1,
    ) -> VehicleEncoding:
        """One piece straight from start to goal, no via-point."""
        return cls(
            np.asarray(start, dtype=float),
            np.asarray(goal, dtype=float),
            np.zeros((0, 3)),
            np.zeros((0, 3)),
            (direction,),
            timing,
            delay_max,
        )

    @property
    def pieces(self) -> int:
        return len(self.directions)

    @property
    def n_via(self) -> int:
        return int(self.via.shape[0])

    @property
    def dim(self) -> int:
        return 2 * self.pieces + 3 * self.n_via + (2 if self.timing else 0)

    def poses(self, via: FloatArray | None = None) -> FloatArray:
        """Body poses along the chain, ``(..., n_via + 2, 3)``."""
        via = self.via if via is None else via
        batch = via.shape[:-2]
        start = np.broadcast_to(self.start, (*batch, 1, 3))
        goal = np.broadcast_to(self.goal, (*batch, 1, 3))
        return np.concatenate([start, via, goal], axis=-2)

    def chords(self) -> FloatArray:
        """Length scale of each piece for its (d1, d2) bounds, ``(pieces,)``.

        The straight distance between the initial poses; a very short piece (a turn on the
        spot) gets ``min_scale`` instead, so its loop can be as large as the limits need.
        """
        p = self.poses()
        chord = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=-1)
        return np.where(chord < 0.25 * self.min_scale, self.min_scale, np.maximum(chord, 1e-3))

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        chords = np.repeat(self.chords(), 2)
        lower = [D_MIN_FRACTION * chords]
        upper = [D_MAX_FRACTION * chords]
        if self.n_via:
            lower.append((self.via - self.via_half_width).ravel())
            upper.append((self.via + self.via_half_width).ravel())
        if self.timing:
            lower.append(np.array([0.0, SCALE_MIN]))
            upper.append(np.array([max(self.delay_max, 1e-9), 1.0]))
        return np.concatenate(lower), np.concatenate(upper)

    def initial(self) -> FloatArray:
        """A sensible first guess: d = chord / 3 (a near-straight piece), no delay, full speed."""
        if self.d_initial is not None:
            lo, hi = self.bounds()
            k = 2 * self.pieces
            parts = [np.clip(np.asarray(self.d_initial, dtype=float).ravel(), lo[:k], hi[:k])]
        else:
            parts = [np.repeat(self.chords(), 2) / 3.0]
        if self.n_via:
            parts.append(self.via.ravel())
        if self.timing:
            parts.append(np.array([0.0, 1.0]))
        return np.concatenate(parts)

    def with_timing(self, timing: bool, delay_max: float) -> VehicleEncoding:
        return replace(self, timing=timing, delay_max=delay_max)

    def with_scale(self, min_scale: float) -> VehicleEncoding:
        return replace(self, min_scale=min_scale)

    def decode(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``x`` ``(P, dim)`` -> control points ``(P, pieces, 4, 2)``, delay ``(P,)``, scale
        ``(P,)``."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        n = x.shape[0]
        k = 2 * self.pieces
        d = x[:, :k].reshape(n, self.pieces, 2)
        via = x[:, k : k + 3 * self.n_via].reshape(n, self.n_via, 3)
        poses = self.poses(via)  # (P, pieces + 1, 3)
        flip = np.pi * (np.asarray(self.directions) < 0)  # reverse: tangent = heading + pi
        a = poses[:, :-1].copy()
        b = poses[:, 1:].copy()
        a[..., 2] += flip
        b[..., 2] += flip
        cp = control_points_from_poses(a, b, d[..., 0], d[..., 1])
        if self.timing:
            delay = x[:, -2].copy()
            scale = x[:, -1].copy()
        else:
            delay = np.zeros(n)
            scale = np.ones(n)
        return cp, delay, scale

    def encode(
        self, control_points: FloatArray, delay: ArrayLike = 0.0, scale: ArrayLike = 1.0
    ) -> FloatArray:
        """The particles ``(P, dim)`` that :meth:`decode` maps to ``control_points``
        ``(P, pieces, 4, 2)`` (and to ``delay``, ``scale`` ``(P,)`` when ``timing`` is on).

        The chains must be ones :meth:`decode` builds (from this start to this goal, each inner
        control point along its end's tangent): d1 = |X1 - X0| and d2 = |X3 - X2| (eqs. 6-7),
        and a via-point's heading is the tangent X3 - X2 of the piece that ends there (turned
        back by pi in reverse), taken within pi of the initial via-point's heading.
        """
        cp = np.asarray(control_points, dtype=float).reshape(-1, self.pieces, 4, 2)
        n = cp.shape[0]
        d1 = np.linalg.norm(cp[:, :, 1] - cp[:, :, 0], axis=-1)
        d2 = np.linalg.norm(cp[:, :, 3] - cp[:, :, 2], axis=-1)
        parts = [np.stack([d1, d2], axis=-1).reshape(n, 2 * self.pieces)]
        if self.n_via:
            tangent = cp[:, :-1, 3] - cp[:, :-1, 2]  # (P, n_via, 2) into each via-point
            flip = np.pi * (np.asarray(self.directions[:-1]) < 0)
            heading = np.arctan2(tangent[..., 1], tangent[..., 0]) - flip
            ref = self.via[:, 2]
            heading = ref + (np.mod(heading - ref + np.pi, 2.0 * np.pi) - np.pi)
            via = np.concatenate([cp[:, :-1, 3], heading[..., None]], axis=-1)
            parts.append(via.reshape(n, 3 * self.n_via))
        if self.timing:
            parts.append(np.broadcast_to(np.asarray(delay, dtype=float), (n,))[:, None])
            parts.append(np.broadcast_to(np.asarray(scale, dtype=float), (n,))[:, None])
        return np.concatenate(parts, axis=1)
