"""Every vehicle alone: the zoom grid on a known minimum, and the solo stage's lower bounds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fleetplan
from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.context import SearchContext
from fleetplan.search.solo import solo_optimum, zoom_grid

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"


class Bowl:
    """A 2-D cost with two basins; the deeper one at (0.7, 0.2)."""

    lower = np.array([0.0, 0.0])
    upper = np.array([1.0, 1.0])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        deep = ((x - [0.7, 0.2]) ** 2).sum(axis=1)
        shallow = ((x - [0.2, 0.8]) ** 2).sum(axis=1) + 0.01
        return np.minimum(deep, shallow)


def test_zoom_grid_finds_the_deeper_basin() -> None:
    x, cost = zoom_grid(Bowl())  # type: ignore[arg-type]
    np.testing.assert_allclose(x, [0.7, 0.2], atol=1e-3)
    assert cost == pytest.approx(0.0, abs=1e-6)


def test_solo_times_are_lower_bounds_of_the_plan() -> None:
    """Each vehicle's time alone is the finish time of its own best path on the fine grid; the
    plan's finish times are never shorter, and the route shapes alone keep every vehicle's ends."""
    sc = Scenario.from_file(SCENARIOS / "paper.yaml")
    problem = compile_problem(sc)
    solo = solo_optimum(SearchContext.start(problem, 0))
    assert solo.times.shape == (3,) and np.all(solo.times > 0)
    for enc, x, start in zip(solo.best.encodings, solo.best.xs, problem.starts):
        assert x.shape == (enc.dim,) and not enc.timing
        np.testing.assert_array_equal(enc.start, start)
    p = fleetplan.plan(sc, seed=0)
    assert fleetplan.verify(sc, p).ok
    for v, t in zip(p.vehicles, solo.times):
        assert v.finish_time >= t * (1 - 1e-9)
    assert p.planner["lower_bounds"] == dict(zip(problem.ids, solo.times.tolist()))
