"""The tables ``fleetplan plan`` prints: one row per vehicle, and the constraints a plan breaks."""

from __future__ import annotations

import math

import numpy as np
from rich.table import Table

from fleetplan.model.result import Plan

__all__ = ["num", "plan_table", "violation_table"]

PLAN_COLUMNS = (
    "vehicle",
    "finish s",
    "alone s",
    "length m",
    "peak v m/s",
    "peak |a_t|",
    "peak |a_r|",
    "closest m",
)


def num(value: object, digits: int = 3) -> str:
    """A table cell: ``-`` for a value that does not exist (NaN, or inf for a lone vehicle)."""
    try:
        value = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "-"
    if not math.isfinite(value):
        return "-"
    return f"{value:.{digits}f}"


def _closest_approach(plan: Plan) -> list[float]:
    """Per vehicle, the least centre distance (m) to any other over the whole plan (NaN alone)."""
    pos = np.stack([v.samples.positions for v in plan.vehicles])  # (V, K, 2)
    closest = []
    for i in range(len(plan.vehicles)):
        others = [j for j in range(len(plan.vehicles)) if j != i]
        closest.append(
            float(np.linalg.norm(pos[others] - pos[i][None], axis=-1).min())
            if others
            else float("nan")
        )
    return closest


def plan_table(plan: Plan) -> Table:
    """Finish time, time alone, length, peak speed and accelerations, closest approach."""
    lb = plan.planner.get("lower_bounds", {})
    table = Table(
        title=f"{plan.scenario}: makespan {num(plan.makespan)} s, "
        + ("[green]feasible[/]" if plan.feasible else "[red]NOT feasible[/]"),
    )
    for col in PLAN_COLUMNS:
        table.add_column(col, justify="right" if col != "vehicle" else "left")
    for v, closest in zip(plan.vehicles, _closest_approach(plan), strict=True):
        smp = v.samples
        table.add_row(
            v.id,
            num(v.finish_time),
            num(lb[v.id]) if v.id in lb else "-",
            num(v.path_length),
            num(np.abs(smp.v).max()),
            num(np.abs(smp.a_t).max()),
            num(np.abs(smp.a_r).max()),
            num(closest),
        )
    return table


def violation_table(plan: Plan) -> Table:
    """One row per broken constraint: kind, vehicles, when, where, by how much, what."""
    table = Table(title="[red]constraints broken")
    for col in ("kind", "vehicles", "t s", "where (x, y) m", "by", "what"):
        table.add_column(col)
    for v in plan.violations:
        where = (
            f"({v.position[0]:.2f}, {v.position[1]:.2f})" if math.isfinite(v.position[0]) else "-"
        )
        table.add_row(
            v.kind, ", ".join(v.vehicles), num(v.time, 2), where, f"{v.amount:.3g}", v.message
        )
    return table
