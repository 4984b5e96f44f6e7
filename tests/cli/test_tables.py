"""The table ``fleetplan plan`` prints (:mod:`fleetplan.cli.tables`), on a hand-made plan whose
peaks and closest approach are known in closed form."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from rich.console import Console

from fleetplan.cli.tables import num, plan_table, violation_table
from fleetplan.model.result import Plan, Samples, VehicleTrajectory, Violation


@pytest.mark.parametrize(
    ("value", "text"),
    [(1.23456, "1.235"), (0, "0.000"), (math.nan, "-"), (math.inf, "-"), (None, "-"), ("x", "-")],
)
def test_cells(value: object, text: str) -> None:
    assert num(value) == text


def lanes_plan(n: int) -> Plan:
    """``n`` vehicles at constant 1 m/s on parallel lanes 2 m apart for 2 s."""
    t = np.linspace(0.0, 2.0, 21)
    vehicles = tuple(
        VehicleTrajectory(
            id=f"v{k}",
            finish_time=2.0,
            segments=np.zeros((1, 4, 2)),
            samples=Samples(t, t.copy(), np.full_like(t, 2.0 * k), 0 * t, 1 + 0 * t, 0 * t, 0 * t),
            path_length=2.0,
        )
        for k in range(n)
    )
    return Plan(
        scenario="lanes",
        feasible=True,
        makespan=2.0,
        min_separation=2.0,
        dt=0.1,
        vehicles=vehicles,
    )


def render(table: object) -> str:
    out = io.StringIO()
    Console(file=out, width=200, no_color=True).print(table)
    return out.getvalue()


def test_plan_table_rows() -> None:
    text = render(plan_table(lanes_plan(2)))
    assert "lanes: makespan 2.000 s, feasible" in text
    rows = [line for line in text.splitlines() if line.strip("│ ").startswith("v")]
    assert len(rows) == 2
    cells = [c.strip() for c in rows[0].strip("│").split("│")]
    # finish, alone (not planned: -), length, peak v, |a_t|, |a_r|, closest (the other lane)
    assert cells == ["v0", "2.000", "-", "2.000", "1.000", "0.000", "0.000", "2.000"]


def test_a_lone_vehicle_has_no_closest_approach() -> None:
    rows = [line for line in render(plan_table(lanes_plan(1))).splitlines() if "v0" in line]
    assert [c.strip() for c in rows[0].strip("│").split("│")][-1] == "-"


def test_violation_table() -> None:
    plan = lanes_plan(2)
    bad = Violation("separation", ("v0", "v1"), 1.0, (1.0, 1.0), 0.5, "too close")
    no_place = Violation("speed", ("v1",), math.nan, (math.nan, math.nan), 0.25, "too fast")
    text = render(violation_table(Plan(**{**plan.__dict__, "violations": (bad, no_place)})))
    assert "separation" in text and "v0, v1" in text and "(1.00, 1.00)" in text
    assert "too fast" in text and "0.25" in text
