"""Obstacle clearance and the workspace, in continuous time."""

from __future__ import annotations

import math

import pytest
from verification.closed_forms import (
    A_R,
    A_T,
    R_ARC,
    failed_names,
    scenario,
    valid_plan,
)

from fleetplan.verification.judge import verify


@pytest.mark.parametrize(
    ("obstacle", "clearance"),
    [
        ({"circle": {"center": [-2.5, 0.5], "radius": 0.25}}, 0.05),
        ({"circle": {"center": [-2.5, 0.5], "radius": 0.35}}, -0.05),
        ({"polygon": [[-3.0, 0.25], [-2.0, 0.25], [-2.0, 0.6], [-3.0, 0.6]]}, 0.05),
        ({"polygon": [[-3.0, 0.15], [-2.0, 0.15], [-2.0, 0.6], [-3.0, 0.6]]}, -0.05),
    ],
)
def test_obstacle_clearance(obstacle, clearance):
    report = verify(scenario(obstacles=[obstacle]), valid_plan())
    chk = next(c for c in report.checks if c.name == "obstacle" and c.vehicle == "v1")
    chord_bound = math.hypot(A_T, A_R) * 0.01**2 / 8
    assert chk.worst == pytest.approx(clearance - chord_bound, abs=1e-9)
    assert report.metrics["min_clearance_vehicle"] == "v1"
    if clearance > 0:
        assert report.ok, report.summary()
    else:
        assert failed_names(report) == {"obstacle"}
        assert not chk.ok
    if "circle" in obstacle:
        # v1 passes x = -2.5 mid-cruise: 1 m of acceleration, then 1.5 m at 1 m/s.
        assert chk.time == pytest.approx(2.0 + 1.5, abs=0.01)


def test_workspace_left_between_start_and_goal():
    # v2's half circle bulges to x = 1.5 (+ radius 0.2) while its start and goal sit at x = 0.
    assert verify(scenario(workspace=[-6.0, -1.0, 2.0, 7.0]), valid_plan()).ok
    report = verify(scenario(workspace=[-6.0, -1.0, 1.6, 7.0]), valid_plan())
    assert failed_names(report) == {"workspace"}
    (chk,) = report.failed("workspace")
    assert chk.vehicle == "v2"
    # The nearest sample is within half a step (0.0033 rad) of x = 1.5: 1.5 (1 - cos) < 1e-5 m.
    assert chk.worst == pytest.approx(
        1.6 - 1.5 - 0.2 - math.hypot(A_T, A_R) * 0.01**2 / 8, abs=1e-5
    )
    # At x = 1.5 a quarter of the way round, 1.5 * pi / 2 = 2.36 m along: t = 2 + 1.36 s.
    assert chk.time == pytest.approx(2.0 + (R_ARC * math.pi / 2 - 1.0), abs=0.01)
