"""What the verifier returns: one :class:`Check` per verified property, gathered in a
:class:`VerifyReport` with the measured metrics; the check names and the JSON helpers."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["CHECK_NAMES", "Check", "VerifyReport", "fmt", "json_float", "jsonable"]

#: Every check name, in the order the checks are made.
CHECK_NAMES: tuple[str, ...] = (
    "structure.scenario",
    "structure.vehicles",
    "structure.arrays",
    "structure.time_grid",
    "structure.makespan",
    "pose.start_position",
    "pose.start_heading",
    "pose.goal_position",
    "pose.goal_heading",
    "rest.start",
    "rest.goal",
    "schedule",
    "heading.direction",
    "heading.continuity",
    "reverse",
    "speed",
    "accel.tangential",
    "accel.radial",
    "accel.friction_ellipse",
    "yaw_rate",
    "curvature",
    "reported.v",
    "path.segments",
    "path.on_path",
    "path.continuity",
    "path.g1",
    "path.endpoints",
    "path.end_headings",
    "separation",
    "separation.body",
    "obstacle",
    "workspace",
)

#: Per-vehicle peak metrics quoted by :meth:`VerifyReport.summary`: key, label, unit.
_PEAKS = (
    ("peak_speed", "peak speed", "m/s"),
    ("peak_a_t", "peak |a_t|", "m/s^2"),
    ("peak_a_r", "peak |a_r|", "m/s^2"),
)


@dataclass(frozen=True)
class Check:
    """One verified property.

    ``vehicle`` is a vehicle id, ``"v1-v2"`` for a pair, or ``None`` for the whole plan; ``worst``
    is the measured value at the worst sample (in the unit of ``limit``), ``time`` that sample's
    time in seconds (``None`` when not tied to a time).  The message states the comparison.
    """

    name: str
    vehicle: str | None
    ok: bool
    worst: float
    limit: float
    message: str
    time: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "vehicle": self.vehicle,
            "ok": bool(self.ok),
            "worst": json_float(self.worst),
            "limit": json_float(self.limit),
            "message": self.message,
            "time": None if self.time is None else json_float(self.time),
        }


@dataclass(frozen=True)
class VerifyReport:
    """The outcome of :func:`~fleetplan.verification.judge.verify`: every check made, and
    measured metrics."""

    scenario: str
    checks: tuple[Check, ...]
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def violations(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if not c.ok)

    def failed(self, name: str) -> tuple[Check, ...]:
        """The failed checks called ``name``."""
        return tuple(c for c in self.checks if c.name == name and not c.ok)

    def summary(self) -> str:
        """A multi-line, human-readable account: verdict, failures, then key metrics."""
        m = self.metrics
        bad = self.violations
        lines = [
            (
                f"verify {self.scenario!r}: {m.get('n_vehicles', 0)} vehicles, "
                f"{m.get('n_samples', 0)} samples, makespan {fmt(m.get('makespan'))} s"
            ),
            (
                f"result: {'OK' if self.ok else 'FAILED'} "
                f"({len(bad)} of {len(self.checks)} checks failed)"
            ),
        ]
        lines += [_failure_line(c) for c in bad]
        return "\n".join(lines + _metric_lines(m))

    def to_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "ok": self.ok,
            "checks": [c.to_dict() for c in self.checks],
            "violations": [c.to_dict() for c in self.violations],
            "metrics": jsonable(self.metrics),
        }


def _failure_line(c: Check) -> str:
    where = f" [{c.vehicle}]" if c.vehicle else ""
    when = f" at t={c.time:.4f} s" if c.time is not None and math.isfinite(c.time) else ""
    return f"  FAIL {c.name}{where}{when}: {c.message}"


def _metric_lines(m: dict[str, Any]) -> list[str]:
    """The summary's closing lines: closest approach, closest bodies, clearance, workspace
    margin, peaks."""
    lines = []
    if m.get("closest_pair") is not None:
        lines.append(
            f"closest approach {fmt(m['closest_approach'])} m sampled "
            f"({m['closest_pair']} at t={fmt(m['closest_time'])} s); continuous lower bound "
            f"{fmt(m['closest_approach_bound'])} m ({m['closest_bound_pair']})"
        )
    if m.get("closest_body_pair") is not None:
        lines.append(
            f"closest bodies: lower bound {fmt(m['closest_body_gap'])} m apart "
            f"({m['closest_body_pair']} at t={fmt(m['closest_body_time'])} s)"
        )
    elif m.get("closest_body_gap") is not None:
        lines.append(f"closest bodies: every pair over {fmt(m['closest_body_gap'])} m apart")
    if m.get("min_clearance_vehicle") is not None:
        lines.append(
            f"min obstacle clearance {fmt(m['min_clearance'])} m "
            f"({m['min_clearance_vehicle']}, {m['min_clearance_obstacle']})"
        )
    elif m.get("min_clearance") is not None:
        lines.append(f"min obstacle clearance: every body over {fmt(m['min_clearance'])} m")
    if m.get("min_workspace_margin") is not None:
        lines.append(f"min workspace margin {fmt(m['min_workspace_margin'])} m")
    for key, label, unit in _PEAKS:
        per_vehicle = m.get(key) or {}
        if per_vehicle:
            vid, value = max(per_vehicle.items(), key=lambda kv: _nan_low(kv[1]))
            lines.append(f"{label} {fmt(value)} {unit} ({vid})")
    return lines


def fmt(value: Any) -> str:
    """A number for a message: six significant digits, ``n/a`` for ``None``."""
    if value is None:
        return "n/a"
    return f"{float(value):.6g}"


def _nan_low(value: float) -> float:
    return -math.inf if value is None or not math.isfinite(value) else value


def json_float(value: float) -> float | None:
    """``value`` as a float, or ``None`` when it is not finite (JSON has no NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars made Python ones and non-finite floats made ``None``."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return json_float(float(value))
    if isinstance(value, np.integer):
        return int(value)
    return value
