"""The Reeds-Shepp words (:mod:`fleetplan.routing.car.reeds_shepp`) against an independent
integrator: every word, not only the shortest, ends at its goal wherever it claims a solution."""

from __future__ import annotations

import numpy as np
from routing.car_checks import drive, pose_error, random_goals

from fleetplan.routing.car.reeds_shepp import RS_STEER, rs_words


def test_every_valid_word_ends_at_its_goal() -> None:
    # All 44 Reeds-Shepp words: each formula and each of its symmetry variants is checked
    # wherever it claims a solution.
    r = 1.7
    goals = random_goals(300, seed=1)
    x, y, phi = goals[:, 0] / r, goals[:, 1] / r, goals[:, 2]
    lengths, ok = rs_words(x, y, phi)
    assert ok.any(axis=1).all(), "some goal has no word at all"
    assert ok.sum() > 2 * len(goals)
    for n, w in zip(*np.nonzero(ok)):
        end = drive((0, 0, 0), zip(RS_STEER[w], lengths[n, w] * r), r)
        assert pose_error(end, goals[n]) < 1e-6, (w, goals[n])


def test_word_table_has_the_44_words() -> None:
    # Five families, 8.1-8.11: four variants each, eight for the three with backward ones.
    assert RS_STEER.shape == (44, 5)
    assert set(np.unique(RS_STEER)) <= {-1, 0, 1}
    assert len({tuple(row) for row in RS_STEER}) < 44  # 8.7 and 8.8 share their steering
