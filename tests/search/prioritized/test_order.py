"""The planning order: longest time alone first, ties by id, and the re-ordering after a
failure."""

from __future__ import annotations

import numpy as np

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.model.generate import random_scene
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.prioritized.order import blocking_scores, priority_order, reorder


def test_priority_order_is_longest_alone_first() -> None:
    ids = ["a", "b", "c", "d", "e"]
    solo = np.array([3.0, 5.0, 3.0, 1.0, 5.0])
    order = priority_order(ids, solo)
    assert order == [1, 4, 0, 2, 3]  # 5 s (b, e by id), 3 s (a, c), then 1 s


def test_blocking_goes_before_time_alone() -> None:
    """A vehicle parked on others' way (positive score) leaves first, one whose goal is on
    others' way (negative) last, whatever their times alone."""
    ids = ["a", "b", "c"]
    solo = np.array([5.0, 1.0, 3.0])
    assert priority_order(ids, solo, np.array([0.0, 2.0, -1.0])) == [1, 0, 2]


def test_reorder_moves_a_failed_vehicle_just_before_what_blocked_it() -> None:
    order = [0, 1, 2, 3, 4]
    # Vehicle 3 met 1 (planned before it) and 4 (parked at its start, later): it goes just
    # before 1; the others keep their order.
    assert reorder(order, [3], {3: [1, 4]}) == [0, 3, 1, 2, 4]
    # Nobody planned before it in its way (or no blockers known): to the front.
    assert reorder(order, [2], {2: [4]}) == [2, 0, 1, 3, 4]
    assert reorder(order, [4], {}) == [4, 0, 1, 2, 3]
    # Two failures, each placed in turn.
    assert reorder(order, [2, 4], {2: [1], 4: [3]}) == [0, 2, 1, 4, 3]


def _blocking_pair_by_pair(ctx: SearchContext, alone: Candidate) -> np.ndarray:
    """The blocking score counted pair by pair: other paths near a start minus near a goal."""
    problem = ctx.problem
    pts = [
        ctx.track(i, alone.encodings[i], alone.xs[i]).grid.points[0] for i in range(problem.size)
    ]
    score = np.zeros(problem.size)
    for i in range(problem.size):
        for j in range(problem.size):
            if j != i:
                reach = problem.separation[i, j]
                score[i] += np.min(np.linalg.norm(pts[j] - problem.starts[i, :2], axis=1)) < reach
                score[i] -= np.min(np.linalg.norm(pts[j] - problem.goals[i, :2], axis=1)) < reach
    return score


def test_blocking_scores_count_paths_near_starts_and_goals() -> None:
    """b is parked on a's straight path (+1), c's goal is on it (-1); a random fleet scores as
    counted pair by pair."""
    sc = Scenario.from_dict(
        {
            "name": "parked",
            "min_separation": 1.0,
            "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
            "vehicles": [
                {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [10.0, 0.0, 0.0]},
                {"id": "b", "start": [5.0, 0.3, 1.5708], "goal": [5.0, 8.0, 1.5708]},
                {"id": "c", "start": [2.0, -8.0, 1.5708], "goal": [2.0, -0.2, 1.5708]},
            ],
        }
    )
    ctx = SearchContext.start(compile_problem(sc), 0)
    assert blocking_scores(ctx, _straight(ctx)).tolist() == [0.0, 1.0, -1.0]
    fleet = Scenario.from_dict(random_scene(40, seed=2, density=0.05))
    ctx = SearchContext.start(compile_problem(fleet), 0)
    alone = _straight(ctx)
    assert np.array_equal(blocking_scores(ctx, alone), _blocking_pair_by_pair(ctx, alone))


def _straight(ctx: SearchContext) -> Candidate:
    encodings = [VehicleEncoding.direct(e.start, e.goal) for e in ctx.problem.encodings]
    return Candidate.of(encodings, [e.initial() for e in encodings])
