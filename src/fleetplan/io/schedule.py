"""Plans as CL-CBS schedules: the layout CL-CBS writes its own solutions in.

The plan is read through its public fields only (``vehicles[k].samples``, ``makespan``,
``planner``), so this module needs no import of the model.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from fleetplan.io.atomic import atomic_write_text
from fleetplan.io.clcbs import yaw_from_heading

if TYPE_CHECKING:
    from fleetplan.model.result import Plan

__all__ = ["SCHEDULE_RATE_HZ", "export_schedule", "schedule_dict"]

#: Most samples per second kept by :func:`export_schedule`.
SCHEDULE_RATE_HZ = 10.0


def schedule_dict(plan: Plan, *, rate_hz: float = SCHEDULE_RATE_HZ) -> dict[str, Any]:
    """A plan in CL-CBS's output layout.

    ``statistics``: ``cost`` is the sum of the vehicles' finish times (s), ``makespan`` the
    plan's makespan (s), ``runtime`` the planner's wall time (s). ``schedule`` maps every vehicle
    id to its poses ``{x, y, yaw, t}`` with ``yaw = -heading`` (CL-CBS's clockwise yaw, in
    ``(-pi, pi]``), subsampled from the plan's time grid to at most ``rate_hz`` samples per
    second; the first and the last sample are always kept.
    """
    if not (_is_number(rate_hz) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz: must be a positive number, got {rate_hz!r}")
    schedule = {vehicle.id: _poses(vehicle.samples, 1.0 / rate_hz) for vehicle in plan.vehicles}
    runtime = plan.planner.get("wall_time_s", float("nan"))
    return {
        "statistics": {
            "cost": float(sum(v.finish_time for v in plan.vehicles)),
            "makespan": float(plan.makespan),
            "runtime": float(runtime) if _is_number(runtime) else float("nan"),
        },
        "schedule": schedule,
    }


def _poses(samples: Any, period_s: float) -> list[dict[str, float]]:
    """``{x, y, yaw, t}`` of one vehicle's samples (arrays of shape ``(K,)``), subsampled."""
    t = np.asarray(samples.t, dtype=float)
    index = subsample(t, period_s)
    yaw = yaw_from_heading(np.asarray(samples.heading, dtype=float)[index])
    return [
        {"x": float(x), "y": float(y), "yaw": float(w), "t": float(tk)}
        for x, y, w, tk in zip(
            np.asarray(samples.x, dtype=float)[index],
            np.asarray(samples.y, dtype=float)[index],
            np.atleast_1d(yaw),
            t[index],
        )
    ]


def export_schedule(
    plan: Plan, path: str | os.PathLike[str], *, rate_hz: float = SCHEDULE_RATE_HZ
) -> Path:
    """Write :func:`schedule_dict` of ``plan`` as YAML to ``path``, atomically; returns the path."""
    text = yaml.dump(
        schedule_dict(plan, rate_hz=rate_hz),
        Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
        sort_keys=False,
        default_flow_style=None,  # one {x, y, yaw, t} mapping per line, as CL-CBS writes them
        width=1000,
    )
    return atomic_write_text(path, text)


def subsample(t: np.ndarray, period_s: float) -> np.ndarray:
    """Indices of ``t`` (shape ``(K,)``, increasing) at least ``period_s`` apart, plus the last.

    The step is taken from the median sample spacing, so on the plan's uniform grid the kept
    samples are exactly ``ceil(period_s / dt)`` samples apart.
    """
    if t.size == 0:
        return np.zeros(0, dtype=int)
    if t.size == 1:
        return np.zeros(1, dtype=int)
    dt = float(np.median(np.diff(t)))
    step = max(1, math.ceil(period_s / dt - 1e-9)) if dt > 0 else 1
    index = np.arange(0, t.size, step)
    if index[-1] != t.size - 1:
        index = np.append(index, t.size - 1)
    return index


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
