"""Large fleets: generated swap and crossing scenes, prioritised planning, departure delays and
speed scales, the priority order, the traffic broad phase, and ``fleetplan generate``.

Every plan made here goes through the independent verifier (:func:`fleetplan.verification.judge.verify`).
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario
from fleetplan.motion.profile import sample_grid_track
from fleetplan.planner import SearchContext, build_plan, plan, solo_optimum
from fleetplan.search.cost import (
    CostSettings,
    FleetCost,
    Traffic,
    VehicleSpec,
    interval_min_distance,
)
from fleetplan.search.prioritized import (
    _finish,
    _reorder,
    _repair,
    _traffic,
    mend,
    prioritized_search,
    priority_order,
)
from fleetplan.verification.judge import verify

RATIO_TARGET = 1.4

SCENES = {
    "swap-4": ("swap", 4),
    "swap-8": ("swap", 8),
    "crossing-10": ("crossing", 10),
}

#: Checks of the verifier that are about a vehicle's own limits and timing (not about others).
LIMIT_CHECKS = (
    "rest.start",
    "rest.goal",
    "schedule",
    "speed",
    "accel.tangential",
    "accel.radial",
    "accel.friction_ellipse",
    "yaw_rate",
    "curvature",
    "reported.v",
    "pose.start_position",
    "pose.goal_position",
)


@pytest.fixture(scope="module")
def scene_plans() -> dict[str, tuple[Scenario, object]]:
    """Default-settings plans (method auto) of the generated scenes, made once."""
    out = {}
    for name, (kind, n) in SCENES.items():
        sc = Scenario.from_dict(generate(kind, n))
        out[name] = (sc, plan(sc))
    return out


# -- generated scenes ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name",
    [
        "swap-4",
        "swap-8",
        "crossing-10",
    ],
)
def test_generated_scene_is_feasible_and_verified(scene_plans, name: str, record_property) -> None:
    sc, p = scene_plans[name]
    record_property("makespan_ratio", p.planner["makespan_ratio"])
    record_property("makespan_s", p.makespan)
    assert p.planner["method"] == "prioritized"  # auto: more than JOINT_MAX vehicles
    report = verify(sc, p)
    assert p.feasible, [v.message for v in p.violations]
    assert report.ok, report.summary()


@pytest.mark.parametrize(
    "name",
    [
        "swap-4",
        "swap-8",  # 1.399 (seed 0): it was 1.57, then 1.42, before the wider joint refinement
        "crossing-10",
    ],
)
def test_makespan_ratio_target(scene_plans, name: str, record_property) -> None:
    """Makespan over the largest time alone (a lower bound): at most 1.4 on a verified plan."""
    sc, p = scene_plans[name]
    ratio = p.planner["makespan_ratio"]
    record_property("makespan_ratio", ratio)
    print(f"{name}: makespan {p.makespan:.3f} s, ratio {ratio:.3f}, feasible {p.feasible}")
    assert ratio == pytest.approx(p.makespan / p.planner["lower_bound"], rel=1e-12)
    assert ratio >= 0.999  # nobody beats their own time alone
    report = verify(sc, p)
    assert p.feasible and report.ok, report.summary()
    assert ratio <= RATIO_TARGET


def test_prioritized_random_ten_vehicles() -> None:
    sc = Scenario.from_dict(generate("random", 10, seed=1))
    p = plan(sc, method="prioritized")
    assert p.planner["method"] == "prioritized"
    report = verify(sc, p)
    assert p.feasible, [v.message for v in p.violations]
    assert report.ok, report.summary()
    assert p.planner["makespan_ratio"] >= 0.999


# -- departure delays and speed scales -----------------------------------------------------------
@pytest.mark.parametrize("name", ["swap-8", "crossing-10"])
def test_departure_delay_and_speed_scale_keep_every_limit(scene_plans, name: str) -> None:
    sc, p = scene_plans[name]
    timed = [v for v in p.vehicles if v.departure > 1e-6 or v.speed_scale < 1.0 - 1e-6]
    assert timed, "expected at least one vehicle to wait or slow down"
    report = verify(sc, p)
    broken = [c for c in report.violations if c.name in LIMIT_CHECKS]
    assert not broken, report.summary()
    for v, veh in zip(p.vehicles, sc.vehicles):
        s = v.samples
        waiting = s.t < v.departure - 1e-9
        # Before its departure a vehicle stands still at its start.
        assert np.allclose(s.positions[waiting], veh.start[:2], atol=1e-9)
        # Chord speeds never exceed v_max x scale (a uniformly slower profile).
        speed = np.linalg.norm(np.diff(s.positions, axis=0), axis=-1) / np.diff(s.t)
        v_max = sc.vehicle_limits(sc.ids.index(v.id)).v_max
        assert float(speed.max()) <= v_max * v.speed_scale * (1 + 1e-6) + 1e-9
        # The finish time is the departure plus the (slowed) drive.
        assert v.finish_time >= v.departure


def test_mend_replans_only_the_named_vehicles_with_the_larger_margin() -> None:
    """After a final check's small miss the planner asks for more room and re-plans only the
    vehicles involved (:func:`mend`); the others keep their decision vectors, and the mended
    fleet is feasible in the search with the larger margin and verified."""
    sc = Scenario.from_dict(generate("random", 6, seed=4))
    ctx = SearchContext.build(sc, 0)
    solo_x, solo_time = solo_optimum(ctx)
    delay_max = float(max(np.max(solo_time), 1.0))
    ctx.encodings = [e.with_timing(True, delay_max) for e in ctx.encodings]
    xs = prioritized_search(ctx, [np.concatenate([x, [0.0, 1.0]]) for x in solo_x], solo_time)
    ctx.cost = replace(ctx.cost, margin=4.0 * ctx.cost.margin)
    new = mend(ctx, xs, [1, 3])
    assert new is not None
    for i in (0, 2, 4, 5):
        assert np.array_equal(new[i], xs[i])
    fc = ctx.fleet_cost(list(range(6)))
    assert bool(fc.evaluate(np.concatenate(new)[None]).feasible[0])
    assert verify(sc, build_plan(ctx, new, 0.01)).ok
    assert mend(ctx, xs, []) is None


def _corridor() -> tuple[Scenario, SearchContext, list[np.ndarray]]:
    """Two vehicles in a corridor, each goal on the other's way (see the swap test below): the
    scenario, a search context with timing, and each vehicle's solo path leaving at once."""
    sc = Scenario.from_dict(
        {
            "name": "mutual",
            "workspace": [0.0, -3.5, 24.0, 3.5],
            "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
            "min_separation": 3.0,
            "vehicles": [
                {"id": "a", "start": [1.5, 0.0, 0.0], "goal": [15.0, 0.0, 0.0], "radius": 1.0},
                {"id": "b", "start": [22.5, 0.0, np.pi], "goal": [9.0, 0.0, np.pi], "radius": 1.0},
            ],
        }
    )
    ctx = SearchContext.build(sc, 0)
    solo_x, solo_time = solo_optimum(ctx)
    delay_max = float(max(np.max(solo_time), 1.0))
    ctx.encodings = [e.with_timing(True, delay_max) for e in ctx.encodings]
    return sc, ctx, [np.concatenate([x, [0.0, 1.0]]) for x in solo_x]


def test_swap_lets_two_vehicles_parked_on_each_others_way_pass() -> None:
    """Two vehicles in a corridor too narrow to pass a parked disc (centres keep within 2.5 m
    of its axis, separation 3 m) but wide enough to pass each other moving, each goal on the
    other's way: whichever is planned first parks where the second must pass, so no priority
    order works. The repair's swap (:func:`fleetplan.search.prioritized._swap`) lets the failed one
    pass first and re-plans the other to arrive after it; the pair is then feasible and
    verified, and b departs late or drives slower to let a by."""
    sc, ctx, seeds = _corridor()
    # b planned first; a, against b parked at its goal, finds nothing feasible.
    fixed = {1: seeds[1].copy()}
    traffic = _traffic(ctx, [0], fixed, [], _finish(ctx, 1, fixed[1]))
    x, cost = ctx.run_swarm(ctx.fleet_cost([0], traffic), "a", seeds[0][None], ctx.swarm)
    assert cost >= 1e3
    fixed[0] = x
    assert _repair(ctx, fixed, [0], seeds, ctx.swarm, rescue=False) == []
    assert ctx.stages["swapped"] == 1
    xs = [fixed[0], fixed[1]]
    assert bool(ctx.fleet_cost([0, 1]).evaluate(np.concatenate(xs)[None]).feasible[0])
    assert fixed[1][-2] > 0.0 or fixed[1][-1] < 1.0
    report = verify(sc, build_plan(ctx, xs, 0.01))
    assert report.ok, report.summary()


def test_a_swap_that_failed_is_not_tried_again_for_the_same_pair(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The repair keeps the pairs whose swap failed: the next round's repair of the same
    vehicle skips them (the swap is forced to fail here; the corridor scenario above gives a
    vehicle with one vehicle in its way)."""
    from fleetplan.search import prioritized

    _, ctx, seeds = _corridor()
    tried: list[tuple[int, int]] = []

    def failing_swap(ctx, fixed, i, b, seeds, settings):  # type: ignore[no-untyped-def]
        tried.append((i, b))
        return False

    monkeypatch.setattr(prioritized, "_swap", failing_swap)
    fixed = {1: seeds[1].copy()}
    traffic = _traffic(ctx, [0], fixed, [], _finish(ctx, 1, fixed[1]))
    x, cost = ctx.run_swarm(ctx.fleet_cost([0], traffic), "a", seeds[0][None], ctx.swarm)
    assert cost >= 1e3
    fixed[0] = x
    failed: set[tuple[int, int]] = set()
    assert _repair(ctx, fixed, [0], seeds, ctx.swarm, rescue=False, failed_swaps=failed) == [0]
    assert tried == [(0, 1)] and failed == {(0, 1)}
    assert _repair(ctx, fixed, [0], seeds, ctx.swarm, rescue=False, failed_swaps=failed) == [0]
    assert tried == [(0, 1)]  # not again
    # Without the record (the default), every repair tries it.
    assert _repair(ctx, fixed, [0], seeds, ctx.swarm, rescue=False) == [0]
    assert tried == [(0, 1), (0, 1)]


# -- priority order -------------------------------------------------------------------------------
def test_priority_order_is_longest_alone_first() -> None:
    ids = ["a", "b", "c", "d", "e"]
    solo = np.array([3.0, 5.0, 3.0, 1.0, 5.0])
    order = priority_order(ids, solo)
    assert order == [1, 4, 0, 2, 3]  # 5 s (b, e by id), 3 s (a, c), then 1 s


def test_reorder_moves_a_failed_vehicle_just_before_what_blocked_it() -> None:
    order = [0, 1, 2, 3, 4]
    # Vehicle 3 met 1 (planned before it) and 4 (parked at its start, later): it goes just
    # before 1; the others keep their order.
    assert _reorder(order, [3], {3: [1, 4]}) == [0, 3, 1, 2, 4]
    # Nobody planned before it in its way (or no blockers known): to the front.
    assert _reorder(order, [2], {2: [4]}) == [2, 0, 1, 3, 4]
    assert _reorder(order, [4], {}) == [4, 0, 1, 2, 3]
    # Two failures, each placed in turn.
    assert _reorder(order, [2, 4], {2: [1], 4: [3]}) == [0, 2, 1, 4, 3]


def test_priority_order_of_a_generated_scene(scene_plans) -> None:
    sc, p = scene_plans["crossing-10"]
    bounds = p.planner["lower_bounds"]
    ids = list(sc.ids)
    solo = np.array([bounds[i] for i in ids])
    order = priority_order(ids, solo)
    assert sorted(order) == list(range(len(ids)))
    times = solo[order]
    assert np.all(np.diff(times) <= 0.0)
    for a, b in itertools.pairwise(order):
        if solo[a] == solo[b]:
            assert ids[a] < ids[b]


# -- broad phase against traffic ------------------------------------------------------------------
def _dense_traffic_violation(fc: FleetCost, x: np.ndarray):
    """All (particle, planned vehicle, interval) triples, no broad phase: violation, closest
    (minus separation) and closest distance of each particle, as FleetCost accounts them."""
    ev = fc.evaluate(x)
    finish = ev.finish[np.isfinite(ev.finish)]
    horizon = max(float(finish.max()), fc.traffic.horizon)
    dt = fc.settings.dt_check
    k = int(np.ceil(horizon / dt)) + 2
    times = np.arange(k) * dt
    grid, prof, delay, scale = fc.profiles(x)[0]
    pos, e = sample_grid_track(prof, grid.points, grid.sagitta, times, delay, scale)  # (P, K, 2)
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
    spec = VehicleSpec.from_scenario(sc, 0)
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


# -- fleetplan generate --------------------------------------------------------------------------
def test_generated_documents_load() -> None:
    for kind, n, opts in (("swap", 6, {}), ("crossing", 6, {}), ("random", 6, {"seed": 2})):
        sc = Scenario.from_dict(generate(kind, n, **opts))
        assert len(sc.vehicles) == n


@pytest.mark.parametrize(
    "kind",
    [
        "swap",
        "crossing",
        "random",
    ],
)
def test_cli_generate_writes_a_scenario_that_loads(kind: str, tmp_path: Path) -> None:
    from fleetplan.cli.app import main

    out = tmp_path / "f.yaml"
    code = main(["generate", kind, "-n", "6", "-o", str(out)])
    assert code == 0
    sc = Scenario.from_file(out)
    assert len(sc.vehicles) == 6
    assert sc.to_dict()["vehicles"] == Scenario.from_dict(generate(kind, 6)).to_dict()["vehicles"]
