"""The reported path: well-formed cubic Bezier pieces, every sample on them, pieces joined with
position and tangent continuity (G1, antiparallel at gear changes), from the start pose to the
goal pose.  The pieces are measured through a dense polyline of known sagitta, not evaluated by
the planner's geometry."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from fleetplan.model.scenario import Vehicle
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import (
    PATH_JOIN_TOL,
    PATH_TOL,
    SAGITTA_TOL,
    TANGENT_TOL,
    Tol,
)
from fleetplan.verification.tracks import Track
from fleetplan.verification.vectors import angle_between, norm, wrap
from fleetplan.verification.verdicts import upper, verdict

__all__ = ["bezier_end_tangents", "bezier_polyline", "path_checks"]


def path_checks(track: Track, vehicle: Vehicle, tol: Tol) -> tuple[list[Check], float]:
    """Samples on the Bezier path; pieces joined G1; path from start to goal pose.

    Returns the checks and the largest distance from a sample to the path (m; NaN when the
    pieces are malformed).
    """
    seg = np.asarray(track.traj.segments, dtype=float)  # (n, 4, 2)
    directions = np.asarray(track.traj.directions or [1] * len(seg), dtype=float)  # (n,)
    segments_check = _segments_check(track.id, seg, directions)
    if not segments_check.ok:
        return [segments_check], math.nan
    on_path, dist = _on_path_check(track, seg)
    t_start, t_end = bezier_end_tangents(seg)  # (n, 2) each
    out = [segments_check, on_path, *_join_checks(track.id, seg, directions, t_start, t_end)]
    out += _end_checks(track, vehicle, seg, directions, t_start, t_end, tol)
    return out, float(np.max(dist))


def _segments_check(vid: str, seg: np.ndarray, directions: np.ndarray) -> Check:
    """Pieces of shape ``(n >= 1, 4, 2)``, finite, with one direction +1 / -1 each."""
    problems = []
    if seg.ndim != 3 or seg.shape[1:] != (4, 2) or seg.shape[0] == 0:
        problems.append(f"segments must have shape (n_pieces >= 1, 4, 2), got {seg.shape}")
    elif not np.all(np.isfinite(seg)):
        problems.append("segments contain non-finite control points")
    elif directions.shape != (seg.shape[0],) or not np.all(np.isin(directions, (-1.0, 1.0))):
        problems.append(f"directions must be one +1/-1 per piece, got {directions.tolist()}")
    return verdict(
        "path.segments",
        vid,
        not problems,
        len(problems),
        0,
        problems[0] if problems else f"{seg.shape[0]} cubic Bezier pieces",
        None,
    )


def _on_path_check(track: Track, seg: np.ndarray) -> tuple[Check, np.ndarray]:
    """Distance of every sample to the path, ``(K,)``, under ``PATH_TOL``; returns it too."""
    polyline, sagitta = bezier_polyline(seg)
    tree = shapely.STRtree(shapely.linestrings(polyline))
    _, dist = tree.query_nearest(shapely.points(track.p), return_distance=True, all_matches=False)
    check = upper(
        "path.on_path",
        track.id,
        dist,
        PATH_TOL,
        0.0,
        track.t,
        f"distance from a sample to the Bezier path (polyline sagitta <= {fmt(sagitta)} m)",
        "m",
    )
    return check, dist


def _join_checks(
    vid: str, seg: np.ndarray, directions: np.ndarray, t_start: np.ndarray, t_end: np.ndarray
) -> list[Check]:
    """Gaps ``(n-1,)`` and tangent kinks ``(n-1,)`` at the joins of consecutive pieces."""
    gaps = norm(seg[1:, 0] - seg[:-1, 3])
    # At a gear change (directions flips) the path tangent reverses while the body heading is
    # continuous, so the joining tangents must be antiparallel there and parallel elsewhere.
    flip = directions[1:] != directions[:-1]
    nxt = np.where(flip[:, None], -t_start[1:], t_start[1:])
    kinks = angle_between(t_end[:-1], nxt)
    return [
        upper(
            "path.continuity",
            vid,
            gaps,
            0.0,
            PATH_JOIN_TOL,
            np.full(gaps.shape, np.nan),
            "gap between consecutive pieces",
            "m",
        ),
        upper(
            "path.g1",
            vid,
            kinks,
            0.0,
            TANGENT_TOL,
            np.full(kinks.shape, np.nan),
            "tangent angle at a piece join (antiparallel expected at gear changes)",
            "rad",
        ),
    ]


def _end_checks(
    track: Track,
    vehicle: Vehicle,
    seg: np.ndarray,
    directions: np.ndarray,
    t_start: np.ndarray,
    t_end: np.ndarray,
    tol: Tol,
) -> list[Check]:
    """The path starts at the start pose and ends at the goal pose, in position and tangent."""
    start = np.asarray(vehicle.start, dtype=float)
    goal = np.asarray(vehicle.goal, dtype=float)
    ends = np.array([np.hypot(*(seg[0, 0] - start[:2])), np.hypot(*(seg[-1, 3] - goal[:2]))])
    times = np.array([track.t[0], track.t[-1]])
    # A non-holonomic vehicle leaves along its start heading and arrives along its goal heading
    # (or against them when that piece is driven in reverse).
    want = np.array(
        [
            start[2] + (np.pi if directions[0] < 0 else 0.0),
            goal[2] + (np.pi if directions[-1] < 0 else 0.0),
        ]
    )
    have = np.arctan2([t_start[0, 1], t_end[-1, 1]], [t_start[0, 0], t_end[-1, 0]])
    return [
        upper(
            "path.endpoints",
            track.id,
            ends,
            0.0,
            tol.pos,
            times,
            "distance of the path ends from start / goal",
            "m",
        ),
        upper(
            "path.end_headings",
            track.id,
            np.abs(wrap(have - want)),
            0.0,
            TANGENT_TOL,
            times,
            "path tangent vs start / goal heading",
            "rad",
        ),
    ]


def bezier_polyline(seg: np.ndarray) -> tuple[np.ndarray, float]:
    """Dense polyline of cubic Bezier pieces ``seg`` ``(n, 4, 2)``.

    Returns its edges, shape ``(E, 2, 2)``, and the largest distance from an edge to its curve.
    With parameter step ``du`` the chord error of a piece is ``<= du^2 max|B''| / 8`` and
    ``max|B''| <= 6 max|P[i+2] - 2 P[i+1] + P[i]|``, so each piece gets enough points for
    ``SAGITTA_TOL`` (between 64 and 20000 points).
    """
    second = norm(seg[:, 2:] - 2.0 * seg[:, 1:-1] + seg[:, :-2]).max(axis=1)  # (n,)
    counts = np.clip(np.ceil(np.sqrt(6.0 * second / (8.0 * SAGITTA_TOL))), 64, 20000).astype(int)
    edges = []
    for piece, m in zip(seg, counts, strict=True):
        u = np.linspace(0.0, 1.0, m + 1)[:, None]
        w = 1.0 - u
        # Bernstein form of the cubic
        pts = w**3 * piece[0] + 3 * w**2 * u * piece[1] + 3 * w * u**2 * piece[2] + u**3 * piece[3]
        edges.append(np.stack([pts[:-1], pts[1:]], axis=1))
    sagitta = float(np.max(6.0 * second / (8.0 * counts.astype(float) ** 2)))
    return np.concatenate(edges), sagitta


def bezier_end_tangents(seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent directions at ``u = 0`` and ``u = 1`` of pieces ``(n, 4, 2)``: two ``(n, 2)``.

    A zero-length handle makes the first derivative vanish; the tangent direction is then the
    limit direction, that of the next non-coincident control point.
    """
    scale = 1e-12 * max(1.0, float(np.max(np.abs(seg))))

    def first_nonzero(candidates: Sequence[np.ndarray]) -> np.ndarray:
        out = candidates[-1].copy()
        for cand in reversed(candidates[:-1]):
            out = np.where((norm(cand) > scale)[:, None], cand, out)
        return out

    start = first_nonzero([seg[:, 1] - seg[:, 0], seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 0]])
    end = first_nonzero([seg[:, 3] - seg[:, 2], seg[:, 3] - seg[:, 1], seg[:, 3] - seg[:, 0]])
    return start, end
