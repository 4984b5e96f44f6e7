"""Segments and poses (:mod:`fleetplan.routing.car.segments`) against an independent integrator
(rotation about the turning centre) and the geometry of a circle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from routing.car_checks import drive

from fleetplan.routing.car.segments import (
    advance,
    goal_in_start_frame,
    sample_paths,
    segment_poses,
    wrap_angle,
)


def random_segments(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.integers(-1, 2, n).astype(float), rng.uniform(-4.0, 4.0, n)])


def test_poses_agree_with_rotation_about_the_centre() -> None:
    rng = np.random.default_rng(5)
    for _ in range(50):
        start = np.r_[rng.uniform(-10, 10, 2), rng.uniform(-4, 4)]
        segs = random_segments(rng, 5)
        poses = segment_poses(start, segs, 2.5)
        assert poses.shape == (6, 3)
        np.testing.assert_array_equal(poses[0], start)
        for k in range(1, 6):
            np.testing.assert_allclose(poses[k], drive(start, segs[:k], 2.5), atol=1e-9)


def test_reverse_undoes_forward() -> None:
    # The same segment driven back (length negated) returns to the pose exactly up to rounding.
    pose = np.array([1.0, 2.0, 0.3])
    for steer in (-1.0, 0.0, 1.0):
        there = advance(pose, steer, 3.7, 2.0)
        np.testing.assert_allclose(advance(there, steer, -3.7, 2.0), pose, atol=1e-12)


def test_samples_lie_on_the_arc_at_most_spacing_apart() -> None:
    r, spacing = 2.0, 0.1
    pose = np.array([0.0, 0.0, 0.0])
    steer = np.array([[1.0, 0.0, -1.0]])
    lengths = np.array([[math.pi * r / 2, 1.0, -0.7]])
    pts = sample_paths(pose, steer, lengths, r, spacing)[0]
    np.testing.assert_array_equal(pts[0], pose[:2])
    assert np.all(np.linalg.norm(np.diff(pts, axis=0), axis=1) <= spacing + 1e-12)
    # Every segment's end is a sample.
    ends = segment_poses(pose, np.column_stack([steer[0], lengths[0]]), r)[1:, :2]
    for end in ends:
        assert np.min(np.linalg.norm(pts - end, axis=1)) < 1e-12
    # The quarter arc's samples are on the circle of radius r about (0, r).
    first = pts[: int(np.argmin(np.linalg.norm(pts - ends[0], axis=1))) + 1]
    np.testing.assert_allclose(np.hypot(first[:, 0], first[:, 1] - r), r, atol=1e-12)


def test_wrap_angle_is_half_open() -> None:
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    a = np.linspace(-20.0, 20.0, 401)
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)


def test_goal_frame_is_invariant_under_rigid_motion() -> None:
    rng = np.random.default_rng(6)
    start = np.column_stack([rng.uniform(-9, 9, (20, 2)), rng.uniform(-3, 3, 20)])
    goal = np.column_stack([rng.uniform(-9, 9, (20, 2)), rng.uniform(-3, 3, 20)])
    x, y, phi = goal_in_start_frame(start, goal, 2.0)
    rot, shift = 0.7, np.array([3.0, -1.0])
    c, s = math.cos(rot), math.sin(rot)

    def move(p: np.ndarray) -> np.ndarray:
        xy = p[:, :2] @ np.array([[c, s], [-s, c]]) + shift
        return np.column_stack([xy, p[:, 2] + rot])

    x2, y2, phi2 = goal_in_start_frame(move(start), move(goal), 2.0)
    np.testing.assert_allclose(np.c_[x2, y2, phi2], np.c_[x, y, phi], atol=1e-12)
    # Lengths in turning radii: the distance scales by 1/r.
    np.testing.assert_allclose(
        np.hypot(x, y) * 2.0, np.linalg.norm(goal[:, :2] - start[:, :2], axis=1)
    )
