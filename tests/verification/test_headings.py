"""The reported heading: along the motion, continuous (also across a cusp), reversing only
where allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from verification.closed_forms import (
    A_R,
    A_T,
    V_MAX,
    Profile,
    failed_names,
    grid,
    make_plan,
    replace_samples,
    scenario,
    valid_plan,
)

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.verification.judge import verify


def test_heading_glitch():
    plan = valid_plan()
    heading = plan.vehicle("v1").samples.heading.copy()
    heading[350] += 0.6
    report = verify(scenario(), replace_samples(plan, "v1", heading=heading))
    assert failed_names(report) == {"heading.continuity", "heading.direction"}
    assert report.failed("heading.continuity")[0].worst == pytest.approx(0.6)


def cusp_plan(report_motion_heading: bool = False) -> tuple[Plan, dict]:
    """Forward 1 m along x, stop, reverse 0.5 m: a cusp in the middle of a sampling interval."""
    fwd, back = Profile(1.0, V_MAX, A_T), Profile(0.5, V_MAX, A_T)
    t = grid(fwd.T + back.T)
    s1, v1, a1 = fwd(t)
    s2, v2, a2 = back(np.maximum(t - fwd.T, 0.0))
    rev = t > fwd.T
    x = np.where(rev, 1.0 - s2, s1)
    v = np.where(rev, -v2, v1)  # signed speed along the body
    a_t = np.where(rev, -a2, a1)
    heading = np.where(rev & report_motion_heading, np.pi, 0.0)
    if report_motion_heading:
        v = np.abs(v)
    samples = Samples(
        t=t, x=x, y=np.zeros_like(t), heading=heading, v=v, a_t=a_t, a_r=np.zeros_like(t)
    )
    seg = np.array(
        [
            [[0.0, 0.0], [1 / 3, 0.0], [2 / 3, 0.0], [1.0, 0.0]],
            [[1.0, 0.0], [5 / 6, 0.0], [2 / 3, 0.0], [0.5, 0.0]],
        ]
    )
    traj = VehicleTrajectory(
        id="c",
        finish_time=fwd.T + back.T,
        segments=seg,
        samples=samples,
        directions=(1, -1),
        path_length=1.5,
    )
    doc = {
        "name": "cusp",
        "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R, "allow_reverse": True},
        "vehicles": [{"id": "c", "start": [0.0, 0.0, 0.0], "goal": [0.5, 0.0, 0.0]}],
    }
    return make_plan([traj], name="cusp"), doc


def test_reverse_gear_cusp():
    plan, doc = cusp_plan()
    assert np.all(np.diff(plan.vehicles[0].samples.t) > 0)
    report = verify(Scenario.from_dict(doc), plan)
    assert report.ok, report.summary()
    # Reversing when the scenario forbids it.
    doc["limits"]["allow_reverse"] = False
    assert failed_names(verify(Scenario.from_dict(doc), plan)) == {"reverse"}


def test_heading_must_stay_continuous_across_a_cusp():
    # A planner that reports the direction of motion instead of the body heading: it flips by pi
    # at the cusp, and the final heading is wrong.
    plan, doc = cusp_plan(report_motion_heading=True)
    report = verify(Scenario.from_dict(doc), plan)
    assert failed_names(report) == {"heading.continuity", "pose.goal_heading"}
    assert report.failed("heading.continuity")[0].worst == pytest.approx(math.pi)
