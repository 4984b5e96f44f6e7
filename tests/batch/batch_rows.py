"""Rows for the store tests: one with every column and awkward values."""

from __future__ import annotations

from typing import Any


def full_row(seed: int, **extra: Any) -> dict[str, Any]:
    """A row with every column, awkward values included (a comma, quotes, a newline)."""
    return {
        "instance": "set/a, with comma.yaml",
        "set": "set",
        "seed": seed,
        "setting": "planner.c0=0.5,planner.particles=9",
        "agents": 3,
        "feasible": True,
        "verified": False,
        "makespan": 0.1 + 0.2,  # 0.30000000000000004: repr keeps every bit
        "sum_of_finish_times": 1e-300,
        "plan_time_s": 12.5,
        "closest_approach": None,
        "error": 'said "no"\nthen stopped',
        "time_limit_s": 2.5,
        "fleetplan_version": "0.1.0",
        "kernels_compiled": True,
        "host": "node-1",
        "finished_at": "2026-12-16T19:47:25.123+00:00",
        **extra,
    }
