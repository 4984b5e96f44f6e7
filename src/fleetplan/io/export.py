"""Exports of a plan for other tools: samples as CSV.

The plan is read through its public fields only, so this module needs no import of the model.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fleetplan.io.atomic import atomic_write_text

if TYPE_CHECKING:
    from fleetplan.model.result import Plan

__all__ = ["CSV_COLUMNS", "plan_csv", "write_csv"]

CSV_COLUMNS = ("vehicle", "t", "x", "y", "heading", "v", "a_t", "a_r")


def plan_csv(plan: Plan) -> str:
    """One row per vehicle and sample time: ``vehicle,t,x,y,heading,v,a_t,a_r`` (SI units)."""
    buf = io.StringIO()
    buf.write(",".join(CSV_COLUMNS) + "\n")
    for traj in plan.vehicles:
        s = traj.samples
        block = np.column_stack([s.t, s.x, s.y, s.heading, s.v, s.a_t, s.a_r])
        vid = traj.id.replace('"', '""')
        name = f'"{vid}"' if any(c in vid for c in ',"\n') else vid
        for row in block:
            buf.write(name + "," + ",".join(f"{x:.9g}" for x in row) + "\n")
    return buf.getvalue()


def write_csv(plan: Plan, path: str | os.PathLike[str]) -> Path:
    """Write :func:`plan_csv` of ``plan`` to ``path``, atomically; returns the path."""
    return atomic_write_text(path, plan_csv(plan))
