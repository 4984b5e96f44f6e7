"""Out of a pocket by shuffling (:mod:`fleetplan.routing.car.shuffles`): forward and reverse in
turn, every move turning the same way, until a primitive is clear; and the routes built on the
shuffles, checked independently."""

from __future__ import annotations

import math

import numpy as np
from routing.car_checks import check_route, drive, pose_error

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.collision import Collider
from fleetplan.routing.car.routes import car_route
from fleetplan.routing.car.shuffles import SHUFFLE_MOVES, free_room, shuffle_out

#: CL-CBS map100by100 agents50 ex1's agent27, moved to a small map: the goal faces a circle
#: 0.16 m clear of the 1.8 m disc and has the top wall 0.2 m behind it; every arc from it is
#: blocked within 0.2 m.
POCKET = {
    "field": ObstacleField(np.array([[9.82, 5.25]]), np.array([0.8]), workspace=(0, 0, 20, 10)),
    "start": np.array([4.0, 3.0, 0.0]),
    "goal": np.array([10.0, 8.0, -math.pi / 2]),
}


def test_a_pocket_too_tight_for_the_search_is_left_by_shuffling() -> None:
    """From the pocket every primitive is blocked within 0.2 m, so the search (its shortest
    move 0.15 m, on cells of 0.3 m and 5 degrees) cannot leave it; the shuffles do: forward and
    reverse in turn, every move turning the heading the same way, until a primitive is clear for
    1.5 m. The route built on them is valid (checked independently) and ends exactly at the
    goal, whichever end the search starts from."""
    field, start, goal = POCKET["field"], POCKET["start"], POCKET["goal"]
    collider = Collider(field, 1.8 + 0.03, 0.0)
    assert free_room(goal, 3.12, collider, True, 1.5) < 0.25
    moves = shuffle_out(goal, 3.12, collider)
    assert moves is not None and 4 <= len(moves) <= SHUFFLE_MOVES
    assert np.all(np.sign(moves[1:, 1]) == -np.sign(moves[:-1, 1]))  # forward and reverse in turn
    turns = moves[:, 0] * moves[:, 1]
    assert np.all(np.sign(turns) == np.sign(turns[0]))  # every move turns the same way
    end = drive(goal, moves, 3.12)
    assert free_room(end, 3.12, collider, True, 1.5) >= 1.5
    kw = {"clearance": 0.03, "resolution": 0.3, "max_expansions": 20000}
    for from_goal in (False, True):
        route = car_route(start, goal, 3.12, field, 1.8, from_goal=from_goal, **kw)
        assert route is not None and route.cusps >= len(moves) - 1
        check_route(route, start, goal, 3.12, field, 1.8)
        assert pose_error(route.poses[-1], goal) == 0.0
