"""The compiled kernels (fleetplan.kernels) against the numpy code they replace.

Every function that dispatches to a kernel is called twice on the same random input, once with
the kernels and once with ``kernels.compiled`` returning None (the numpy path), and every
output field must agree. The formulas are the same in the same order; the tolerance covers the
matrix product's summation order in numpy's Bezier evaluation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.geometry.bezier import discretise
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.motion.profile import grid_profile, sample_grid_track
from fleetplan.search import cost
from fleetplan.search.cost import CostSettings, FleetCost, Traffic, VehicleSpec

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


def both(fn: Callable[[], Any]) -> tuple[Any, Any]:
    """``fn()`` with the compiled kernels, then on the numpy path."""
    fast = fn()
    with pytest.MonkeyPatch.context() as m:
        m.setattr(kernels, "compiled", lambda: None)
        slow = fn()
    return fast, slow


def assert_same(fast: Any, slow: Any) -> None:
    """Two results field by field (dataclasses, tuples or arrays): equal up to rounding."""
    if dataclasses.is_dataclass(fast):
        for f in dataclasses.fields(fast):
            assert_same(getattr(fast, f.name), getattr(slow, f.name))
        return
    if fast is None or slow is None:
        assert fast is None and slow is None
        return
    if isinstance(fast, tuple):
        assert len(fast) == len(slow)
        for a, b in zip(fast, slow):
            assert_same(a, b)
        return
    a, b = np.asarray(fast), np.asarray(slow)
    assert a.shape == b.shape
    if a.dtype.kind in "biu":
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def random_paths(rng: np.random.Generator, rows: int, pieces: int) -> np.ndarray:
    """Control points ``(rows, pieces, 4, 2)`` of chains joined end to start, some legs empty."""
    cp = rng.normal(0.0, 3.0, size=(rows, pieces, 4, 2))
    cp[:, 1:, 0] = cp[:, :-1, 3]
    empty = rng.random(rows) < 0.2
    cp[empty, 0, 1] = cp[empty, 0, 0]
    return cp


def test_the_kernels_are_used_unless_switched_off(monkeypatch: pytest.MonkeyPatch) -> None:
    assert kernels.compiled() is not None
    monkeypatch.setenv("FLEETPLAN_JIT", "0")
    kernels.compiled.cache_clear()
    try:
        assert kernels.compiled() is None
    finally:
        monkeypatch.delenv("FLEETPLAN_JIT")
        kernels.compiled.cache_clear()
    assert kernels.compiled() is not None


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(1, 6),
    pieces=st.integers(1, 4),
    nodes=st.integers(2, 24),
    extra=st.integers(0, 5),
    conservative=st.booleans(),
    yaw=st.booleans(),
)
def test_discretise_agrees(
    seed: int,
    rows: int,
    pieces: int,
    nodes: int,
    extra: int,
    conservative: bool,
    yaw: bool,
) -> None:
    rng = np.random.default_rng(seed)
    cp = random_paths(rng, rows, pieces).reshape(rows, 1, pieces, 4, 2)  # batch (rows, 1)
    dirs = rng.choice([-1, 1], size=pieces)
    fast, slow = both(
        lambda: discretise(
            cp, nodes, dirs, conservative=conservative, yaw=yaw, extra_samples=extra
        ),
    )
    assert_same(fast, slow)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 6), pieces=st.integers(1, 3))
def test_grid_profile_and_sampling_agree(seed: int, rows: int, pieces: int) -> None:
    rng = np.random.default_rng(seed)
    grid = discretise(random_paths(rng, rows, pieces), 12, rng.choice([-1, 1], size=pieces))
    v_max, a_t, a_r = (rng.uniform(0.5, 3.0, rows) for _ in range(3))
    yaw = np.where(rng.random(rows) < 0.5, np.inf, rng.uniform(0.5, 2.0, rows))
    kmax = rng.uniform(0.1, 2.0, rows)
    fast, slow = both(
        lambda: grid_profile(grid, v_max, a_t, a_r, yaw_rate_max=yaw, curvature_max=kmax),
    )
    assert_same(fast, slow)
    horizon = float(np.max(np.where(np.isfinite(slow.duration), slow.duration, 0.0)))
    times = np.arange(0.0, horizon + 2.0, 0.05)
    delay, scale = rng.uniform(0.0, 1.0, rows), rng.uniform(0.3, 1.0, rows)
    for sag in (grid.sagitta, None):
        assert_same(
            *both(
                lambda sag=sag: sample_grid_track(slow, grid.points, sag, times, delay, scale),
            )
        )


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 5), pieces=st.integers(1, 3))
def test_clearance_agrees(seed: int, rows: int, pieces: int) -> None:
    """Circles near the paths, some overlapping: with the hull broad phase and without."""
    rng = np.random.default_rng(seed)
    cp = random_paths(rng, rows, pieces)
    grid = discretise(cp, 10)
    on_path = grid.points.reshape(-1, 2)[rng.integers(0, rows * grid.s.shape[-1], 6)]
    centers = np.concatenate([on_path + rng.normal(0.0, 0.5, (6, 2)), rng.normal(0.0, 3.0, (6, 2))])
    field = ObstacleField(centers, rng.uniform(0.1, 1.5, 12), workspace=(-9, -9, 9, 9))
    radius = rng.uniform(0.1, 0.5, rows)
    for hull in (cp, None):
        fast, slow = both(
            lambda hull=hull: field.clearance(grid.points, radius, hull, bulge=grid.sagitta),
        )
        assert_same(fast, slow)
    assert np.any(slow.violation > 0)


@pytest.mark.parametrize("seed", range(4))
def test_cost_against_traffic_agrees(monkeypatch: pytest.MonkeyPatch, seed: int) -> None:
    """Whole swarm evaluations of a vehicle driving from (0, 0) to (6, 0) against one that
    crosses its line at x = 3 at t = 3 s and others parked near it that leave the picture at
    different times: finish, closest approach, violation, cost. The planned vehicles' cached
    samples grow with a longer horizon (full speed, then the slowest scale) and serve a shorter
    one again."""
    monkeypatch.setattr(cost, "TRAFFIC_BLOCK", 1)  # the cache grows to every longer horizon
    rng = np.random.default_rng(seed)
    dt, k = 0.02, 400
    spec = VehicleSpec("free", 0.3, 2.0, 1.0, 1.0, False, np.inf, np.inf)
    enc = VehicleEncoding.direct(np.array([0.0, 0.0, 0.0]), np.array([6.0, 0.0, 0.0]))
    enc = enc.with_timing(True, 2.0)
    t = np.arange(k) * dt
    crossing = np.stack([np.full(k, 3.0), -9.0 + 3.0 * t], axis=1)
    parked = [np.broadcast_to(rng.uniform([1.0, -2.0], [5.0, 2.0]), (k, 2)) for _ in range(3)]
    traffic = Traffic(
        np.stack([crossing, *parked]),
        np.full(4, spec.a_bound),
        np.full((1, 4), 1.2),
        dt,
        deviation=rng.uniform(0.0, 0.01, (4, k)),
        until=np.array([np.inf, 40.0, 100.0, 20.0]),
    )
    obstacles = ObstacleField(np.array([[3.0, 2.5], [1.0, -1.5]]), np.array([0.5, 0.4]))
    fc = FleetCost([spec], [enc], np.zeros((1, 1)), obstacles, CostSettings(dt_check=dt), traffic)
    x = rng.uniform(fc.lower, fc.upper, size=(60, fc.dim))
    fast = x.copy()
    fast[:, -1] = 1.0
    slow = x.copy()
    slow[:, -1] = fc.lower[-1]
    closest = []
    for batch in (fast, slow, fast):
        ev, ref = both(lambda batch=batch: fc.evaluate(batch))
        assert_same(ev, ref)
        closest.append(ref.closest)
    assert np.any(np.concatenate(closest) < 0.0) and np.any(np.concatenate(closest) > 0.0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60))
def test_router_segments_agree(seed: int, n: int) -> None:
    """The visibility graph's segment test against grown circles, some segments blocked."""
    from fleetplan.routing.via import Router

    rng = np.random.default_rng(seed)
    field = ObstacleField(rng.uniform(0.0, 20.0, (8, 2)), rng.uniform(0.5, 2.0, 8))
    router = Router(field, 0.5)
    a, b = rng.uniform(0.0, 20.0, (n, 2)), rng.uniform(0.0, 20.0, (n, 2))
    fast, slow = both(lambda: router.segments_free(a, b))
    assert_same(fast, slow)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 8), samples=st.integers(2, 30))
def test_car_route_collider_agrees(seed: int, rows: int, samples: int) -> None:
    """The car search's chord test against circles (carpath._Collider), some chords blocked."""
    from fleetplan.routing.car.carpath import _Collider

    rng = np.random.default_rng(seed)
    field = ObstacleField(rng.uniform(0.0, 10.0, (6, 2)), rng.uniform(0.2, 1.0, 6))
    collider = _Collider(field, 0.5, 0.01)
    points = np.cumsum(rng.normal(0.0, 0.4, (rows, samples, 2)), axis=1) + 5.0
    fast, slow = both(lambda: collider.free_chords(points))
    assert_same(fast, slow)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40))
def test_reeds_shepp_words_agree(seed: int, n: int) -> None:
    """All 44 Reeds-Shepp words (lengths and validity) to random goals, some exactly on the
    start's axis or with its heading, where the sign conditions are at their edge."""
    from fleetplan.routing.car.carpath import _rs_words

    rng = np.random.default_rng(seed)
    x, y, phi = rng.normal(0.0, 3.0, n), rng.normal(0.0, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    y[::3] = 0.0
    phi[::4] = 0.0
    fast, slow = both(lambda: _rs_words(x, y, phi))
    np.testing.assert_array_equal(fast[1], slow[1])
    np.testing.assert_allclose(
        np.where(slow[1][..., None], fast[0], 0.0),
        np.where(slow[1][..., None], slow[0], 0.0),
        rtol=1e-9,
        atol=1e-12,
    )
