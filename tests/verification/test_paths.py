"""The reported Bezier path: samples on it, pieces joined G1, and the dense polyline it is
measured through."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from verification.closed_forms import (
    V1_LINE,
    V1_PROFILE,
    drive,
    failed_names,
    make_plan,
    scenario,
    valid_plan,
)

from fleetplan.verification.judge import verify
from fleetplan.verification.paths import bezier_end_tangents, bezier_polyline
from fleetplan.verification.tolerances import SAGITTA_TOL


def test_sample_off_the_reported_path():
    # Report a path bent 3 mm sideways in the middle (two pieces, still G1 and along the poses).
    m = np.array([-2.5, 3e-3])
    seg = np.array(
        [
            [[-5.0, 0.0], [-4.0, 0.0], [-3.5, 3e-3], m],
            [m, [-1.5, 3e-3], [-1.0, 0.0], [0.0, 0.0]],
        ]
    )
    plan = valid_plan()
    t = plan.vehicles[0].samples.t
    bent = drive("v1", V1_LINE, V1_PROFILE, t, segments=seg)
    report = verify(scenario(), make_plan([bent, plan.vehicles[1]]))
    assert failed_names(report) == {"path.on_path"}
    assert report.failed("path.on_path")[0].worst == pytest.approx(3e-3, rel=0.05)


def test_path_pieces_must_join_g1():
    plan = valid_plan()
    seg = plan.vehicle("v2").segments.copy()
    seg[1, 1] += [0.0, 0.01]  # turn the start handle of the second piece: a corner at the join
    v2 = dataclasses.replace(plan.vehicle("v2"), segments=seg)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert "path.g1" in failed_names(report)
    assert failed_names(report) <= {"path.g1", "path.on_path"}
    seg = plan.vehicle("v2").segments.copy()
    seg[2, 0] += [1e-6, 0.0]  # a gap of 1 um between pieces
    v2 = dataclasses.replace(plan.vehicle("v2"), segments=seg)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert "path.continuity" in failed_names(report)


def bernstein(piece: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points ``(M, 2)`` of one cubic Bezier piece ``(4, 2)`` at parameters ``u`` ``(M,)``."""
    u = u[:, None]
    w = 1.0 - u
    return w**3 * piece[0] + 3 * w**2 * u * piece[1] + 3 * w * u**2 * piece[2] + u**3 * piece[3]


def test_polyline_of_a_straight_piece_is_the_minimum_and_exact():
    seg = np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]])
    edges, sagitta = bezier_polyline(seg)
    assert edges.shape == (64, 2, 2)
    assert sagitta == 0.0
    assert np.array_equal(edges[1:, 0], edges[:-1, 1])  # a chain
    assert np.array_equal(edges[0, 0], seg[0, 0])
    assert np.array_equal(edges[-1, 1], seg[0, 3])


def test_polyline_stays_within_its_sagitta_of_the_curve():
    seg = np.array(
        [
            [[0.0, 0.0], [2.0, 3.0], [5.0, -3.0], [7.0, 1.0]],
            [[7.0, 1.0], [8.0, 1.5], [9.0, 4.0], [8.0, 6.0]],
        ]
    )
    _, sagitta = bezier_polyline(seg)
    assert 0.0 < sagitta <= SAGITTA_TOL
    worst = []
    for piece in seg:
        edges, piece_sagitta = bezier_polyline(piece[None])
        m = len(edges)
        # The point at parameter u lies over edge floor(u m): its distance to that edge is the
        # chord error, bounded by du^2 max|B''| / 8.
        u = np.linspace(0.0, 1.0, 100_001)
        curve = bernstein(piece, u)
        a, b = edges[np.minimum((u * m).astype(int), m - 1)].transpose(1, 0, 2)
        ab = b - a
        s = np.clip(np.einsum("ij,ij->i", curve - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        dist = np.hypot(*(a + s[:, None] * ab - curve).T)
        assert dist.max() <= piece_sagitta * (1 + 1e-9) + 1e-15
        worst.append(piece_sagitta)
    assert sagitta == max(worst)


def test_end_tangents_skip_zero_length_handles():
    seg = np.array(
        [
            [[0.0, 0.0], [1.0, 1.0], [2.0, 1.0], [3.0, 0.0]],  # regular
            [[0.0, 0.0], [0.0, 0.0], [2.0, 1.0], [3.0, 3.0]],  # start handle of length zero
            [[0.0, 0.0], [0.0, 0.0], [3.0, 3.0], [3.0, 3.0]],  # both handles of length zero
        ]
    )
    start, end = bezier_end_tangents(seg)
    assert start.tolist() == [[1.0, 1.0], [2.0, 1.0], [3.0, 3.0]]
    assert end.tolist() == [[1.0, -1.0], [1.0, 2.0], [3.0, 3.0]]
