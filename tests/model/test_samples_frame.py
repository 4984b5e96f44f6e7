"""Plan.samples_frame(): every sample of every vehicle in one long-format pandas table."""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np
import pytest

import fleetplan
from fleetplan.model.result import SAMPLE_FIELDS, Plan
from fleetplan.model.scenario import Scenario

pandas = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def plan() -> Plan:
    from conftest import TINY_YAML

    sc = Scenario.from_text(TINY_YAML)
    result = fleetplan.plan(sc, seed=0, dt=0.1)
    report = fleetplan.verify(sc, result)
    assert result.feasible and report.ok, report
    return result


def test_one_row_per_vehicle_and_sample_in_plan_order(plan: Plan) -> None:
    frame = plan.samples_frame()
    assert list(frame.columns) == ["vehicle", *SAMPLE_FIELDS]
    assert len(frame) == sum(len(v.samples.t) for v in plan.vehicles)
    assert list(frame.index) == list(range(len(frame)))
    assert all(frame[name].dtype == np.float64 for name in SAMPLE_FIELDS)
    start = 0
    for vehicle in plan.vehicles:
        k = len(vehicle.samples.t)
        rows = frame.iloc[start : start + k]
        assert set(rows["vehicle"]) == {vehicle.id}
        for name in SAMPLE_FIELDS:  # the same float64 values, in the same order
            assert np.array_equal(rows[name].to_numpy(), getattr(vehicle.samples, name))
        start += k
    # Long format: a pivot gives back each vehicle's array.
    wide = frame.pivot(index="t", columns="vehicle", values="x")
    assert np.array_equal(wide["b"].to_numpy(), plan.vehicle("b").samples.x)


def test_a_plan_without_vehicles_is_an_empty_table(plan: Plan) -> None:
    frame = replace(plan, vehicles=()).samples_frame()
    assert list(frame.columns) == ["vehicle", *SAMPLE_FIELDS] and len(frame) == 0


def test_without_pandas_the_error_names_the_extra(
    plan: Plan, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"pip install 'fleetplan\[frame\]'"):
        plan.samples_frame()
