"""Large fleets by prioritised planning: generated swap and crossing scenes, departure delays
and speed scales, the planning order of a generated scene, and ``fleetplan generate``.

Every plan made here goes through the independent verifier (:func:`fleetplan.verification.judge.verify`).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario
from fleetplan.planner import plan
from fleetplan.search.prioritized.order import priority_order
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


# -- planning order ----------------------------------------------------------------------------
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
