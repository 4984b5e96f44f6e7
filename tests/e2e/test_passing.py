"""Passing on two lanes with a turning radius (issue 19, defect 10).

Two vehicles drive opposite ways along lanes closer than their separation: neither can pass
by waiting, each has to swerve right. A swerve of a few tenths of a metre over several metres
bends far less than any turning radius here, so every scene must plan feasibly. Every plan
goes through the independent verifier (:func:`fleetplan.verify`), which also checks the
curvature limit and the separation from the samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import fleetplan

LIMITS = {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0}


def straight_time(length: float) -> float:
    """Time-optimal drive (s) along a straight line of ``length`` (m) from rest to rest: the
    trapezoid t = L / v_max + v_max / a_t_max (cruise reached when L >= v_max^2 / a_t_max)."""
    v, a = LIMITS["v_max"], LIMITS["a_t_max"]
    assert length >= v * v / a
    return length / v + v / a


def passing_scene(rng: np.random.Generator, k: int) -> tuple[dict[str, Any], float]:
    """A two-lane passing scene drawn from ``rng`` and its lane length (m).

    Lane gap 0.4-1.0 m, lanes 8-16 m, radius 0.2-0.4 m, curvature_max 0.3-0.6 1/m, and a
    separation 0.2-0.6 m above the gap (and above the two radii), so that passing needs a
    swerve; the two lanes are turned and moved by a random rigid motion.
    """
    gap = rng.uniform(0.4, 1.0)
    length = rng.uniform(8.0, 16.0)
    radius = rng.uniform(0.2, 0.4)
    kappa = rng.uniform(0.3, 0.6)
    sep = max(gap + rng.uniform(0.2, 0.6), 2.0 * radius + 0.05)
    turn = rng.uniform(-np.pi, np.pi)
    shift = rng.uniform(-5.0, 5.0, 2)
    c, s = np.cos(turn), np.sin(turn)

    def pose(x: float, y: float, heading: float) -> list[float]:
        wrapped = float(np.angle(np.exp(1j * (heading + turn))))
        return [float(shift[0] + c * x - s * y), float(shift[1] + s * x + c * y), wrapped]

    doc = {
        "name": f"passing-{k}",
        "limits": {**LIMITS, "curvature_max": float(kappa)},
        "min_separation": float(sep),
        "vehicles": [
            {"id": "a", "start": pose(0, 0, 0), "goal": pose(length, 0, 0), "radius": radius},
            {
                "id": "b",
                "start": pose(length, gap, np.pi),
                "goal": pose(0, gap, np.pi),
                "radius": radius,
            },
        ],
    }
    return doc, length


def _plan_and_check(doc: dict[str, Any], length: float) -> fleetplan.Plan:
    sc = fleetplan.Scenario.from_dict(doc)
    p = fleetplan.plan(sc, seed=0)
    assert p.feasible, [v.message for v in p.violations]
    assert fleetplan.verify(sc, p).ok
    assert p.closest_approach >= doc["min_separation"] - 1e-6
    # Both must swerve, so neither beats the straight drive; the swerve costs little.
    assert straight_time(length) - 1e-6 <= p.makespan <= 1.1 * straight_time(length)
    return p


def test_the_passing_manoeuvre_of_defect_10_plans() -> None:
    """12 m lanes 0.5 m apart, separation 1.0 m, radius 0.4 m, curvature_max 0.5 1/m (a 2 m
    turning radius): a swerve of 0.5 m between the two is easy."""
    doc = {
        "name": "passing",
        "limits": {**LIMITS, "curvature_max": 0.5},
        "min_separation": 1.0,
        "vehicles": [
            {"id": "a", "start": [0, 0, 0], "goal": [12, 0, 0], "radius": 0.4},
            {"id": "b", "start": [12, 0.5, np.pi], "goal": [0, 0.5, np.pi], "radius": 0.4},
        ],
    }
    p = _plan_and_check(doc, 12.0)
    # Where they pass (a, driving +x, overtakes b's x), their lanes are 1 m apart, not 0.5 m.
    a, b = p.vehicle("a").samples, p.vehicle("b").samples
    k = int(np.argmax(a.x >= b.x))
    assert abs(b.y[k] - a.y[k]) >= 1.0 - 0.05


SCENES = [passing_scene(np.random.default_rng([19, k]), k) for k in range(20)]


@pytest.mark.parametrize(("doc", "length"), SCENES, ids=[d["name"] for d, _ in SCENES])
def test_generated_two_lane_passing_scenes_plan(doc: dict[str, Any], length: float) -> None:
    _plan_and_check(doc, length)
