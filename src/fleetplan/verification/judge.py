"""Independent verification of a plan, from its sampled positions alone.

The judge shares nothing with what it judges: this package imports only numpy, shapely,
:mod:`fleetplan.model.result` (data containers) and :mod:`fleetplan.model.scenario` (the problem
statement).  Speeds, accelerations, curvature, separation and clearance are all re-derived from
the sampled ``(t, x, y)`` of every vehicle; the reported ``v``, ``a_t`` and ``a_r`` arrays are
only compared against what is re-derived, never trusted.  The reported ``heading`` is the body's
orientation: it is checked against the direction of motion (:mod:`.headings`) and is what turns
a rectangular body (:mod:`.bodies`).

:func:`verify` runs one family of checks per module, in this order: :mod:`.structure`, then per
vehicle :mod:`.poses`, :mod:`.headings`, :mod:`.dynamics` (from the finite differences of
:mod:`.tracks`) and :mod:`.paths`, then :mod:`.separation` and :mod:`.environment` (both through
the continuous-time bounds of :mod:`.approach` for discs and :mod:`.bodies` for rectangles).
Absolute tolerances (:mod:`.tolerances`) only absorb float noise.
"""

from __future__ import annotations

import math
from typing import Any

from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.verification.dynamics import dynamics_checks
from fleetplan.verification.environment import environment_checks
from fleetplan.verification.headings import heading_checks
from fleetplan.verification.paths import path_checks
from fleetplan.verification.poses import pose_checks
from fleetplan.verification.report import CHECK_NAMES, Check, VerifyReport
from fleetplan.verification.separation import separation_checks
from fleetplan.verification.structure import structure_checks
from fleetplan.verification.tolerances import Tol
from fleetplan.verification.tracks import Track, kinematics

__all__ = ["CHECK_NAMES", "Check", "VerifyReport", "verify"]


def verify(
    scenario: Scenario,
    plan: Plan | dict[str, Any],
    *,
    rel_tol: float = 0.02,
    pos_tol: float = 1e-6,
    pos_noise: float = 1e-9,
) -> VerifyReport:
    """Check ``plan`` against ``scenario`` using the sampled positions as the truth.

    ``rel_tol`` is the relative slack on every kinematic limit (speed, accelerations, friction
    ellipse, yaw rate, curvature); ``pos_tol`` (m) the slack on poses, rest, separation, clearance
    and workspace; ``pos_noise`` (m) the assumed float error of the sample positions, which sets
    the absolute tolerances of finite differences (``2 pos_noise / h``, ``4 pos_noise / h^2``).
    ``plan`` may be a :class:`~fleetplan.model.result.Plan` or its JSON dict.
    """
    plan = _as_plan(plan)
    tol = _tolerances(rel_tol, pos_tol, pos_noise)
    checks, tracks = structure_checks(scenario, plan)
    metrics: dict[str, Any] = {
        "n_vehicles": len(plan.vehicles),
        "n_samples": int(tracks[0].t.size) if tracks else 0,
        "makespan": float(plan.makespan),
        "plan_feasible": bool(plan.feasible),
        "reported_min_separation": float(plan.min_separation),
    }
    per_vehicle: dict[str, dict[str, float]] = {}
    for track in tracks:
        checks += _vehicle_checks(scenario, track, tol, per_vehicle)
    metrics.update(per_vehicle)
    for family in (separation_checks, environment_checks):
        family_checks, family_metrics = family(scenario, tracks, tol)
        checks += family_checks
        metrics.update(family_metrics)
    return VerifyReport(scenario=str(scenario.name), checks=tuple(checks), metrics=metrics)


def _as_plan(plan: Plan | dict[str, Any]) -> Plan:
    if isinstance(plan, dict):
        plan = Plan.from_dict(plan)
    if not isinstance(plan, Plan):
        raise TypeError(
            f"plan: expected fleetplan.model.result.Plan or dict, got {type(plan).__name__}"
        )
    return plan


def _tolerances(rel_tol: float, pos_tol: float, pos_noise: float) -> Tol:
    for label, value in (("rel_tol", rel_tol), ("pos_tol", pos_tol), ("pos_noise", pos_noise)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{label}: expected a finite number >= 0, got {value!r}")
    return Tol(rel=float(rel_tol), pos=float(pos_tol), noise=float(pos_noise))


def _vehicle_checks(
    sc: Scenario, track: Track, tol: Tol, per_vehicle: dict[str, dict[str, float]]
) -> list[Check]:
    """Poses, headings, dynamics and path of one vehicle; its metrics go into ``per_vehicle``
    (metric name -> vehicle id -> value)."""
    vehicle = sc.vehicles[track.index]
    limits = sc.vehicle_limits(track.index)
    kin = kinematics(track.t, track.p, limits.v_max)
    checks = pose_checks(track, vehicle, limits, kin, tol)
    checks += heading_checks(track, limits, kin, tol)
    dyn_checks, dyn_metrics = dynamics_checks(track, limits, kin, tol)
    path_check_list, path_dev = path_checks(track, vehicle, tol)
    checks += dyn_checks + path_check_list
    for key, value in {**dyn_metrics, "path_deviation": path_dev}.items():
        per_vehicle.setdefault(key, {})[track.id] = value
    return checks
