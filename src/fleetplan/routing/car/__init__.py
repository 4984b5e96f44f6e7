"""Routes for one car alone, with a turning radius and reverse gear: hybrid A* and path words.

:func:`car_route` (:mod:`.routes`) is the entry point. Its parts, each a module: the segments
and poses every path is made of (:mod:`.segments`); the Reeds-Shepp and Dubins words between
two poses (:mod:`.reeds_shepp`, :mod:`.dubins`, shortest of them in :mod:`.words`); collisions
of sampled paths (:mod:`.collision`); the grid heuristic (:mod:`.heuristic`); the search
(:mod:`.hybrid_astar`) and its joins by single words (:mod:`.joins`); shuffling out of pockets
(:mod:`.shuffles`); and the result, cut into pieces of one primitive each (:mod:`.pieces`).
"""

from fleetplan.routing.car.pieces import CarRoute
from fleetplan.routing.car.routes import car_route
from fleetplan.routing.car.segments import segment_poses
from fleetplan.routing.car.words import (
    dubins_length,
    dubins_path,
    reeds_shepp_length,
    reeds_shepp_path,
)

__all__ = [
    "CarRoute",
    "car_route",
    "dubins_length",
    "dubins_path",
    "reeds_shepp_length",
    "reeds_shepp_path",
    "segment_poses",
]
