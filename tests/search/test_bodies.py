"""The search's bodies: which distances the tracks must keep, and body headings on the search
grid within their stated bounds of the true tangent (closed forms of the cubic pieces)."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan.geometry.bezier import discretise
from fleetplan.search.bodies import (
    Body,
    body_tracks,
    cover_nodes,
    cover_positions,
    grid_headings,
    required_matrix,
    turn_deviation,
)


def _arc_piece(radius: float, sweep: float) -> np.ndarray:
    """The cubic closest to a circular arc of ``radius`` from (0, 0) heading +x, ``(4, 2)``."""
    k = 4.0 / 3.0 * np.tan(sweep / 4.0) * radius
    c = np.array([0.0, radius])  # centre
    end = c + radius * np.array([np.sin(sweep), -np.cos(sweep)])
    tangent = np.array([np.cos(sweep), np.sin(sweep)])
    return np.array([[0.0, 0.0], [k, 0.0], end - k * tangent, end])


def _tangent(cp: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Unit tangents of the cubic ``cp`` ``(4, 2)`` at parameters ``u`` ``(n,)``: ``(n, 2)``."""
    d = 3 * (
        ((1 - u) ** 2)[:, None] * (cp[1] - cp[0])
        + (2 * u * (1 - u))[:, None] * (cp[2] - cp[1])
        + (u**2)[:, None] * (cp[3] - cp[2])
    )
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_required_distances_follow_the_body_rules() -> None:
    car = Body.cover((0.0, 1.5), 1.25, 2.236)
    disc = Body.disc(0.5)
    rows = body_tracks(0, car, pose=True) + body_tracks(1, disc, pose=True)
    cols = body_tracks(2, car, pose=True)
    sep = np.full((3, 3), 4.0)
    req = required_matrix(rows, cols, sep, clearance=0.1)
    # car 0 covers vs car 2 covers: radii plus clearance; pose vs pose: the separation.
    assert np.allclose(req[:2, :2], 2.6)
    assert req[2, 2] == 4.0
    assert np.all(np.isneginf(req[2, :2])) and np.all(np.isneginf(req[:2, 2]))
    # The disc vehicle: a body against the covers, a pose against the pose.
    assert np.allclose(req[3, :2], 1.25 + 0.5 + 0.1) and req[3, 2] == 4.0
    # Two discs: the scenario's separation alone (it holds both rules already).
    two = body_tracks(0, disc, pose=True) + body_tracks(1, disc, pose=False)
    assert required_matrix(two, two, np.array([[0.0, 1.7], [1.7, 0.0]]), 9.0)[0, 1] == 1.7
    # Without a pose rule a rectangle has no pose track at all.
    assert [t.kind for t in body_tracks(0, car, pose=False)] == ["cover", "cover"]


@given(
    radius=st.floats(2.0, 20.0),
    sweep=st.floats(0.05, 1.5),
    nodes=st.integers(4, 40),
    reverse=st.booleans(),
)
@settings(max_examples=60, deadline=None)
def test_grid_headings_lie_within_their_bound_of_the_true_tangent(
    radius: float, sweep: float, nodes: int, reverse: bool
) -> None:
    cp = _arc_piece(radius, sweep)
    direction = -1 if reverse else 1
    grid = discretise(cp[None, None], nodes, (direction,))
    units, err = grid_headings(grid, (direction,))
    u = np.concatenate([grid.u0, grid.u1[-1:]])  # the nodes' parameters on the one piece
    true = direction * _tangent(cp, u)
    angle = np.arccos(np.clip(np.einsum("ij,ij->i", units[0], true), -1.0, 1.0))
    assert np.all(angle <= err[0] + 1e-9)
    # The bound is of the order of the turn per interval, not a blanket pi.
    assert err.max() <= 4.0 * sweep / (nodes - 1) * 1.5 + 1e-9


@given(offset=st.floats(-3.0, 3.0), radius=st.floats(3.0, 30.0), sweep=st.floats(0.05, 1.5))
@settings(max_examples=40, deadline=None)
def test_a_covering_disc_stays_within_its_bulge_of_the_chords(
    offset: float, radius: float, sweep: float
) -> None:
    cp = _arc_piece(radius, sweep)
    grid = discretise(cp[None, None], 12, (1,))
    centres, bulge = cover_nodes(grid, (1,), offset)
    # The true disc centre along the piece: B(u) + offset * tangent(u), densely.
    u = np.linspace(0.0, 1.0, 2001)
    b = (
        ((1 - u) ** 3)[:, None] * cp[0]
        + (3 * u * (1 - u) ** 2)[:, None] * cp[1]
        + (3 * u**2 * (1 - u))[:, None] * cp[2]
        + (u**3)[:, None] * cp[3]
    )
    true = b + offset * _tangent(cp, u)
    line = shapely.LineString(centres[0])
    worst = shapely.distance(line, shapely.points(true)).max()
    assert worst <= bulge.max() + 1e-9


def test_cover_positions_offset_along_the_heading_and_grow_the_bound() -> None:
    pos = np.zeros((1, 3, 2))
    theta = np.array([0.0, 0.1, 0.2])
    unit = np.stack([np.cos(theta), np.sin(theta)], axis=-1)[None]
    dev = np.full((1, 3), 0.01)
    err = np.full((1, 3), 0.02)
    c, d = cover_positions(pos, dev, unit, err, -2.0)
    assert np.allclose(c[0], -2.0 * unit[0])
    step = 0.1 + 0.1**2 / 8.0
    assert np.allclose(d[0], 0.01 + 2.0 * (0.02 + step))
    assert np.allclose(turn_deviation(unit)[0], step)
    same, same_dev = cover_positions(pos, dev, unit, err, 0.0)
    assert same is pos and same_dev is dev
