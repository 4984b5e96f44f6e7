"""Joins by single words (:mod:`fleetplan.routing.car.joins`): word costs against their closed
form, the all-reverse Dubins words among the candidates, and the shortcut of a zig-zag."""

from __future__ import annotations

import numpy as np
import pytest
from routing.car_checks import drive, pose_error

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.collision import Collider
from fleetplan.routing.car.joins import (
    SHORT_SEGMENT_COST_M,
    WordJoins,
    candidate_words,
    word_costs,
)
from fleetplan.routing.car.segments import goal_in_start_frame
from fleetplan.routing.car.words import path_words, reeds_shepp_length


def test_word_costs_closed_form() -> None:
    words = np.array([[2.0, -3.0, 0.0], [2.0, 0.01, 1.0], [1.0, 1.0, 1.0]])
    ok = np.array([True, True, False])
    # Reverse at 1.5 per m, 3 m per change of direction.
    cost = word_costs(words, ok, 1, 1.5, 3.0)
    assert cost[0] == pytest.approx(2.0 + 1.5 * 3.0 + 3.0)
    assert cost[1] == pytest.approx(3.01 + SHORT_SEGMENT_COST_M)
    assert cost[2] == np.inf
    # Arriving in reverse, and leaving forward, are changes of direction too.
    assert word_costs(words, ok, -1, 1.5, 3.0)[0] == pytest.approx(2.0 + 4.5 + 6.0)
    assert word_costs(words, ok, 0, 1.5, 3.0, exit_dir=1)[0] == pytest.approx(2.0 + 4.5 + 6.0)
    assert word_costs(words, ok, 0, 1.5, 3.0, exit_dir=-1)[0] == pytest.approx(2.0 + 4.5 + 3.0)


def test_candidates_include_driving_all_in_reverse() -> None:
    # A goal straight behind: the all-reverse straight is a candidate, and Reeds-Shepp's too.
    x, y, phi = np.array([-4.0]), np.array([0.0]), np.array([0.0])
    lengths, ok, steer = candidate_words(x, y, phi, True, None)
    assert lengths.shape == (1, 44 + 12, 5) and steer.shape == (56, 5)
    total = np.where(ok[0], np.abs(lengths[0]).sum(-1), np.inf)
    best = np.flatnonzero(total < 4.0 + 1e-9)
    assert any(w >= 44 for w in best) and any(w < 44 for w in best)
    forward = candidate_words(x, y, phi, False, None)[0]
    assert forward.shape == (1, 6, 5) and np.all(forward >= 0)


def test_cheapest_and_shortcut_in_open_space() -> None:
    collider = Collider(ObstacleField(workspace=(0.0, 0.0, 40.0, 40.0)), 1.0, 0.0)
    joins = WordJoins(3.0, True, collider, 1.5, 3.0)
    start, goal = np.array([10.0, 10.0, 0.0]), np.array([20.0, 14.0, 0.5])
    rel = goal_in_start_frame(start[None], goal[None], 3.0)
    lengths, ok, _ = path_words(start[None], goal[None], 3.0, True)
    cost, segments = joins.cheapest(start, goal, 0, (lengths[0], ok[0]))
    assert pose_error(drive(start, segments, 3.0), goal) < 1e-6
    # Free space: the cheapest word overall, at least as long as the shortest.
    unit, valid, _ = candidate_words(*rel, True, None)  # lengths in turning radii
    assert cost == pytest.approx(word_costs(unit * 3.0, valid, 0, 1.5, 3.0).min())
    assert cost >= float(reeds_shepp_length(start, goal, 3.0)) - 1e-9
    # A zig-zag of forward and reverse straights and arcs: the shortcut ends where it did, and
    # costs less.
    zigzag = np.array([[1.0, 2.0], [0.0, -1.0], [-1.0, 2.0], [0.0, 3.0], [1.0, -1.0], [0.0, 4.0]])
    end = drive(start, zigzag, 3.0)
    short = joins.shortcut(start, zigzag)
    assert pose_error(drive(start, short, 3.0), end) < 1e-6
    before = word_costs(zigzag[None, :, 1], np.ones(1, bool), 0, 1.5, 3.0)[0]
    assert before == pytest.approx(11.0 + 1.5 * 2.0 + 4 * 3.0)  # 2 m of 13 reversing; 4 switches
    assert word_costs(short[None, :, 1], np.ones(1, bool), 0, 1.5, 3.0)[0] < before
