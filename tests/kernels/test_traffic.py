"""kernels.traffic.traffic_intervals against search.cost's numpy code (FleetCost with traffic)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from fleetplan import kernels
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.search import cost
from fleetplan.search.cost import CostSettings, FleetCost, Traffic, VehicleSpec

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


@pytest.mark.parametrize("seed", range(4))
def test_cost_against_traffic_agrees(
    monkeypatch: pytest.MonkeyPatch,
    both: Callable[..., tuple[Any, Any]],
    same: Callable[[Any, Any], None],
    seed: int,
) -> None:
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
        same(ev, ref)
        closest.append(ref.closest)
    assert np.any(np.concatenate(closest) < 0.0) and np.any(np.concatenate(closest) > 0.0)
