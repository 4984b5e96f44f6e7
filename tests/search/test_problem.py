"""The problem compiled once from a scenario: vehicles, limits, specs, obstacles, separation,
initial routes and the settings of the cost and the swarm."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fleetplan.model.scenario import Scenario
from fleetplan.planner import compile_problem
from fleetplan.search.problem import CHORD_DEVIATION, Problem, search_step

SCENARIOS = Path(__file__).resolve().parents[2] / "examples" / "scenarios"

MIXED = {
    "name": "mixed",
    "workspace": [0.0, 0.0, 20.0, 10.0],
    "limits": {"v_max": 2.0, "a_t_max": 1.0, "a_r_max": 1.5},
    "vehicles": [
        {"id": "a", "start": [1.0, 2.0, 0.0], "goal": [19.0, 2.0, 0.0], "radius": 0.5},
        {"id": "b", "start": [19.0, 2.3, np.pi], "goal": [1.0, 2.3, np.pi], "radius": 0.25},
        {
            "id": "c",
            "start": [10.0, 8.0, 0.0],
            "goal": [15.0, 8.0, 0.0],
            "radius": 0.3,
            "limits": {"v_max": 1.0, "curvature_max": 0.5},
        },
    ],
    "obstacles": [
        {"circle": {"center": [10.0, 5.0], "radius": 1.0}},
        {"polygon": [[4.0, 6.0], [6.0, 6.0], [6.0, 7.0], [4.0, 7.0]]},
    ],
    "planner": {"particles": 12, "iterations": 7, "cost": "paper", "timing": "off"},
}


@pytest.fixture(scope="module")
def mixed() -> tuple[Scenario, Problem]:
    sc = Scenario.from_dict(MIXED)
    return sc, compile_problem(sc)


def test_vehicles_limits_and_specs(mixed: tuple[Scenario, Problem]) -> None:
    sc, problem = mixed
    assert problem.name == "mixed" and problem.size == 3
    assert problem.ids == ("a", "b", "c")
    assert problem.vehicles == sc.vehicles
    assert problem.limits == tuple(sc.vehicle_limits(i) for i in range(3))
    c = problem.specs[2]
    # c's override: slower, with a turning radius; the rest from the defaults.
    assert (c.v_max, c.a_t_max, c.a_r_max, c.curvature_max) == (1.0, 1.0, 1.5, 0.5)
    assert problem.specs[0].curvature_max == np.inf and problem.specs[0].radius == 0.5
    assert problem.starts.shape == problem.goals.shape == (3, 3)
    np.testing.assert_array_equal(problem.starts[1], [19.0, 2.3, np.pi])
    np.testing.assert_array_equal(problem.goals[:, 0], [19.0, 1.0, 15.0])


def test_separation_matrix_is_the_sum_of_radii(mixed: tuple[Scenario, Problem]) -> None:
    _, problem = mixed
    sep = problem.separation
    assert sep.shape == (3, 3)
    np.testing.assert_array_equal(np.diag(sep), 0.0)
    np.testing.assert_array_equal(sep, sep.T)
    assert sep[0, 1] == 0.75 and sep[0, 2] == 0.8 and sep[1, 2] == pytest.approx(0.55)
    with pytest.raises(ValueError):
        sep[0, 1] = 1.0  # frozen with the problem


def test_min_separation_applies_to_every_pair() -> None:
    problem = compile_problem(Scenario.from_file(SCENARIOS / "paper.yaml"))
    expected = np.full((3, 3), 0.38)
    np.fill_diagonal(expected, 0.0)
    np.testing.assert_array_equal(problem.separation, expected)


def test_obstacle_field_keeps_the_file_order(mixed: tuple[Scenario, Problem]) -> None:
    _, problem = mixed
    field = problem.obstacles
    np.testing.assert_array_equal(field.centers, [[10.0, 5.0]])
    np.testing.assert_array_equal(field.radii, [1.0])
    assert len(field.polygons) == 1 and field.polygons[0].area == pytest.approx(2.0)
    assert field.workspace == (0.0, 0.0, 20.0, 10.0)
    assert field.index_of_circle == (0,) and field.index_of_polygon == (1,)


def test_initial_routes(mixed: tuple[Scenario, Problem]) -> None:
    """a and b meet head-on along y = 2 (0.3 m apart, separation 0.75 m): both keep right
    through a via-point; c drives straight. Every route may loop as wide as a full-speed turn
    (v_max^2 / a_r_max)."""
    _, problem = mixed
    a, b, c = problem.encodings
    assert a.n_via == 1 and b.n_via == 1 and c.n_via == 0
    assert a.via[0, 1] < 2.0 and b.via[0, 1] > 2.3  # each to its right
    assert a.min_scale == pytest.approx(2.0**2 / 1.5) and c.min_scale == pytest.approx(1.0 / 1.5)
    assert not any(e.timing for e in problem.encodings)
    np.testing.assert_array_equal(a.start, problem.starts[0])


def test_settings_of_the_cost_and_the_swarm(mixed: tuple[Scenario, Problem]) -> None:
    sc, problem = mixed
    cfg = sc.planner
    assert problem.cost.kind == "paper"
    assert problem.cost.nodes_per_piece == cfg.nodes_per_piece
    assert problem.cost.dt_check == search_step(cfg.dt_check, problem.specs)
    assert (problem.swarm.particles, problem.swarm.iterations) == (12, 7)
    assert (problem.swarm.c0, problem.swarm.velocity_clamp) == (cfg.c0, cfg.velocity_clamp)
    assert problem.timing is False
    assert compile_problem(Scenario.from_file(SCENARIOS / "paper.yaml")).timing is True


def test_search_step_keeps_the_chord_deviation_bound(mixed: tuple[Scenario, Problem]) -> None:
    """The widest step whose a_max dt^2 / 8 stays at CHORD_DEVIATION, at most 0.1 s, at least
    dt_check."""
    _, problem = mixed
    a_max = max(s.a_bound for s in problem.specs)
    dt = search_step(0.02, problem.specs)
    assert a_max * dt * dt / 8.0 == pytest.approx(CHORD_DEVIATION)
    assert dt == pytest.approx(0.0942, abs=1e-4)
    assert search_step(0.099, problem.specs) == 0.099  # never finer than dt_check
    slow = [dataclasses.replace(s, a_t_max=1e-3, a_r_max=1e-3) for s in problem.specs]
    assert search_step(0.02, slow) == 0.1
