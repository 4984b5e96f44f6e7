"""Pieces of one primitive each (:mod:`fleetplan.routing.car.pieces`): long turns split, short
runs merged only where the piece stays one primitive, and the route's cubic control distances
against their closed form."""

from __future__ import annotations

import numpy as np
import pytest
from routing.car_checks import drive, pose_error

from fleetplan.routing.car.pieces import route_from_segments, split_pieces


def test_pieces_split_long_turns_and_merge_short_runs() -> None:
    r = 2.0
    # A left turn of 270 degrees becomes three quarter arcs.
    pieces = split_pieces(np.array([[1, 1.5 * np.pi * r]]), r)
    assert len(pieces) == 3
    for p in pieces:
        assert len(p) == 1 and p[0][1] == pytest.approx(0.5 * np.pi * r)
    # Straight runs of the same direction are joined; 3 mm of straight after an arc joins it,
    # but a 3 cm arc after 5 m of straight would bend the piece by more than the tolerance.
    pieces = split_pieces(np.array([[0, 2.0], [0, 3.0], [1, 1.0], [0, 0.003]]), r)
    assert pieces == [[(0.0, 5.0)], [(1.0, 1.0), (0.0, 0.003)]]
    pieces = split_pieces(np.array([[0, 5.0], [1, 0.03], [0, 4.0]]), r)
    assert [len(p) for p in pieces] == [1, 1, 1]
    # A short run in reverse between forward runs cannot be merged: it is a manoeuvre of its own.
    pieces = split_pieces(np.array([[0, 2.0], [0, -0.03], [0, 4.0]]), r)
    assert [len(p) for p in pieces] == [1, 1, 1]
    # A 120 degree arc with 2 mm of opposite arc after it: merged, then split in two turns.
    segs = np.array([[1, 2 * np.pi / 3 * r], [-1, 0.002]])
    pieces = split_pieces(segs, r)
    assert len(pieces) == 2
    for p in pieces:
        assert sum(abs(s * ln) for s, ln in p) / r <= np.pi / 2 + 1e-9
    joined = [seg for p in pieces for seg in p]
    assert pose_error(drive((0, 0, 0), joined, r), drive((0, 0, 0), segs, r)) < 1e-12


def test_route_control_distances_closed_form() -> None:
    # A straight of 4 m, a quarter arc left, then 2 m in reverse: three pieces, one cusp.
    r = 2.0
    segs = np.array([[0.0, 4.0], [1.0, 0.5 * np.pi * r], [0.0, -2.0]])
    start = np.array([1.0, 1.0, 0.0])
    goal = drive(start, segs, r)
    route = route_from_segments(start, goal, segs, r)
    assert route.directions == (1, 1, -1) and route.cusps == 1
    np.testing.assert_array_equal(route.poses[0], start)
    np.testing.assert_array_equal(route.poses[-1], goal)
    np.testing.assert_allclose(route.poses[2], [5.0 + r, 1.0 + r, 0.5 * np.pi], atol=1e-12)
    d_arc = 4.0 / 3.0 * np.tan(np.pi / 8.0) * r  # (4/3) tan(phi/4) R
    np.testing.assert_allclose(route.d, [[4 / 3, 4 / 3], [d_arc, d_arc], [2 / 3, 2 / 3]])
    assert route.length == pytest.approx(6.0 + 0.5 * np.pi * r)
    assert not route.poses.flags.writeable and not route.d.flags.writeable


def test_reversed_route_drives_the_same_curve_back() -> None:
    r = 2.0
    segs = np.array([[0.0, 4.0], [1.0, 0.5 * np.pi * r], [0.0, -2.0]])
    start = np.array([1.0, 1.0, 0.0])
    route = route_from_segments(start, drive(start, segs, r), segs, r)
    back = route.reversed()
    np.testing.assert_array_equal(back.poses, route.poses[::-1])
    assert back.directions == (1, -1, -1) and back.length == route.length
    np.testing.assert_array_equal(back.d, route.d[::-1, ::-1])
    twice = back.reversed()
    np.testing.assert_array_equal(twice.poses, route.poses)
    assert twice.directions == route.directions


def test_no_motion_is_the_start_alone() -> None:
    start = np.array([1.0, 2.0, 3.0])
    route = route_from_segments(start, start, np.array([[1.0, 1e-9]]), 2.0)
    assert route.poses.shape == (1, 3) and route.directions == () and route.d.shape == (0, 2)
