"""The hybrid A* (:mod:`fleetplan.routing.car.hybrid_astar`): its segments end exactly at the
goal, cost no less than the shortest word, stay forward without reverse gear, and a walled-in
goal stops the search within its budget."""

from __future__ import annotations

import numpy as np
from routing.car_checks import drive, pose_error

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.collision import Collider
from fleetplan.routing.car.heuristic import GridDistance
from fleetplan.routing.car.hybrid_astar import Search
from fleetplan.routing.car.words import dubins_length, reeds_shepp_length


def search(field, start, goal, *, reverse=True, max_expansions=20000, r=3.0) -> Search:
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    collider = Collider(field, 1.1, 0.0)
    grid = GridDistance(field, 1.1, goal, start, r / 3, pad=10.0)
    return Search(start, goal, r, collider, grid, r / 3, reverse, max_expansions, 1.5, 3.0)


BOX = ObstacleField(np.array([[15.0, 15.0]]), np.array([2.0]), workspace=(0, 0, 30, 30))


def test_segments_end_at_the_goal() -> None:
    start, goal = np.array([4.0, 4.0, 0.0]), np.array([25.0, 24.0, 2.0])
    for reverse, shortest in ((True, reeds_shepp_length), (False, dubins_length)):
        s = search(BOX, start, goal, reverse=reverse)
        segments = s.run()
        assert segments is not None and segments.shape[1] == 2
        assert pose_error(drive(start, segments, 3.0), goal) < 1e-6
        assert np.abs(segments[:, 1]).sum() >= float(shortest(start, goal, 3.0)) - 1e-9
        assert s.stats["expansions"] >= s.stats["first_route"] >= 1
        if not reverse:
            assert np.all(segments[:, 1] > 0)
        short = s.shortcut(segments)
        assert pose_error(drive(start, short, 3.0), goal) < 1e-6


def test_start_at_the_goal_is_no_motion() -> None:
    s = search(BOX, [4.0, 4.0, 1.0], [4.0, 4.0, 1.0 + 2 * np.pi])
    assert s.run().shape == (0, 2)


def test_walled_in_goal_stops_within_the_budget() -> None:
    ring = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    centers = np.column_stack([20 + 4 * np.cos(ring), 20 + 4 * np.sin(ring)])
    field = ObstacleField(centers=centers, radii=np.full(40, 0.8))
    s = search(field, [5.0, 5.0, 0.0], [20.0, 20.0, 0.0], max_expansions=300)
    assert s.run() is None
    assert s.stats["first_route"] == -1 and s.stats["expansions"] <= 301


def test_cells_bin_position_heading_and_direction() -> None:
    s = search(BOX, [4.0, 4.0, 0.0], [25.0, 24.0, 2.0])
    assert s.key(0.0, 0.0, 0.0, 1) == (0, 0, 0, 1)
    # Headings a full turn apart share a bin; 5 degree bins.
    assert s.key(2.5, 1.1, np.radians(5.0) + 2 * np.pi, -1) == (2, 1, 1, -1)
