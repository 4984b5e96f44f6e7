"""Separation in continuous time: caught between samples, closed form when clear, and not
judged across different time grids."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from verification.closed_forms import (
    A_R,
    A_T,
    SEP,
    V2_ARC,
    V2_PROFILE,
    V_MAX,
    Line,
    Profile,
    drive,
    failed_names,
    grid,
    make_plan,
    scenario,
    valid_plan,
)

from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.verification.judge import verify


def crossing(offset: float, dt: float = 0.05) -> tuple[Scenario, Plan, float]:
    """Two vehicles on parallel lanes ``offset`` apart, head-on, meeting mid-interval."""
    T = 6.05  # = 121 steps of 0.05 s: they meet at T/2, halfway between two samples
    L = T - V_MAX / A_T  # trapezoid duration is L / v + v / a
    prof = Profile(L, V_MAX, A_T)
    assert prof.T == pytest.approx(T)
    t = np.linspace(0.0, prof.T, 122)
    a = drive("a", Line((0.0, 0.0), 0.0, L), prof, t)
    b = drive("b", Line((L, offset), math.pi, L), prof, t)
    sc = Scenario.from_dict(
        {
            "name": "crossing",
            "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R},
            "min_separation": SEP,
            "vehicles": [
                {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [L, 0.0, 0.0]},
                {"id": "b", "start": [L, offset, math.pi], "goal": [0.0, offset, math.pi]},
            ],
        }
    )
    return sc, make_plan([a, b], name="crossing"), prof.T


def test_separation_between_samples_is_caught():
    sc, plan, T = crossing(offset=0.498)
    pa, pb = plan.vehicles[0].samples.positions, plan.vehicles[1].samples.positions
    sampled = np.min(np.hypot(*(pa - pb).T))
    # A sampled-only check would pass: at the nearest samples they are 0.05 m short of meeting.
    assert sampled == pytest.approx(math.hypot(0.498, 0.1 / 2), abs=1e-9)
    assert sampled > SEP
    report = verify(sc, plan)
    assert failed_names(report) == {"separation"}
    (chk,) = report.failed("separation")
    assert chk.vehicle == "a-b"
    assert chk.limit == SEP
    assert chk.time == pytest.approx(T / 2, abs=1e-9)
    a_max = math.hypot(A_T, A_R)
    assert chk.worst == pytest.approx(0.498 - 2 * a_max * 0.05**2 / 8, abs=1e-9)


def test_separation_closed_form_when_clear():
    sc, plan, T = crossing(offset=0.6)
    report = verify(sc, plan)
    assert report.ok, report.summary()
    m = report.metrics
    assert m["closest_approach"] == pytest.approx(math.hypot(0.6, 0.05), abs=1e-9)
    assert m["closest_approach_bound"] == pytest.approx(
        0.6 - 2 * math.hypot(A_T, A_R) * 0.05**2 / 8, abs=1e-9
    )
    assert m["closest_bound_time"] == pytest.approx(T / 2, abs=1e-9)


def test_vehicles_on_different_grids_cannot_be_separated():
    plan = valid_plan()
    t2 = grid(7.0, dt=0.02)
    v2 = drive("v2", V2_ARC, V2_PROFILE, t2)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert failed_names(report) == {"structure.time_grid", "separation"}
    assert report.failed("separation")[0].vehicle == "v2"
