"""The grid distance of the search's heuristic (:mod:`fleetplan.routing.car.heuristic`): the
octile distance in free space, around a wall, and infinite where the goal is walled in."""

from __future__ import annotations

import math

import numpy as np

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.heuristic import GridDistance


def octile(di: np.ndarray, dj: np.ndarray, cell: float) -> np.ndarray:
    lo, hi = np.minimum(abs(di), abs(dj)), np.maximum(abs(di), abs(dj))
    return cell * ((hi - lo) + math.sqrt(2.0) * lo)


def test_free_space_is_the_octile_distance_between_cells() -> None:
    field = ObstacleField(workspace=(0.0, 0.0, 20.0, 20.0))
    goal, start = np.array([15.5, 4.5, 0.0]), np.array([2.5, 17.5, 1.0])
    grid = GridDistance(field, 0.5, goal, start, 1.0, pad=10.0)
    assert grid.shape == (20, 20) and grid.cell == 1.0
    rng = np.random.default_rng(9)
    xy = rng.uniform(0.0, 20.0, (200, 2))
    i, j = np.floor(xy[:, 0]), np.floor(xy[:, 1])
    np.testing.assert_allclose(grid(xy), octile(i - 15, j - 4, 1.0), rtol=1e-12)
    assert grid(goal[None, :2])[0] == 0.0
    # Outside the grid: no information, 0.
    assert grid(np.array([[-5.0, 3.0], [25.0, 30.0]])).tolist() == [0.0, 0.0]


def test_a_wall_is_walked_round() -> None:
    # A wall x in [9, 11] from y = 0 to 16: from one side to the other means going round its
    # end (the grid's margin, ``pad``, must reach beyond it).
    centers = np.column_stack([np.full(17, 10.0), np.arange(0.0, 17.0)])
    field = ObstacleField(centers, np.full(17, 1.0), workspace=(0.0, 0.0, 20.0, 20.0))
    goal, start = np.array([15.5, 2.5, 0.0]), np.array([4.5, 2.5, 0.0])
    grid = GridDistance(field, 0.5, goal, start, 0.5, pad=20.0)
    around = grid(start[None, :2])[0]
    # Up to the inflated wall's end (y = 17.5) and back down, at least.
    assert 2 * (17.5 - 2.5) < around < np.inf
    # Too little margin: the grid ends below the wall's end, so the far side is unreachable.
    assert GridDistance(field, 0.5, goal, start, 0.5, pad=10.0)(start[None, :2])[0] == np.inf


def test_a_walled_in_goal_is_unreachable() -> None:
    ring = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    centers = np.column_stack([20 + 4 * np.cos(ring), 20 + 4 * np.sin(ring)])
    field = ObstacleField(centers=centers, radii=np.full(40, 0.8))
    goal, start = np.array([20.0, 20.0, 0.0]), np.array([5.0, 5.0, 0.0])
    grid = GridDistance(field, 1.1, goal, start, 1.0, pad=10.0)
    assert grid(start[None, :2])[0] == np.inf
    assert grid(np.array([[20.2, 20.3]]))[0] == 0.0  # the goal's cell
    assert 0.0 < grid(np.array([[21.5, 19.0]]))[0] < np.inf
