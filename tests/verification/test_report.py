"""The report: JSON round trip, summary, and the check names."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from verification.closed_forms import (
    scenario,
    valid_plan,
)

from fleetplan.verification.judge import verify
from fleetplan.verification.report import CHECK_NAMES, Check, VerifyReport, jsonable


def test_report_round_trip_and_summary():
    plan = valid_plan()
    from_dict = verify(scenario(), plan.to_dict())
    assert from_dict.ok
    text = json.dumps(from_dict.to_dict())  # JSON-safe: no NaN, no numpy types
    assert '"ok": true' in text
    assert "OK" in from_dict.summary()
    with pytest.raises(ValueError, match="rel_tol"):
        verify(scenario(), plan, rel_tol=-1.0)


def test_check_and_metrics_are_json_safe():
    chk = Check("speed", "v1", False, math.nan, 1.0, "m", math.inf)
    assert chk.to_dict() == {
        "name": "speed",
        "vehicle": "v1",
        "ok": False,
        "worst": None,
        "limit": 1.0,
        "message": "m",
        "time": None,
    }
    value = jsonable({"a": (np.float64(0.5), np.int64(3)), 2: [math.nan, {"b": np.float32(2.0)}]})
    assert value == {"a": [0.5, 3], "2": [None, {"b": 2.0}]}
    assert type(value["a"][1]) is int


def test_summary_names_each_failure_with_vehicle_and_time():
    checks = (
        Check("speed", "v1", True, 0.9, 1.0, "fine", 1.0),
        Check("separation", "v1-v2", False, 0.3, 0.5, "too close", 2.5),
        Check("structure.makespan", None, False, 1.0, 0.0, "bad", None),
    )
    report = VerifyReport("s", checks, {"n_vehicles": 2, "peak_speed": {"v1": 0.9, "v2": math.nan}})
    assert not report.ok
    assert report.violations == checks[1:]
    assert report.failed("separation") == checks[1:2]
    lines = report.summary().splitlines()
    assert lines[1] == "result: FAILED (2 of 3 checks failed)"
    assert lines[2] == "  FAIL separation [v1-v2] at t=2.5000 s: too close"
    assert lines[3] == "  FAIL structure.makespan: bad"
    assert lines[4] == "peak speed 0.9 m/s (v1)"  # NaN never wins the peak


def test_check_names_are_unique():
    assert len(set(CHECK_NAMES)) == len(CHECK_NAMES)
