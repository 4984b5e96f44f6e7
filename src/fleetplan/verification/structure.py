"""Structure of a plan: the scenario it is for, one trajectory per vehicle, sound sample arrays,
one shared uniform time grid, and the makespan.  Sound trajectories become :class:`Track` s, the
only input of every later family of checks."""

from __future__ import annotations

import math

import numpy as np

from fleetplan.model.result import SAMPLE_FIELDS, Plan, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import GRID_REL_TOL, MAKESPAN_REL_TOL
from fleetplan.verification.tracks import Track
from fleetplan.verification.verdicts import verdict

__all__ = ["structure_checks"]


def structure_checks(sc: Scenario, plan: Plan) -> tuple[list[Check], list[Track]]:
    """Ids, array shapes and finiteness, the shared uniform time grid, the makespan.

    Returns the checks and the tracks of the sound trajectories, in scenario order.
    """
    wanted = [str(v.id) for v in sc.vehicles]
    checks = [_scenario_check(sc, plan), _vehicles_check(wanted, plan)]
    dt = float(plan.dt)
    makespan = float(plan.makespan)
    tracks: list[Track] = []
    by_id: dict[str, VehicleTrajectory] = {}
    for tr in plan.vehicles:
        by_id.setdefault(str(tr.id), tr)
    for index, vid in enumerate(wanted):
        traj = by_id.get(vid)
        if traj is None:
            continue
        check, arrays = _arrays_check(vid, traj)
        checks.append(check)
        if arrays is None:
            continue
        t = arrays["t"]
        reference = tracks[0].t if tracks else None
        checks.append(_time_grid_check(vid, t, dt, makespan, reference))
        p = np.stack([arrays["x"], arrays["y"]], -1)
        tracks.append(Track(index=index, id=vid, traj=traj, t=t, p=p))
    checks.append(_makespan_check(plan, makespan))
    return checks, tracks


def _scenario_check(sc: Scenario, plan: Plan) -> Check:
    same_name = str(plan.scenario) == str(sc.name)
    return verdict(
        "structure.scenario",
        None,
        same_name,
        0.0 if same_name else 1.0,
        0.0,
        f"plan is for scenario {plan.scenario!r}, scenario is {sc.name!r}",
    )


def _vehicles_check(wanted: list[str], plan: Plan) -> Check:
    """Exactly one trajectory for each vehicle id of the scenario, and no other."""
    given = [str(tr.id) for tr in plan.vehicles]
    missing = [i for i in wanted if i not in given]
    extra = sorted({i for i in given if i not in wanted})
    dupes = sorted({i for i in given if given.count(i) > 1})
    problems = []
    if missing:
        problems.append(f"missing {missing}")
    if extra:
        problems.append(f"unknown {extra}")
    if dupes:
        problems.append(f"more than one trajectory for {dupes}")
    return verdict(
        "structure.vehicles",
        None,
        not problems,
        len(missing) + len(extra) + len(dupes),
        0,
        "; ".join(problems) or f"one trajectory for each of the {len(wanted)} vehicles",
    )


def _arrays_check(vid: str, traj: VehicleTrajectory) -> tuple[Check, dict[str, np.ndarray] | None]:
    """Sample arrays 1-D, of one length ``K >= 2``, finite, with strictly increasing ``t``.

    Returns the check and the arrays ``(K,)`` by field name, or ``None`` when they are unsound.
    """
    arrays = {name: np.asarray(getattr(traj.samples, name), dtype=float) for name in SAMPLE_FIELDS}
    lengths = {name: a.size for name, a in arrays.items()}
    K = lengths["t"]
    if not (all(a.ndim == 1 for a in arrays.values()) and len(set(lengths.values())) == 1):
        msg = f"sample arrays differ in shape or length: {lengths}"
    elif not all(bool(np.all(np.isfinite(a))) for a in arrays.values()):
        bad = [n for n, a in arrays.items() if not np.all(np.isfinite(a))]
        msg = f"non-finite values in {bad}"
    elif K < 2:
        msg = f"{K} samples; at least 2 are needed"
    elif not bool(np.all(np.diff(arrays["t"]) > 0)):
        msg = "sample times are not strictly increasing"
    elif not math.isfinite(float(traj.finish_time)):
        msg = "finish_time is not finite"
    else:
        msg = f"{K} finite samples in each of {len(arrays)} arrays"
        return verdict("structure.arrays", vid, True, 0.0, 0.0, msg), arrays
    return verdict("structure.arrays", vid, False, 1.0, 0.0, msg), None


def _time_grid_check(
    vid: str, t: np.ndarray, dt: float, makespan: float, reference: np.ndarray | None
) -> Check:
    """``t`` ``(K,)`` starts at 0, steps by ``dt``, ends at the makespan, equals ``reference``.

    Errors are in units of ``dt``; ``reference`` is the grid of the first sound vehicle.
    """
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(makespan)):
        msg = f"plan dt={dt!r} or makespan={makespan!r} is invalid"
        return verdict("structure.time_grid", vid, False, math.inf, GRID_REL_TOL, msg)
    errors = {
        "start": abs(t[0]) / dt,
        "spacing": float(np.max(np.abs(np.diff(t) - dt))) / dt,
        "end": abs(t[-1] - makespan) / dt,
    }
    if reference is not None:
        errors["shared"] = (
            float(np.max(np.abs(t - reference))) / dt if t.size == reference.size else np.inf
        )
    worst_key = max(errors, key=lambda key: errors[key])
    worst = errors[worst_key]
    ok = worst <= GRID_REL_TOL
    detail = ", ".join(f"{key} {fmt(val)}" for key, val in errors.items())
    msg = f"time-grid errors in units of dt={fmt(dt)} s: {detail} (limit {GRID_REL_TOL:g})"
    if not ok:
        msg = f"{worst_key} of the time grid is off; " + msg
    return verdict("structure.time_grid", vid, ok, worst, GRID_REL_TOL, msg)


def _makespan_check(plan: Plan, makespan: float) -> Check:
    """The makespan equals the latest finish time (NaN propagates and fails)."""
    finishes = [float(tr.finish_time) for tr in plan.vehicles]
    if not (finishes and math.isfinite(makespan)):
        return verdict(
            "structure.makespan", None, False, math.inf, 0.0, "no finish times or bad makespan"
        )
    latest = float(np.max(finishes))
    err = abs(makespan - latest)
    lim = MAKESPAN_REL_TOL * max(1.0, abs(makespan))
    return verdict(
        "structure.makespan",
        None,
        err <= lim,
        err,
        lim,
        f"makespan {fmt(makespan)} s vs latest finish_time {fmt(latest)} s",
    )
