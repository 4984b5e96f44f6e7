"""Vehicle bodies as the search sees them: a few discs along the body axis.

A rectangle body (a footprint) is covered by ``n`` equal discs centred on its axis
(:meth:`fleetplan.model.vehicle.Footprint.covering`); a disc vehicle is its own disc at the pose.
The search checks discs only, so every body becomes one or more *tracks*: the path of one disc
centre over time. Two vehicles are apart when every pair of their discs is, which is
conservative for rectangles (the discs cover the rectangle); the planner's final check and the
verifier then judge the rectangles themselves, exactly.

Each track has a kind:

* ``disc``: a disc vehicle's body; its centre is the pose, so it carries both rules;
* ``cover``: one covering disc of a rectangle vehicle, offset along the body heading;
* ``pose``: a rectangle vehicle's reference point, present only where ``min_separation`` asks
  for a pose distance.

The required distance between two tracks of different vehicles (:func:`required_matrix`) is
``r_a + r_b + min_clearance`` between two bodies (at least one a rectangle's covering), the pose
separation between two poses where one is a rectangle's, the scenario's separation between two
disc vehicles (which already holds both rules), and nothing (``-inf``) otherwise.

Headings on the search grid: a disc ``o`` m ahead of the pose sits at ``p + o u``, ``u`` the unit
body heading. The search grid's polyline gives ``u`` as the direction of its chords (flipped on
reverse pieces, the body heading being opposite the motion there), interpolated between nodes
like the positions; the true tangent differs from it by at most twice the turn of the interval
(``kappa ds``), and a disc's centre by ``|o|`` times that, which joins the sample's deviation
bound. Between time samples a turning body's disc leaves its chord by at most
``|o| (|dth| + dth^2 / 8)`` more than the pose does (the arc's sagitta plus a timing mismatch of
at most the turn itself), also added to the deviation bound.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.bezier import PathGrid
from fleetplan.motion.profile import GridProfile, sample_grid_track

__all__ = [
    "Body",
    "BodyTrack",
    "body_tracks",
    "cover_nodes",
    "cover_positions",
    "grid_headings",
    "required_matrix",
    "sample_headings",
    "step_turn",
    "turn_deviation",
]

FloatArray = NDArray[np.float64]

DISC = "disc"
COVER = "cover"
POSE = "pose"


@dataclass(frozen=True)
class Body:
    """One vehicle's body in the search: disc ``offsets`` ``(n,)`` (m along the body heading)
    of one ``radius`` (m); ``rectangle`` when they cover a footprint, and its ``reach`` (m, the
    farthest body point from the pose; the disc radius for a disc vehicle)."""

    offsets: tuple[float, ...]
    radius: float
    rectangle: bool
    reach: float

    @classmethod
    def disc(cls, radius: float) -> Body:
        return cls((0.0,), float(radius), False, float(radius))

    @classmethod
    def cover(cls, offsets: Sequence[float], radius: float, reach: float) -> Body:
        return cls(tuple(float(o) for o in offsets), float(radius), True, float(reach))


@dataclass(frozen=True)
class BodyTrack:
    """One disc (or pose) track of vehicle ``owner``: ``kind`` (see the module docstring),
    ``offset`` (m along the body heading) and ``radius`` (m)."""

    owner: int
    kind: str
    offset: float
    radius: float

    @property
    def is_body(self) -> bool:
        return self.kind in (DISC, COVER)

    @property
    def is_pose(self) -> bool:
        return self.kind in (DISC, POSE)


def body_tracks(owner: int, body: Body, pose: bool) -> list[BodyTrack]:
    """The tracks of vehicle ``owner``; ``pose``: a rectangle's pose track is wanted (some
    separation of its poses is required)."""
    if not body.rectangle:
        return [BodyTrack(owner, DISC, 0.0, body.radius)]
    out = [BodyTrack(owner, COVER, o, body.radius) for o in body.offsets]
    if pose:
        out.append(BodyTrack(owner, POSE, 0.0, 0.0))
    return out


def required_matrix(
    rows: Sequence[BodyTrack],
    cols: Sequence[BodyTrack],
    separation: FloatArray,
    clearance: float,
) -> FloatArray:
    """Least allowed centre distance (m) between every pair of tracks ``(A, B)``.

    ``separation`` ``(V_rows, V_cols)`` is the pose matrix indexed by the tracks' owners
    (see :meth:`fleetplan.model.scenario.Scenario.separation`); ``-inf`` where nothing is asked.
    """
    out = np.full((len(rows), len(cols)), -np.inf)
    for a, ta in enumerate(rows):
        for b, tb in enumerate(cols):
            out[a, b] = _required(ta, tb, float(separation[ta.owner, tb.owner]), clearance)
    return out


def _required(a: BodyTrack, b: BodyTrack, sep: float, clearance: float) -> float:
    if a.kind == DISC and b.kind == DISC:
        return sep  # the scenario's separation holds both rules for two discs
    need = -np.inf
    if a.is_body and b.is_body:
        need = a.radius + b.radius + clearance
    if a.is_pose and b.is_pose and sep > 0.0:
        need = max(need, sep)
    return need


def grid_headings(grid: PathGrid, directions: Sequence[int]) -> tuple[FloatArray, FloatArray]:
    """Body heading units at the grid's nodes ``(R, M, 2)`` and each node's angle bound
    ``(R, M)`` (rad) from the true body heading.

    A node takes the direction of the chord that leaves it (the last node that of the chord that
    reaches it), times the driving direction of that chord's piece; chords of zero length take
    their neighbour's. The bound is twice the largest turn ``kappa ds`` of the chords beside it.
    """
    pts = np.asarray(grid.points, dtype=float)
    chord = np.diff(pts, axis=-2)  # (R, M-1, 2)
    length = np.linalg.norm(chord, axis=-1)
    sign = np.asarray(directions, dtype=float)[np.asarray(grid.piece)]  # (M-1,)
    unit = _filled(chord, length) * sign[None, :, None]
    nodes = np.concatenate([unit, unit[:, -1:]], axis=1)  # (R, M, 2)
    kappa = np.asarray(grid.kappa, dtype=float)
    turn = np.maximum(kappa[:, :-1], kappa[:, 1:]) * length  # (R, M-1)
    padded = np.pad(turn, ((0, 0), (1, 1)))
    err = 2.0 * np.maximum(padded[:, :-1], padded[:, 1:])
    return nodes, np.nan_to_num(err, nan=np.pi, posinf=np.pi)


def _filled(chord: FloatArray, length: FloatArray) -> FloatArray:
    """Unit chords ``(R, n, 2)``; a zero chord takes the nearest earlier (else later) one."""
    ok = length > 1e-12
    idx = np.where(ok, np.arange(length.shape[1])[None, :], 0)
    idx = np.maximum.accumulate(idx, axis=1)
    first = np.argmax(ok, axis=1)  # rows whose first chords are zero take the first non-zero
    idx = np.where(ok.cumsum(axis=1) == 0, first[:, None], idx)
    rows = np.arange(length.shape[0])[:, None]
    unit = chord[rows, idx] / np.where(length[rows, idx] > 1e-12, length[rows, idx], 1.0)[..., None]
    # A path of no length at all: the body points along x until the caller knows better.
    return np.where(ok.any(axis=1)[:, None, None], unit, np.array([1.0, 0.0]))


def cover_nodes(
    grid: PathGrid, directions: Sequence[int], offset: float
) -> tuple[FloatArray, FloatArray]:
    """A disc ``offset`` m ahead of the pose at the grid's nodes: centres ``(R, M, 2)`` and per
    interval ``(R, M-1)`` how far the centre's true path may stray from the chord between
    them (the pose's sagitta, the heading bounds at both nodes and the turn, times ``|offset|``)."""
    nodes, err = grid_headings(grid, directions)
    sagitta = np.asarray(grid.sagitta, dtype=float)
    if offset == 0.0:
        return np.asarray(grid.points, dtype=float), sagitta
    centres = np.asarray(grid.points, dtype=float) + offset * nodes
    extra = np.maximum(err[..., :-1], err[..., 1:]) + step_turn(nodes)
    return centres, sagitta + abs(offset) * extra


def sample_headings(
    profile: GridProfile,
    grid: PathGrid,
    directions: Sequence[int],
    times: FloatArray,
    delay: FloatArray,
    scale: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Body heading units ``(R, K, 2)`` at ``times`` ``(K,)`` and their angle bounds ``(R, K)``.

    The node headings and bounds are interpolated along the profile as the positions are (the
    same :func:`~fleetplan.motion.profile.sample_grid_track`); an interpolated bound is at least
    the smaller of its two nodes', each of which covers the interval between them.
    """
    nodes, err = grid_headings(grid, directions)
    unit, _ = sample_grid_track(profile, nodes, None, times, delay, scale)
    unit /= np.maximum(np.linalg.norm(unit, axis=-1, keepdims=True), 1e-12)
    packed = np.stack([err, np.zeros_like(err)], axis=-1)
    bound, _ = sample_grid_track(profile, packed, None, times, delay, scale)
    # Interpolating two units shortens the vector, and its direction lies between them.
    return unit, np.minimum(bound[..., 0], np.pi)


def step_turn(unit: FloatArray) -> FloatArray:
    """Per interval between consecutive units ``(..., K, 2)``: ``|dth| + dth^2 / 8`` ``(..., K-1)``,
    a disc's extra chord deviation per metre of offset (the arc's sagitta plus the timing)."""
    cos = np.clip(np.einsum("...i,...i->...", unit[..., :-1, :], unit[..., 1:, :]), -1.0, 1.0)
    dth = np.arccos(cos)
    return dth + dth * dth / 8.0


def turn_deviation(unit: FloatArray) -> FloatArray:
    """Per sample ``(R, K)``: the larger of its two adjacent intervals' :func:`step_turn`."""
    step = step_turn(unit)
    padded = np.pad(step, [(0, 0)] * (step.ndim - 1) + [(1, 1)])
    return np.maximum(padded[..., :-1], padded[..., 1:])


def cover_positions(
    pos: FloatArray, dev: FloatArray, unit: FloatArray, err: FloatArray, offset: float
) -> tuple[FloatArray, FloatArray]:
    """A disc ``offset`` m ahead of poses ``pos`` ``(..., K, 2)`` along units ``unit``: its
    centres ``(..., K, 2)`` and their deviation bounds ``(..., K)`` (the pose's ``dev``, the
    heading bound ``err`` and the turn between samples, each times ``|offset|``)."""
    if offset == 0.0:
        return pos, dev
    centres = pos + offset * unit
    extra = abs(offset) * (np.minimum(err, np.pi) + turn_deviation(unit))
    return centres, dev + extra
