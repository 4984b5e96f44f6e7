"""Structure: one trajectory per vehicle, sound arrays, one uniform time grid, the makespan."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from verification.closed_forms import (
    failed_names,
    grid,
    replace_samples,
    scenario,
    valid_plan,
)

from fleetplan.verification.judge import verify


def test_missing_vehicle():
    plan = valid_plan()
    report = verify(scenario(), dataclasses.replace(plan, vehicles=plan.vehicles[:1]))
    assert failed_names(report) == {"structure.vehicles"}
    assert "v2" in report.failed("structure.vehicles")[0].message


def test_non_uniform_time_grid():
    t = grid(7.0)
    t[300] += 0.3 * (t[1] - t[0])  # positions re-sampled exactly at the shifted time
    report = verify(scenario(), valid_plan(t=t))
    assert failed_names(report) == {"structure.time_grid"}
    assert {c.vehicle for c in report.violations} == {"v1", "v2"}
    assert report.failed("structure.time_grid")[0].worst == pytest.approx(0.3, rel=1e-6)


def test_broken_arrays_and_makespan():
    plan = valid_plan()
    x = plan.vehicle("v2").samples.x.copy()
    x[5] = np.nan
    report = verify(scenario(), replace_samples(plan, "v2", x=x))
    assert failed_names(report) == {"structure.arrays"}
    report = verify(scenario(), dataclasses.replace(plan, makespan=plan.makespan + 0.5))
    assert failed_names(report) == {"structure.time_grid", "structure.makespan"}
