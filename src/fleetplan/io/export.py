"""Exports of a plan for other tools: samples as CSV."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from fleetplan.model.result import Plan, atomic_write_text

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
    return atomic_write_text(path, plan_csv(plan))
