"""Start and goal poses, rest at both ends."""

from __future__ import annotations

import dataclasses
import math

import pytest
from verification.closed_forms import (
    A_T,
    V_MAX,
    Profile,
    failed_names,
    scenario,
    valid_plan,
)

from fleetplan.verification.judge import verify


def test_wrong_start_pose():
    vehicles = [
        {"id": "v1", "start": [-5.0, 0.05, 0.0], "goal": [0.0, 0.0, 0.0], "radius": 0.2},
        {"id": "v2", "start": [0.0, 3.0, 0.0], "goal": [0.0, 6.0, -math.pi], "radius": 0.2},
    ]  # v2's goal heading written as -pi: the same angle, must pass
    report = verify(scenario(vehicles=vehicles), valid_plan())
    assert failed_names(report) == {"pose.start_position", "path.endpoints", "schedule"}
    assert all(c.vehicle == "v1" for c in report.violations)
    assert report.failed("pose.start_position")[0].worst == pytest.approx(0.05)

    vehicles[0]["start"] = [-5.0, 0.0, 0.1]
    report = verify(scenario(vehicles=vehicles), valid_plan())
    assert failed_names(report) == {"pose.start_heading", "path.end_headings"}


def test_not_at_rest_at_start():
    rolling = Profile(5.0, V_MAX, A_T, v0=0.5)  # starts at 0.5 m/s
    report = verify(scenario(), valid_plan(v1_profile=rolling))
    assert failed_names(report) == {"rest.start"}
    assert report.failed("rest.start")[0].worst == pytest.approx(0.5 * 0.01, rel=0.02)


def test_moving_before_departure_breaks_the_schedule():
    # v1 accelerates from t = 0 but claims to leave at t = 2 s: at t = 2 it is a t^2 / 2 = 1 m out.
    plan = valid_plan()
    late = dataclasses.replace(plan.vehicle("v1"), departure=2.0)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(late, plan.vehicles[1])))
    assert failed_names(report) == {"schedule"}
    (chk,) = report.failed("schedule")
    assert chk.vehicle == "v1"
    assert chk.worst == pytest.approx(0.5 * A_T * 2.0**2, abs=1e-12)
    assert chk.time == pytest.approx(2.0)
