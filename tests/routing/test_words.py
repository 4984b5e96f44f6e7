"""The shortest path words (:mod:`fleetplan.routing.car.words`): closed forms, symmetries and
bounds, and every shortest path checked by an independent integrator."""

from __future__ import annotations

import numpy as np
import pytest
from routing.car_checks import drive, pose_error, random_goals, wrap

from fleetplan.routing.car.words import (
    dubins_length,
    dubins_path,
    reeds_shepp_length,
    reeds_shepp_path,
)


def test_shortest_paths_end_at_goal_from_any_start() -> None:
    rng = np.random.default_rng(2)
    for _ in range(60):
        start = np.r_[rng.uniform(-20, 20, 2), rng.uniform(-4, 4)]
        goal = np.r_[rng.uniform(-20, 20, 2), rng.uniform(-4, 4)]
        for path, length in (
            (reeds_shepp_path, reeds_shepp_length),
            (dubins_path, dubins_length),
        ):
            segs = path(start, goal, 2.5)
            assert segs.shape[1] == 2 and len(segs) <= 5
            assert set(segs[:, 0]) <= {-1.0, 0.0, 1.0}
            assert pose_error(drive(start, segs, 2.5), goal) < 1e-6
            assert np.abs(segs[:, 1]).sum() == pytest.approx(float(length(start, goal, 2.5)))
        assert np.all(dubins_path(start, goal, 2.5)[:, 1] > 0)


def test_closed_form_lengths() -> None:
    r = 3.0
    o = np.zeros(3)
    # Straight ahead and straight back.
    assert reeds_shepp_length(o, [10, 0, 0], r) == pytest.approx(10)
    assert dubins_length(o, [10, 0, 0], r) == pytest.approx(10)
    assert reeds_shepp_length(o, [-10, 0, 0], r) == pytest.approx(10)
    np.testing.assert_allclose(reeds_shepp_path(o, [-10, 0, 0], r), [[0, -10]], atol=1e-9)
    assert dubins_length(o, [-10, 0, 0], r) > 10 + 2 * np.pi * r - 1e-9  # must loop round
    # A quarter and a half circle: turning by theta takes at least r * theta, and the arc does it.
    for goal, expected in (([r, r, np.pi / 2], np.pi * r / 2), ([0, 2 * r, np.pi], np.pi * r)):
        assert reeds_shepp_length(o, goal, r) == pytest.approx(expected)
        assert dubins_length(o, goal, r) == pytest.approx(expected)
    np.testing.assert_allclose(reeds_shepp_path(o, [r, -r, -np.pi / 2], r), [[-1, np.pi * r / 2]])
    # Backing round a quarter circle to the right (heading turns left).
    assert reeds_shepp_length(o, [-r, r, -np.pi / 2], r) == pytest.approx(np.pi * r / 2)


def test_length_symmetries_and_bounds() -> None:
    r = 2.0
    g = random_goals(400, seed=3)
    o = np.zeros_like(g)
    rs = reeds_shepp_length(o, g, r)
    db = dubins_length(o, g, r)
    euclid = np.hypot(g[:, 0], g[:, 1])
    # Reversible, and symmetric under reflection and time flip.
    np.testing.assert_allclose(rs, reeds_shepp_length(g, o, r), atol=1e-9)
    np.testing.assert_allclose(rs, reeds_shepp_length(o, g * [1, -1, -1], r), atol=1e-9)
    np.testing.assert_allclose(rs, reeds_shepp_length(o, g * [-1, 1, -1], r), atol=1e-9)
    np.testing.assert_allclose(db, dubins_length(o, g * [1, -1, -1], r), atol=1e-9)
    assert np.all(rs <= db + 1e-9)
    assert np.mean(rs < db - 1e-3) > 0.5  # reverse gear usually helps
    assert np.all(db >= euclid - 1e-9) and np.all(rs >= euclid - 1e-9)
    # Turning by theta takes at least r * theta.
    assert np.all(rs >= r * np.abs(wrap(g[:, 2])) - 1e-9)
