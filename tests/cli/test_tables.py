"""The table ``fleetplan plan`` prints (:mod:`fleetplan.cli.tables`), on a hand-made plan whose
peaks and closest approach are known in closed form."""

from __future__ import annotations

import io
import math
import re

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


# -- nothing cut at 80 columns -------------------------------------------------------------------
LONG_ID = "northeast-forklift-" * 5 + "12345"  # 100 characters
LONG_NUMBER = 168098123.456789


def long_plan() -> Plan:
    plan = lanes_plan(2)
    first = plan.vehicles[0]
    wide = VehicleTrajectory(
        id=LONG_ID,
        finish_time=LONG_NUMBER,
        segments=first.segments,
        samples=first.samples,
        path_length=first.path_length,
    )
    return Plan(**{**plan.__dict__, "vehicles": (wide, plan.vehicles[1]), "makespan": LONG_NUMBER})


def printed(table: object, terminal: bool) -> str:
    from fleetplan.cli.inputs import PipeConsole
    from fleetplan.cli.tables import print_table

    out = io.StringIO()
    console = PipeConsole(file=out, width=80, force_terminal=terminal, no_color=True)
    print_table(console, table)  # type: ignore[arg-type]
    return re.sub(r"\x1b\[[0-9;]*m", "", out.getvalue())  # no styles: the text as seen


def test_not_a_terminal_keeps_ids_and_numbers_whole_on_one_line() -> None:
    assert len(LONG_ID) == 100
    text = printed(plan_table(long_plan()), terminal=False)
    assert LONG_ID in text and "168098123.457" in text
    row = next(line for line in text.splitlines() if LONG_ID in line)
    assert "168098123.457" in row and row.rstrip().endswith("│")
    assert "…" not in text


def test_a_terminal_folds_ids_and_never_cuts_a_number() -> None:
    text = printed(plan_table(long_plan()), terminal=True)
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "…" not in text and "168098123.457" in text
    # The id, folded over several lines of its column, is all there in order.
    column = [line.split("│")[1].strip() for line in text.splitlines() if line.startswith("│")]
    assert LONG_ID in "".join(column)


def test_violation_messages_and_numbers_are_never_cut() -> None:
    plan = long_plan()
    message = "the vehicles come within 0.123456 m of each other where 0.5 m is needed " * 2
    bad = Violation("separation", (LONG_ID, "v1"), 1234567.25, (123456.5, 7.0), 0.376544, message)
    table = violation_table(Plan(**{**plan.__dict__, "violations": (bad,)}))
    text = printed(table, terminal=False)
    assert message.strip() in text and LONG_ID in text and "(123456.50, 7.00)" in text
    folded = printed(table, terminal=True)
    assert "…" not in folded and "1234567.25" in folded and "(123456.50, 7.00)" in folded
