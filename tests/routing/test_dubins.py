"""The Dubins words (:mod:`fleetplan.routing.car.dubins`) against an independent integrator:
every word ends at its goal wherever it claims a solution, driven forward only."""

from __future__ import annotations

import numpy as np
from routing.car_checks import drive, pose_error, random_goals

from fleetplan.routing.car.dubins import DUBINS_STEER, dubins_words


def test_every_valid_word_ends_at_its_goal() -> None:
    r = 1.7
    goals = random_goals(300, seed=1)
    x, y, phi = goals[:, 0] / r, goals[:, 1] / r, goals[:, 2]
    lengths, ok = dubins_words(x, y, phi)
    assert np.all(lengths[ok] >= 0)
    assert ok.any(axis=1).all(), "some goal has no word at all"
    assert ok.sum() > 2 * len(goals)
    for n, w in zip(*np.nonzero(ok)):
        end = drive((0, 0, 0), zip(DUBINS_STEER[w], lengths[n, w] * r), r)
        assert pose_error(end, goals[n]) < 1e-6, (w, goals[n])


def test_a_goal_straight_ahead_is_one_straight() -> None:
    lengths, ok = dubins_words(np.array([5.0]), np.array([0.0]), np.array([0.0]))
    # LSL and RSR degenerate to the straight: no turn, 5 radii.
    for w in (0, 1):
        assert ok[0, w]
        np.testing.assert_allclose(lengths[0, w], [0.0, 5.0, 0.0], atol=1e-12)
