"""Particle swarm optimisation (paper eqs. 25-26): minima of known functions, reproducibility,
bounds, early stopping and warm starts."""

from __future__ import annotations

import numpy as np
import pytest

from fleetplan.search.swarm import SwarmResult, SwarmSettings, minimise


def sphere(centre: np.ndarray):
    def f(x: np.ndarray) -> np.ndarray:
        return ((x - centre) ** 2).sum(axis=1)

    return f


def rosenbrock(x: np.ndarray) -> np.ndarray:
    """Minimum 0 at (1, 1), in a long curved valley."""
    return (1 - x[:, 0]) ** 2 + 100 * (x[:, 1] - x[:, 0] ** 2) ** 2


class Recorder:
    """Wraps an objective and keeps every swarm it is called with."""

    def __init__(self, f):
        self.f = f
        self.calls: list[np.ndarray] = []

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.calls.append(np.array(x, copy=True))
        return self.f(x)


#: Clerc and Kennedy's constriction coefficients: a damped swarm that converges.
CONSTRICTED = {"c0": 0.729, "c1": 1.49445, "c2": 1.49445}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shifted_sphere(seed):
    centre = np.array([1.5, -2.0, 0.25, 3.0])
    lower, upper = np.full(4, -5.0), np.full(4, 5.0)
    settings = SwarmSettings(particles=30, iterations=200, **CONSTRICTED)
    res = minimise(sphere(centre), lower, upper, settings, np.random.default_rng(seed))
    np.testing.assert_allclose(res.best_x, centre, atol=1e-6)
    assert res.best_cost < 1e-11
    assert res.best_cost == pytest.approx(float(sphere(centre)(res.best_x[None])[0]))


def test_shifted_sphere_with_the_papers_coefficients():
    # c0 = 1, c1 = c2 = 2 (the paper) has no damping: only the shrinking velocity clamp
    # (0.02 x range at the end) holds the swarm, so it gets near the minimum but not onto it.
    centre = np.array([1.5, -2.0, 0.25, 3.0])
    lower, upper = np.full(4, -5.0), np.full(4, 5.0)
    res = minimise(
        sphere(centre),
        lower,
        upper,
        SwarmSettings(particles=30, iterations=50),
        np.random.default_rng(0),
    )
    np.testing.assert_allclose(res.best_x, centre, atol=0.15)  # 1.5 % of the range


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rosenbrock_2d(seed):
    lower, upper = np.array([-2.0, -1.0]), np.array([2.0, 3.0])
    settings = SwarmSettings(particles=30, iterations=200, **CONSTRICTED)
    res = minimise(rosenbrock, lower, upper, settings, np.random.default_rng(seed))
    np.testing.assert_allclose(res.best_x, [1.0, 1.0], atol=2e-3)
    assert res.best_cost < 1e-6
    paper = minimise(
        rosenbrock,
        lower,
        upper,
        SwarmSettings(particles=30, iterations=200),
        np.random.default_rng(seed),
    )
    np.testing.assert_allclose(paper.best_x, [1.0, 1.0], atol=0.1)


def test_history_is_the_running_best():
    settings = SwarmSettings(particles=20, iterations=60)
    rec = Recorder(sphere(np.array([0.3, 0.7])))
    res = minimise(rec, np.zeros(2), np.ones(2), settings, np.random.default_rng(4))
    assert isinstance(res, SwarmResult)
    assert res.history.shape == (settings.iterations + 1,)
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.best_cost
    # The initial best is the best of the first swarm; every later entry the best seen so far.
    costs = [rec.f(x) for x in rec.calls]
    np.testing.assert_allclose(res.history, np.minimum.accumulate([c.min() for c in costs]))
    assert (
        res.evaluations
        == settings.particles * (settings.iterations + 1)
        == sum(map(len, rec.calls))
    )
    assert res.iterations == settings.iterations and not res.stopped_early
    assert all(x.shape == (settings.particles, 2) for x in rec.calls)


def test_same_seed_same_result_different_seed_different_result():
    lower, upper = np.full(3, -3.0), np.full(3, 3.0)
    settings = SwarmSettings(particles=15, iterations=25)
    f = sphere(np.array([0.5, -0.5, 1.0]))
    a = minimise(f, lower, upper, settings, np.random.default_rng(42))
    b = minimise(f, lower, upper, settings, np.random.default_rng(42))
    c = minimise(f, lower, upper, settings, np.random.default_rng(43))
    np.testing.assert_array_equal(a.best_x, b.best_x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.best_cost == b.best_cost
    assert not np.array_equal(a.best_x, c.best_x)
    assert not np.array_equal(a.history, c.history)


@pytest.mark.parametrize("clamp", [0.2, 1.0, 5.0])
def test_positions_never_leave_the_bounds(clamp):
    # The optimum sits in a corner outside the box, so the swarm keeps pushing on the bounds.
    lower, upper = np.array([-1.0, 0.0, 2.0]), np.array([1.0, 0.5, 2.1])
    rec = Recorder(sphere(np.array([10.0, -10.0, 10.0])))
    settings = SwarmSettings(particles=25, iterations=40, velocity_clamp=clamp)
    res = minimise(
        rec,
        lower,
        upper,
        settings,
        np.random.default_rng(5),
        initial=np.array([[5.0, 5.0, 5.0], [-5.0, -5.0, -5.0]]),
    )
    seen = np.concatenate(rec.calls)
    assert seen.shape == (25 * 41, 3)
    assert np.all(seen >= lower) and np.all(seen <= upper)
    # It ends on the nearest corner of the box.
    np.testing.assert_allclose(res.best_x, [1.0, 0.0, 2.1], atol=1e-9)


def test_should_stop_ends_early():
    calls = {"n": 0}

    def stop() -> bool:
        calls["n"] += 1
        return calls["n"] > 5

    rec = Recorder(sphere(np.zeros(2)))
    settings = SwarmSettings(particles=10, iterations=50)
    res = minimise(
        rec, -np.ones(2), np.ones(2), settings, np.random.default_rng(0), should_stop=stop
    )
    assert res.stopped_early
    assert res.iterations == 5
    assert len(rec.calls) == 6  # the initial swarm and five iterations
    assert res.evaluations == 60
    assert res.history.shape == (6,)
    assert res.best_cost == pytest.approx(min(rec.f(x).min() for x in rec.calls))


def test_should_stop_before_the_first_iteration():
    rec = Recorder(sphere(np.zeros(2)))
    res = minimise(
        rec,
        -np.ones(2),
        np.ones(2),
        SwarmSettings(particles=8, iterations=10),
        np.random.default_rng(0),
        should_stop=lambda: True,
    )
    assert res.stopped_early and res.iterations == 0 and len(rec.calls) == 1


def test_on_iteration_reports_every_step():
    seen: list[tuple[int, float]] = []
    settings = SwarmSettings(particles=10, iterations=12)
    res = minimise(
        sphere(np.zeros(2)),
        -np.ones(2),
        np.ones(2),
        settings,
        np.random.default_rng(2),
        on_iteration=lambda k, best: seen.append((k, best)),
    )
    assert [k for k, _ in seen] == list(range(1, 13))
    np.testing.assert_array_equal([b for _, b in seen], res.history[1:])


def test_perfect_initial_guess_costs_zero_at_iteration_zero():
    centre = np.array([0.123, -0.456, 0.789])
    rec = Recorder(sphere(centre))
    initial = np.vstack([centre, centre + 0.1])
    res = minimise(
        rec,
        np.full(3, -1.0),
        np.full(3, 1.0),
        SwarmSettings(particles=12, iterations=5),
        np.random.default_rng(9),
        initial=initial,
    )
    np.testing.assert_array_equal(rec.calls[0][:2], initial)
    assert res.history[0] == 0.0
    assert res.best_cost == 0.0
    np.testing.assert_array_equal(res.best_x, centre)


def test_initial_rows_are_clipped_and_truncated():
    rec = Recorder(sphere(np.zeros(2)))
    initial = np.array([[3.0, -3.0]] + [[0.1 * i, 0.0] for i in range(10)])
    minimise(
        rec,
        -np.ones(2),
        np.ones(2),
        SwarmSettings(particles=4, iterations=1),
        np.random.default_rng(0),
        initial=initial,
    )
    np.testing.assert_array_equal(rec.calls[0], [[1.0, -1.0], [0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
