"""Prioritised planning with joint refinement, for fleets beyond a handful of vehicles.

One swarm over 2 x N (or more) dimensions does not scale, so vehicles are planned one at a time,
each with a small swarm over its own path shape, departure delay and speed scale, against the
vehicles planned before it as moving obstacles (:class:`fleetplan.search.cost.Traffic`) and the
ones still to plan as discs parked at their starts (they are there at t = 0 whatever they do
later).

* :mod:`.order`: the planning order (who is in whose way, the longest time alone first) and how
  it changes after a failure;
* :mod:`.traffic`: planned vehicles as moving obstacles, and who is in a vehicle's way;
* :mod:`.roundabout`: every head-on vehicle keeping right by one common offset, tried first;
* :mod:`.rounds`: rounds of vehicle-by-vehicle planning, the best round kept;
* :mod:`.repair`: every policy that re-plans some vehicles, one name each;
* :mod:`.draft`: the working plan a round changes.
"""
