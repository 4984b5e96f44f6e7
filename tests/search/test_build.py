"""The final plan of a candidate: one common time grid, the planner's own final check naming
the vehicles, time and place of a violation."""

from __future__ import annotations

import numpy as np

import fleetplan
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.build import build_plan
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext
from fleetplan.search.problem import Problem

HEAD_ON = {
    "name": "head-on",
    "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
    "min_separation": 1.0,
    "vehicles": [
        {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [10.0, 0.0, 0.0]},
        {"id": "b", "start": [10.0, 0.2, np.pi], "goal": [0.0, 0.2, np.pi]},
    ],
}


def _straight(problem: Problem) -> Candidate:
    """Both vehicles on the straight line of their chords (no via-point), at once."""
    straight = [VehicleEncoding.direct(e.start, e.goal) for e in problem.encodings]
    return Candidate.of(straight, [e.initial() for e in straight])


def test_head_on_straight_lines_are_reported_where_they_meet() -> None:
    """Two vehicles driving straight at each other 0.2 m apart meet at the middle at the same
    time (same limits, same distance): the check names both, at x = 5 m."""
    sc = Scenario.from_dict(HEAD_ON)
    problem = compile_problem(sc)
    ctx = SearchContext.start(problem, 0)
    built = build_plan(ctx, _straight(problem), 0.01)
    p = built.plan
    assert not p.feasible and built.timing in ("fine", "search")
    [v] = [v for v in p.violations if v.kind == "separation"]
    assert v.vehicles == ("a", "b")
    # Symmetric drives: the midpoint is at x = 5 m whenever they are closest, at t = 3 s
    # (1 s and 1 m to full speed, then 4 m at 2 m/s).
    assert abs(v.position[0] - 5.0) < 1e-6 and abs(v.position[1] - 0.1) < 1e-6
    assert abs(v.time - 3.0) < 0.02
    assert v.amount > 0.7  # 0.2 m apart where 1 m is needed
    assert abs(p.min_separation - 0.2) < 0.01  # closest sampled approach
    assert not fleetplan.verify(sc, p).ok


def test_one_time_grid_and_the_finish_times() -> None:
    sc = Scenario.from_dict({**HEAD_ON, "vehicles": HEAD_ON["vehicles"][:1]})
    problem = compile_problem(sc)
    p = build_plan(SearchContext.start(problem, 0), _straight(problem), 0.01).plan
    assert p.feasible and fleetplan.verify(sc, p).ok
    t = p.vehicles[0].samples.t
    assert t[0] == 0.0 and t[-1] == p.makespan == p.vehicles[0].finish_time
    # 10 m at 2 m/s with 2 m/s^2: 1 s up, 4 s cruising, 1 s down.
    assert abs(p.makespan - 6.0) < 1e-3
    assert p.min_separation == float("inf")  # a single vehicle
