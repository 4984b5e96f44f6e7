"""The tables ``fleetplan plan`` prints: one row per vehicle, and the constraints a plan breaks.

No cell is ever cut short ("northe...", "168098..."): a column of numbers is never narrower
than its longest number (its header may wrap), ids and messages fold onto more lines in a
terminal, and :func:`print_table` prints a table that does not fit at the width it needs: its
full width when the output is not a terminal (a file or a pipe has no right edge, so every id
stays on one line there), its least width in a terminal (which then wraps the long lines rather
than rich cutting cells).
"""

from __future__ import annotations

import math

import numpy as np
from rich.console import Console
from rich.measure import Measurement
from rich.table import Table

from fleetplan.cli.inputs import PipeConsole
from fleetplan.model.result import Plan

__all__ = ["num", "plan_table", "print_table", "violation_table"]

#: A width no table reaches: to measure a table's natural width.
UNBOUNDED = 100_000
#: A vehicle column folds ids longer than this before the table grows past the console.
MIN_ID_WIDTH = 8

#: The headers break where they may wrap (rich never splits a word of a no-wrap column).
PLAN_COLUMNS = (
    "vehicle",
    "finish\ns",
    "alone\ns",
    "length\nm",
    "peak v\nm/s",
    "peak\n|a_t|",
    "peak\n|a_r|",
    "closest\nm",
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
    rows = []
    for v, closest in zip(plan.vehicles, _closest_approach(plan), strict=True):
        smp = v.samples
        rows.append(
            [
                v.id,
                num(v.finish_time),
                num(lb[v.id]) if v.id in lb else "-",
                num(v.path_length),
                num(np.abs(smp.v).max()),
                num(np.abs(smp.a_t).max()),
                num(np.abs(smp.a_r).max()),
                num(closest),
            ]
        )
    for k, col in enumerate(PLAN_COLUMNS):
        if col == "vehicle":
            _text_column(table, col, [r[0] for r in rows])
        else:
            _number_column(table, col, [r[k] for r in rows])
    for row in rows:
        table.add_row(*row)
    return table


def _number_column(table: Table, header: str, cells: list[str], justify: str = "right") -> None:
    """A column of numbers: no wrapping, and as wide as its longest number and header line."""
    longest = max([len(c) for c in cells] + [len(line) for line in header.splitlines()])
    table.add_column(header, justify=justify, no_wrap=True, min_width=longest)  # type: ignore[arg-type]


def _text_column(table: Table, header: str, cells: list[str]) -> None:
    """A column of ids or words: folds long ones, at least :data:`MIN_ID_WIDTH` wide if any
    cell needs it."""
    longest = max([len(c) for c in cells] + [len(header)])
    table.add_column(header, overflow="fold", min_width=min(longest, MIN_ID_WIDTH))


def print_table(console: Console, table: Table) -> None:
    """Print ``table`` on ``console``, wider than the console when it does not fit (see the
    module docstring)."""
    if console.is_terminal:  # the least width: every column at its min_width, plus the rules
        needed = sum(c.min_width or 1 for c in table.columns) + 3 * len(table.columns) + 1
    else:
        needed = Measurement.get(console, console.options.update_width(UNBOUNDED), table).maximum
    if needed <= console.width:
        console.print(table)
        return
    wide = PipeConsole(
        file=console.file,
        width=needed,
        highlight=False,
        soft_wrap=True,
        force_terminal=console.is_terminal,
        no_color=console.no_color,
    )
    wide.print(table)


def violation_table(plan: Plan) -> Table:
    """One row per broken constraint: kind, vehicles, when, where, by how much, what."""
    table = Table(title="[red]constraints broken")
    rows = []
    for v in plan.violations:
        where = (
            f"({v.position[0]:.2f}, {v.position[1]:.2f})" if math.isfinite(v.position[0]) else "-"
        )
        rows.append(
            [v.kind, ", ".join(v.vehicles), num(v.time, 2), where, f"{v.amount:.3g}", v.message]
        )
    for k, col in enumerate(("kind", "vehicles", "t s", "where (x, y) m", "by", "what")):
        if col in ("t s", "where (x, y) m", "by"):
            _number_column(table, col, [r[k] for r in rows], justify="left")
        else:
            _text_column(table, col, [r[k] for r in rows])
    for row in rows:
        table.add_row(*row)
    return table
