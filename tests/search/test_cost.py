"""The swarm's cost against planned vehicles (traffic): the broad phase over time windows
gives what the dense all-pairs check gives, keeps the chord-deviation band, and lets a parked
vehicle leave the picture."""

from __future__ import annotations

import numpy as np
import pytest

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario
from fleetplan.motion.profile import sample_grid_track
from fleetplan.search.cost import (
    CostSettings,
    FleetCost,
    Traffic,
    VehicleSpec,
    interval_min_distance,
)


def test_vehicle_spec_from_model_reads_the_vehicle_and_its_limits() -> None:
    sc = Scenario.from_dict(
        {
            "name": "spec",
            "limits": {"v_max": 2.0, "a_t_max": 1.0, "a_r_max": 1.5, "curvature_max": 0.5},
            "vehicles": [
                {"id": "a", "start": [0, 0, 0], "goal": [5, 0, 0], "radius": 0.3},
                {"id": "b", "start": [0, 2, 0], "goal": [5, 2, 0], "limits": {"v_max": 1.0}},
            ],
        }
    )
    a = VehicleSpec.from_model(sc.vehicles[0], sc.vehicle_limits(0))
    b = VehicleSpec.from_model(sc.vehicles[1], sc.vehicle_limits(1))
    assert (a.id, a.radius, a.v_max, a.curvature_max, a.yaw_rate_max) == (
        "a",
        0.3,
        2.0,
        0.5,
        np.inf,
    )
    assert (b.id, b.radius, b.v_max, b.a_t_max) == ("b", 0.0, 1.0, 1.0)
    assert a.a_bound == pytest.approx(np.hypot(1.0, 1.5))


def _dense_traffic_violation(fc: FleetCost, x: np.ndarray):
    """All (particle, planned vehicle, interval) triples, no broad phase: violation, closest
    (minus separation) and closest distance of each particle, as FleetCost accounts them."""
    ev = fc.evaluate(x)
    finish = ev.finish[np.isfinite(ev.finish)]
    horizon = max(float(finish.max()), fc.traffic.horizon)
    dt = fc.settings.dt_check
    k = int(np.ceil(horizon / dt)) + 2
    times = np.arange(k) * dt
    t = fc.profiles(x)[0]
    pos, e = sample_grid_track(t.profile, t.grid.points, t.grid.sagitta, times, t.delay, t.scale)
    others = fc.traffic.padded(k)  # (G, K, 2)
    te = fc.traffic.padded_deviation(k)  # (G, K)
    # Chord deviation in time, and each sample's deviation from the curve (the sagitta), the
    # larger of an interval's two ends.
    dev = fc.specs[0].a_bound * dt * dt / 8.0 + np.maximum(e[:, :-1], e[:, 1:])  # (P, K-1)
    tdev = fc.traffic.a_bound[:, None] * dt * dt / 8.0 + np.maximum(te[:, :-1], te[:, 1:])
    rel = pos[:, None] - others[None]  # (P, G, K, 2)
    dmin = interval_min_distance(rel) - dev[:, None, :] - tdev[None]  # (P, G, K-1)
    gap = dmin - fc.traffic.separation[0][None, :, None]
    deficit = np.clip(fc.settings.margin - gap, 0.0, None)
    violation = deficit.sum(axis=(1, 2)) * dt + deficit.max(axis=(1, 2))
    return violation, gap.min(axis=(1, 2)), dmin.min(axis=(1, 2))


def _separation_part(fc: FleetCost, x: np.ndarray) -> np.ndarray:
    """FleetCost's violation minus what the same vehicle scores without traffic (curvature,
    regularity, ...): the separation part, from the broad phase."""
    alone = FleetCost(fc.specs, fc.encodings, fc.separation, fc.obstacles, fc.settings)
    return fc.evaluate(x).violation - alone.evaluate(x).violation


def test_broad_phase_equals_dense_all_pairs() -> None:
    sc = Scenario.from_dict(generate("random", 4, seed=3))
    spec = VehicleSpec.from_model(sc.vehicles[0], sc.vehicle_limits(0))
    v = sc.vehicles[0]
    enc = VehicleEncoding.direct(np.array(v.start), np.array(v.goal)).with_timing(True, 2.0)
    rng = np.random.default_rng(0)
    dt, k = 0.02, 400
    t = np.arange(k) * dt
    mid = 0.5 * (np.array(v.start[:2]) + np.array(v.goal[:2]))
    tracks = []
    for _ in range(3):  # planned vehicles on straight lines across the free vehicle's chord
        ang = rng.uniform(0.0, 2.0 * np.pi)
        u = np.array([np.cos(ang), np.sin(ang)])
        centre = mid + rng.normal(0.0, 0.5, 2)
        frac = np.clip(t / (k * dt * rng.uniform(0.5, 1.0)), 0.0, 1.0)[:, None]
        tracks.append(centre - 3.0 * u + frac * 6.0 * u)
    traffic = Traffic(np.stack(tracks), np.full(3, spec.a_bound), np.full((1, 3), 0.6), dt)
    fc = FleetCost(
        [spec], [enc], np.zeros((1, 1)), ObstacleField(), CostSettings(dt_check=dt), traffic
    )
    x = rng.uniform(fc.lower, fc.upper, size=(40, fc.dim))
    ev = fc.evaluate(x)
    dense_violation, dense_closest, dense_min = _dense_traffic_violation(fc, x)
    assert np.any(dense_violation > 0) and np.any(dense_violation == 0)
    assert np.allclose(_separation_part(fc, x), dense_violation, rtol=1e-9, atol=1e-12)
    # Where a particle comes within the margin, the closest approach is the same too.
    near = dense_closest < fc.settings.margin
    assert near.any()
    assert np.allclose(ev.closest[near], dense_closest[near], rtol=0, atol=1e-12)
    assert np.allclose(ev.min_distance[near], dense_min[near], rtol=0, atol=1e-12)


def test_broad_phase_keeps_the_chord_deviation_band() -> None:
    """A vehicle drives straight along y = 0 from x = 0 to 4; a planned one stands at (2, 0.6102),
    separation 0.6, margin 0.01, dt 0.02 s, both with a_bound = hypot(2, 2). The boxes are 0.6102 m
    apart (> 0.61, skipped), but 0.6102 - 2 x 2.83 x 0.02^2 / 8 = 0.60992 < 0.61: the dense check
    gives a deficit of 8.6e-5 m, the broad phase none."""
    dt, k = 0.02, 400
    spec = VehicleSpec("free", 0.25, 2.0, 2.0, 2.0, False, np.inf, np.inf)
    enc = VehicleEncoding.direct(np.array([0.0, 0.0, 0.0]), np.array([4.0, 0.0, 0.0]))
    parked = np.broadcast_to(np.array([2.0, 0.6102]), (k, 2))[None].copy()
    traffic = Traffic(parked, np.array([spec.a_bound]), np.array([[0.6]]), dt)
    fc = FleetCost(
        [spec], [enc], np.zeros((1, 1)), ObstacleField(), CostSettings(dt_check=dt), traffic
    )
    x = np.array([[4.0 / 3.0, 4.0 / 3.0]])
    dense_violation, _, _ = _dense_traffic_violation(fc, x)
    assert dense_violation[0] > 0.0
    assert _separation_part(fc, x)[0] == pytest.approx(dense_violation[0], rel=1e-9)


def test_a_parked_vehicle_leaves_the_picture_at_until() -> None:
    """A vehicle parked at (10, 10) until sample 50 (t = 1 s), separation 1.5 m. A free vehicle
    starting 1.28 m from it is caught; one driving through its spot from (2, 10), which gets
    within 1.5 m of it only after t = 3 s, is not. (A parked vehicle once left by jumping 1e9 m
    away; the interval of the jump read as a drive across the map.)"""
    dt, k = 0.02, 400
    spec = VehicleSpec("free", 0.25, 2.0, 2.0, 2.0, False, np.inf, np.inf)
    for start, goal, caught in (
        ((8.8, 10.5, 0.0), (12.0, 10.5, 0.0), True),
        ((2.0, 10.0, 0.0), (14.0, 10.0, 0.0), False),
    ):
        traffic = Traffic(
            np.broadcast_to(np.array([10.0, 10.0]), (k, 2))[None].copy(),
            np.array([0.0]),
            np.array([[1.5]]),
            dt,
            until=np.array([50.0]),
        )
        enc = VehicleEncoding.direct(np.array(start), np.array(goal))
        fc = FleetCost(
            [spec], [enc], np.zeros((1, 1)), ObstacleField(), CostSettings(dt_check=dt), traffic
        )
        x = np.array([[1.0, 1.0]]) * (goal[0] - start[0]) / 3.0
        assert bool(fc.evaluate(x).feasible[0]) is not caught
        assert bool(_separation_part(fc, x)[0] > 0.0) is caught
