"""How a check reaches its verdict from measured values, a limit and an allowance."""

from __future__ import annotations

import math

import numpy as np

from fleetplan.verification.verdicts import upper, verdict


def test_upper_reports_the_worst_excess_not_the_largest_value():
    # 1.0 is the largest value but has the larger allowance; 0.9 exceeds its bound by 0.4.
    chk = upper(
        "speed",
        "v1",
        np.array([1.0, 0.9]),
        0.5,
        np.array([1.0, 0.0]),
        np.array([0.0, 1.0]),
        "v",
        "m/s",
    )
    assert not chk.ok
    assert (chk.worst, chk.limit, chk.time) == (0.9, 0.5, 1.0)
    assert chk.message == "v 0.9 m/s exceeds limit 0.5 m/s (allowed up to 0.5 m/s)"


def test_upper_within_the_allowance_passes():
    chk = upper("speed", None, np.array([0.2, 0.55]), 0.5, 0.1, np.array([0.0, 1.0]), "v", "m/s")
    assert chk.ok
    assert (chk.worst, chk.time) == (0.55, 1.0)
    assert "within limit 0.5 m/s (allowed up to 0.6 m/s)" in chk.message


def test_upper_fails_on_nan_and_passes_when_empty():
    chk = upper(
        "speed", "v1", np.array([0.1, math.nan]), 0.5, 0.0, np.array([0.0, 1.0]), "v", "m/s"
    )
    assert not chk.ok
    assert math.isnan(chk.worst)
    assert chk.time == 1.0
    empty = upper("speed", "v1", np.array([]), 0.5, 0.0, np.array([]), "v", "m/s")
    assert empty.ok
    assert math.isnan(empty.worst)
    assert empty.time is None
    assert empty.message == "v: nothing to check"


def test_verdict_makes_plain_types():
    chk = verdict("separation", "a-b", np.bool_(True), np.float64(0.5), np.int64(1), "ok", 2.0)
    assert type(chk.ok) is bool
    assert type(chk.worst) is float
    assert type(chk.limit) is float
