"""Independent verification of a plan, from its sampled positions alone.

The judge shares nothing with what it judges: this module imports only numpy, shapely,
:mod:`fleetplan.model.result` (data containers) and :mod:`fleetplan.model.scenario` (the problem statement).
Speeds, accelerations, curvature, separation and clearance are all re-derived from the sampled
``(t, x, y)`` of every vehicle; the reported ``heading``, ``v``, ``a_t`` and ``a_r`` arrays are only
compared against what is re-derived, never trusted.

Array conventions (samples first): one vehicle has ``K`` samples, times ``t`` of shape ``(K,)``,
positions ``p`` of shape ``(K, 2)``, step chords ``d = p[1:] - p[:-1]`` of shape ``(K-1, 2)`` with
steps ``h = t[1:] - t[:-1]`` ``(K-1,)``; quantities at interior samples have shape ``(K-2,)``.

Why finite differences can be trusted without a large tolerance
---------------------------------------------------------------
* A chord speed ``|p[k+1] - p[k]| / h`` is the norm of the *mean* velocity over the step, so it
  never exceeds the peak true speed.  The speed check uses chord speeds.
* The (non-uniform) second divided difference ``2 (d2/h2 - d1/h1) / (h1 + h2)`` is a
  hat-kernel weighted *average* of the true acceleration over ``[t[k-1], t[k+1]]``; by convexity of
  the norm it never exceeds the peak true ``|a|``.  At an acceleration switch (trapezoid corner)
  it blends the two sides, it does not overshoot.  So exactly sampled closed-form trajectories at
  their limits pass with zero tolerance.
* Splitting that average into tangential ``a_t = a . v_hat`` and radial ``a_r = |v_hat x a|``
  parts uses the central direction of motion.  With constant turn rate and constant body-frame
  acceleration the rotation of the frame across the window cancels by symmetry; only at a switch
  while turning does up to about ``|delta a| * omega * dt / 6`` leak from one component into the
  other, which ``rel_tol`` covers for ``omega * dt`` up to ~0.1 rad per step.
* Curvature is the Menger curvature of three consecutive samples, ``2 sin(theta) / |d1 + d2|``
  (``theta`` the turn between chords): exact on circular arcs, whereas ``|v x a| / |v|^3`` from
  central differences overshoots an arc by ``1 / cos^2(omega dt / 2)``.  Yaw rate is the chord
  turn ``theta`` over the time between chord midpoints, exact on arcs at constant speed.

Absolute tolerances (all documented at the constants below) only absorb float noise: the sampled
positions are assumed exact to ``pos_noise`` metres (default 1e-9 m), which bounds the noise of a
first difference by ``2 pos_noise / h`` and of a second difference by ``4 pos_noise / h^2``.

Continuous-time separation and clearance
----------------------------------------
Between two samples each vehicle is taken to move along the chord; the closest approach of the
relative chord motion is a closed form (a quadratic in the interval fraction).  A trajectory with
``|a| <= a_max`` deviates from its chord by at most ``a_max h^2 / 8``, so subtracting that bound
(``a_max = hypot(a_t_max, a_r_max)``) gives a guaranteed lower bound on the true distance, provided
the acceleration limits hold (which the acceleration checks verify).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from fleetplan.model.result import SAMPLE_FIELDS, Plan, VehicleTrajectory
from fleetplan.model.scenario import Circle, Limits, Scenario, Vehicle

__all__ = ["CHECK_NAMES", "Check", "VerifyReport", "verify"]

# --- tolerances that are not parameters of verify() -------------------------------------------
GRID_REL_TOL = 1e-9  # time grid: spacing, start, end and sharing, relative to dt (brief)
MAKESPAN_REL_TOL = 1e-9  # makespan == max finish_time, relative to max(1 s, makespan)
HEADING_POSE_TOL = 1e-6  # rad: reported heading at the first / last sample vs scenario pose
HEADING_JUMP_MAX = 0.5  # rad: largest heading change between consecutive moving samples
# Base tolerance between reported heading and the central-difference direction of motion. The
# true tangent and the central chord both lie inside the angle spanned by the two adjacent
# chords, so the chord turn at the sample is added on top of this base.
HEADING_DIRECTION_TOL = 0.02  # rad
MOVING_SPEED = 1e-3  # m/s: below this the direction of motion is not compared with the heading
# Curvature and yaw rate need a well-conditioned direction of motion: only above this fraction
# of v_max (position noise of 1e-9 m then moves a chord direction by < 1e-5 rad at dt = 0.01 s).
RELIABLE_SPEED_FRACTION = 0.05
REPORTED_V_REL = 0.02  # reported |v| may differ from the FD speed by 2 % of v_max ...
REPORTED_V_ABS = 1e-3  # ... plus 1e-3 m/s, plus the FD averaging bound a_max * h / 2
PATH_TOL = 1e-3  # m: largest distance from a sample to the reported Bezier path
PATH_JOIN_TOL = 1e-9  # m: position continuity of consecutive Bezier pieces
TANGENT_TOL = 1e-6  # rad: G1 continuity and departure / arrival along the pose heading
SAGITTA_TOL = 1e-6  # m: the dense polyline of a Bezier piece deviates from it by at most this
REVERSE_SPEED_TOL = 1e-3  # m/s: reported reverse speed tolerated when reversing is not allowed
_PAIR_BUDGET = 1_000_000  # (items x samples) per chunk: ~100 MB of temporaries at most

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
    "obstacle",
    "workspace",
)


# --- public containers ---------------------------------------------------------------------------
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
            "worst": _json_float(self.worst),
            "limit": _json_float(self.limit),
            "message": self.message,
            "time": None if self.time is None else _json_float(self.time),
        }


@dataclass(frozen=True)
class VerifyReport:
    """The outcome of :func:`verify`: every check made, and measured metrics."""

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
                f"{m.get('n_samples', 0)} samples, makespan {_fmt(m.get('makespan'))} s"
            ),
            (
                f"result: {'OK' if self.ok else 'FAILED'} "
                f"({len(bad)} of {len(self.checks)} checks failed)"
            ),
        ]
        for c in bad:
            where = f" [{c.vehicle}]" if c.vehicle else ""
            when = f" at t={c.time:.4f} s" if c.time is not None and math.isfinite(c.time) else ""
            lines.append(f"  FAIL {c.name}{where}{when}: {c.message}")
        if m.get("closest_pair") is not None:
            lines.append(
                f"closest approach {_fmt(m['closest_approach'])} m sampled "
                f"({m['closest_pair']} at t={_fmt(m['closest_time'])} s); continuous lower bound "
                f"{_fmt(m['closest_approach_bound'])} m ({m['closest_bound_pair']})"
            )
        if m.get("min_clearance_vehicle") is not None:
            lines.append(
                f"min obstacle clearance {_fmt(m['min_clearance'])} m "
                f"({m['min_clearance_vehicle']}, {m['min_clearance_obstacle']})"
            )
        if m.get("min_workspace_margin") is not None:
            lines.append(f"min workspace margin {_fmt(m['min_workspace_margin'])} m")
        for key, label, unit in (
            ("peak_speed", "peak speed", "m/s"),
            ("peak_a_t", "peak |a_t|", "m/s^2"),
            ("peak_a_r", "peak |a_r|", "m/s^2"),
        ):
            per_vehicle = m.get(key) or {}
            if per_vehicle:
                vid, value = max(per_vehicle.items(), key=lambda kv: _nan_low(kv[1]))
                lines.append(f"{label} {_fmt(value)} {unit} ({vid})")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "ok": self.ok,
            "checks": [c.to_dict() for c in self.checks],
            "violations": [c.to_dict() for c in self.violations],
            "metrics": _jsonable(self.metrics),
        }


# --- entry point ---------------------------------------------------------------------------------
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
    if isinstance(plan, dict):
        plan = Plan.from_dict(plan)
    if not isinstance(plan, Plan):
        raise TypeError(
            f"plan: expected fleetplan.model.result.Plan or dict, got {type(plan).__name__}"
        )
    for label, value in (("rel_tol", rel_tol), ("pos_tol", pos_tol), ("pos_noise", pos_noise)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{label}: expected a finite number >= 0, got {value!r}")
    tol = _Tol(rel=float(rel_tol), pos=float(pos_tol), noise=float(pos_noise))

    checks, tracks = _structure_checks(scenario, plan)
    metrics: dict[str, Any] = {
        "n_vehicles": len(plan.vehicles),
        "n_samples": int(tracks[0].t.size) if tracks else 0,
        "makespan": float(plan.makespan),
        "plan_feasible": bool(plan.feasible),
        "reported_min_separation": float(plan.min_separation),
    }
    per_vehicle: dict[str, dict[str, float]] = {}
    for track in tracks:
        vehicle = scenario.vehicles[track.index]
        limits = scenario.vehicle_limits(track.index)
        kin = _kinematics(track.t, track.p, limits.v_max)
        checks += _pose_checks(track, vehicle, limits, kin, tol)
        checks += _heading_checks(track, limits, kin, tol)
        dyn_checks, dyn_metrics = _dynamics_checks(track, limits, kin, tol)
        checks += dyn_checks
        path_checks, path_dev = _path_checks(track, vehicle, tol)
        checks += path_checks
        for key, value in {**dyn_metrics, "path_deviation": path_dev}.items():
            per_vehicle.setdefault(key, {})[track.id] = value
    metrics.update(per_vehicle)

    sep_checks, sep_metrics = _separation_checks(scenario, tracks, tol)
    checks += sep_checks
    metrics.update(sep_metrics)
    env_checks, env_metrics = _environment_checks(scenario, tracks, tol)
    checks += env_checks
    metrics.update(env_metrics)
    return VerifyReport(scenario=str(scenario.name), checks=tuple(checks), metrics=metrics)


# --- internals: data ------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Tol:
    rel: float  # relative slack on kinematic limits
    pos: float  # m, slack on positions and distances
    noise: float  # m, assumed float error of sample positions


@dataclass(frozen=True)
class _Track:
    """A structurally sound vehicle trajectory: finite arrays, ``K >= 2``, increasing ``t``."""

    index: int  # index of the vehicle in the scenario
    id: str
    traj: VehicleTrajectory
    t: np.ndarray  # (K,)
    p: np.ndarray  # (K, 2)


@dataclass(frozen=True)
class _Kinematics:
    """Finite-difference kinematics of one vehicle, derived from ``t`` and ``p`` only."""

    h: np.ndarray  # (K-1,) step durations, s
    d: np.ndarray  # (K-1, 2) step chords, m
    chord: np.ndarray  # (K-1,) chord lengths, m
    chord_speed: np.ndarray  # (K-1,) mean speed over each step, m/s
    t_mid: np.ndarray  # (K-1,) step mid-times, s
    velocity: np.ndarray  # (K, 2) central differences inside, one-sided at both ends, m/s
    speed: np.ndarray  # (K,) |velocity|, m/s
    accel: np.ndarray  # (K-2, 2) second divided differences at interior samples, m/s^2
    a_t: np.ndarray  # (K-2,) tangential acceleration a . v_hat, m/s^2
    a_r: np.ndarray  # (K-2,) radial acceleration |v_hat x a|, m/s^2
    turn: np.ndarray  # (K-2,) angle between consecutive chords, rad, in [0, pi]
    reversal: np.ndarray  # (K-2,) bool: consecutive chords point apart (cusp or rest)
    reliable: np.ndarray  # (K-2,) bool: direction of motion well conditioned (curvature, yaw)


def _kinematics(t: np.ndarray, p: np.ndarray, v_max: float) -> _Kinematics:
    """Finite differences of positions ``p`` ``(K, 2)`` on times ``t`` ``(K,)``."""
    h = np.diff(t)
    d = np.diff(p, axis=0)
    chord = _norm(d)
    velocity = np.empty_like(p)
    velocity[0] = d[0] / h[0]
    velocity[-1] = d[-1] / h[-1]
    d1, d2, h1, h2 = d[:-1], d[1:], h[:-1], h[1:]
    velocity[1:-1] = (d1 + d2) / (h1 + h2)[:, None]
    speed = _norm(velocity)
    accel = 2.0 * (d2 / h2[:, None] - d1 / h1[:, None]) / (h1 + h2)[:, None]
    dot = np.einsum("ij,ij->i", d1, d2)
    turn = np.arctan2(np.abs(_cross(d1, d2)), dot)
    # Chords pointing apart (dot <= 0) mean a cusp or rest: there the direction of motion is
    # undefined and the acceleration of a non-holonomic vehicle is along its body, so all of it
    # is counted as tangential.
    reversal = dot <= 0.0
    v_in, s_in = velocity[1:-1], speed[1:-1]
    split = (s_in > MOVING_SPEED) & ~reversal
    v_hat = v_in / np.where(split, s_in, 1.0)[:, None]
    a_t = np.where(split, np.einsum("ij,ij->i", accel, v_hat), _norm(accel))
    a_r = np.where(split, np.abs(_cross(v_hat, accel)), 0.0)
    reliable = (s_in > RELIABLE_SPEED_FRACTION * v_max) & ~reversal & (chord[:-1] > 0)
    reliable &= chord[1:] > 0
    return _Kinematics(
        h=h,
        d=d,
        chord=chord,
        chord_speed=chord / h,
        t_mid=0.5 * (t[:-1] + t[1:]),
        velocity=velocity,
        speed=speed,
        accel=accel,
        a_t=a_t,
        a_r=a_r,
        turn=turn,
        reversal=reversal,
        reliable=reliable,
    )


# --- internals: check helpers ---------------------------------------------------------------------
def _upper(
    name: str,
    vehicle: str | None,
    values: np.ndarray,
    limit: float,
    allowance: np.ndarray | float,
    times: np.ndarray,
    what: str,
    unit: str,
) -> Check:
    """``values <= limit + allowance`` everywhere (NaN fails); reports the worst excess."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return Check(name, vehicle, True, math.nan, limit, f"{what}: nothing to check", None)
    bound = limit + np.broadcast_to(np.asarray(allowance, dtype=float), values.shape)
    excess = np.where(np.isnan(values), np.inf, values - bound)
    k = int(np.argmax(excess))
    ok = bool(excess[k] <= 0.0)
    verdict = "within" if ok else "exceeds"
    msg = (
        f"{what} {_fmt(values[k])} {unit} {verdict} limit {_fmt(limit)} {unit} "
        f"(allowed up to {_fmt(bound[k])} {unit})"
    )
    return Check(name, vehicle, ok, float(values[k]), float(limit), msg, float(times[k]))


def _lower(
    name: str,
    vehicle: str | None,
    values: np.ndarray,
    limit: float,
    allowance: float,
    times: np.ndarray,
    what: str,
    unit: str,
) -> Check:
    """``values >= limit - allowance`` everywhere (NaN fails); reports the worst shortfall."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return Check(name, vehicle, True, math.nan, limit, f"{what}: nothing to check", None)
    short = np.where(np.isnan(values), np.inf, (limit - allowance) - values)
    k = int(np.argmax(short))
    ok = bool(short[k] <= 0.0)
    verdict = "meets" if ok else "is below"
    msg = (
        f"{what} {_fmt(values[k])} {unit} {verdict} the required {_fmt(limit)} {unit} "
        f"(tolerance {_fmt(allowance)} {unit})"
    )
    return Check(name, vehicle, ok, float(values[k]), float(limit), msg, float(times[k]))


def _verdict(
    name: str,
    vehicle: str | None,
    ok: bool,
    worst: float,
    limit: float,
    msg: str,
    time: float | None = None,
) -> Check:
    return Check(name, vehicle, bool(ok), float(worst), float(limit), msg, time)


# --- 1. structure ---------------------------------------------------------------------------------
def _structure_checks(sc: Scenario, plan: Plan) -> tuple[list[Check], list[_Track]]:
    """Ids, array shapes and finiteness, the shared uniform time grid, the makespan."""
    checks: list[Check] = []
    same_name = str(plan.scenario) == str(sc.name)
    checks.append(
        _verdict(
            "structure.scenario",
            None,
            same_name,
            0.0 if same_name else 1.0,
            0.0,
            f"plan is for scenario {plan.scenario!r}, scenario is {sc.name!r}",
        )
    )

    wanted = [str(v.id) for v in sc.vehicles]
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
    checks.append(
        _verdict(
            "structure.vehicles",
            None,
            not problems,
            len(missing) + len(extra) + len(dupes),
            0,
            "; ".join(problems) or f"one trajectory for each of the {len(wanted)} vehicles",
        )
    )

    dt = float(plan.dt)
    makespan = float(plan.makespan)
    grid_ok = math.isfinite(dt) and dt > 0 and math.isfinite(makespan)
    tracks: list[_Track] = []
    reference: np.ndarray | None = None
    by_id = {}
    for tr in plan.vehicles:
        by_id.setdefault(str(tr.id), tr)
    for index, vid in enumerate(wanted):
        traj = by_id.get(vid)
        if traj is None:
            continue
        arrays = {
            name: np.asarray(getattr(traj.samples, name), dtype=float) for name in SAMPLE_FIELDS
        }
        lengths = {name: a.size for name, a in arrays.items()}
        shapes_ok = all(a.ndim == 1 for a in arrays.values()) and len(set(lengths.values())) == 1
        finite = shapes_ok and all(bool(np.all(np.isfinite(a))) for a in arrays.values())
        K = lengths["t"]
        t = arrays["t"]
        increasing = finite and K >= 2 and bool(np.all(np.diff(t) > 0))
        sound = finite and increasing and math.isfinite(float(traj.finish_time))
        if not shapes_ok:
            msg = f"sample arrays differ in shape or length: {lengths}"
        elif not finite:
            bad = [n for n, a in arrays.items() if not np.all(np.isfinite(a))]
            msg = f"non-finite values in {bad}"
        elif K < 2:
            msg = f"{K} samples; at least 2 are needed"
        elif not increasing:
            msg = "sample times are not strictly increasing"
        elif not math.isfinite(float(traj.finish_time)):
            msg = "finish_time is not finite"
        else:
            msg = f"{K} finite samples in each of {len(arrays)} arrays"
        checks.append(_verdict("structure.arrays", vid, sound, 0.0 if sound else 1.0, 0.0, msg))
        if not sound:
            continue

        # Time-grid errors in units of dt: start at 0, uniform spacing dt, end at the makespan,
        # and the same grid as the first vehicle.
        if grid_ok:
            errors = {
                "start": abs(t[0]) / dt,
                "spacing": float(np.max(np.abs(np.diff(t) - dt))) / dt,
                "end": abs(t[-1] - makespan) / dt,
            }
            if reference is not None:
                errors["shared"] = (
                    float(np.max(np.abs(t - reference))) / dt
                    if t.size == reference.size
                    else np.inf
                )
            worst_key = max(errors, key=lambda key: errors[key])
            worst = errors[worst_key]
            ok = worst <= GRID_REL_TOL
            detail = ", ".join(f"{key} {_fmt(val)}" for key, val in errors.items())
            msg = f"time-grid errors in units of dt={_fmt(dt)} s: {detail} (limit {GRID_REL_TOL:g})"
            if not ok:
                msg = f"{worst_key} of the time grid is off; " + msg
        else:
            ok, worst, msg = False, math.inf, f"plan dt={dt!r} or makespan={makespan!r} is invalid"
        checks.append(_verdict("structure.time_grid", vid, ok, worst, GRID_REL_TOL, msg))
        if reference is None:
            reference = t
        tracks.append(
            _Track(index=index, id=vid, traj=traj, t=t, p=np.stack([arrays["x"], arrays["y"]], -1))
        )

    finishes = [float(tr.finish_time) for tr in plan.vehicles]
    if finishes and math.isfinite(makespan):
        latest = float(np.max(finishes))  # NaN propagates and fails the check
        err = abs(makespan - latest)
        lim = MAKESPAN_REL_TOL * max(1.0, abs(makespan))
        checks.append(
            _verdict(
                "structure.makespan",
                None,
                err <= lim,
                err,
                lim,
                f"makespan {_fmt(makespan)} s vs latest finish_time {_fmt(latest)} s",
            )
        )
    else:
        checks.append(
            _verdict(
                "structure.makespan", None, False, math.inf, 0.0, "no finish times or bad makespan"
            )
        )
    return checks, tracks


# --- 2. poses, rest and schedule ------------------------------------------------------------------
def _pose_checks(
    track: _Track, vehicle: Vehicle, limits: Limits, kin: _Kinematics, tol: _Tol
) -> list[Check]:
    """Start and goal pose at the first and last sample, at rest at both ends, the schedule."""
    vid, t, p = track.id, track.t, track.p
    heading = np.asarray(track.traj.samples.heading, dtype=float)
    start = np.asarray(vehicle.start, dtype=float)
    goal = np.asarray(vehicle.goal, dtype=float)
    out = []
    for label, k, pose in (("start", 0, start), ("goal", -1, goal)):
        dist = float(np.hypot(*(p[k] - pose[:2])))
        out.append(
            _upper(
                f"pose.{label}_position",
                vid,
                np.array([dist]),
                0.0,
                tol.pos,
                t[[k]],
                f"distance of the {'first' if k == 0 else 'last'} sample from the {label}",
                "m",
            )
        )
        err = abs(_wrap(heading[k] - pose[2]))
        out.append(
            _upper(
                f"pose.{label}_heading",
                vid,
                np.array([err]),
                0.0,
                HEADING_POSE_TOL,
                t[[k]],
                f"{label} heading error",
                "rad",
            )
        )
    # From rest a vehicle covers at most a_t_max h^2 / 2 in its first step (one that is already
    # moving covers ~ v0 h); the same holds backwards in time for the last step.
    for label, k in (("start", 0), ("goal", -1)):
        bound = 0.5 * limits.a_t_max * kin.h[k] ** 2
        out.append(
            _upper(
                f"rest.{label}",
                vid,
                kin.chord[[k]],
                bound,
                tol.rel * bound + tol.pos,
                kin.t_mid[[k]],
                f"displacement over the {'first' if k == 0 else 'last'} step",
                "m",
            )
        )
    # Before its departure a vehicle waits at its start; from its finish time on, at its goal.
    dep, fin = float(track.traj.departure), float(track.traj.finish_time)
    eps_t = GRID_REL_TOL * float(np.max(kin.h))
    waiting = t <= dep + eps_t
    done = t >= fin - eps_t
    off = np.concatenate([_norm(p[waiting] - start[:2]), _norm(p[done] - goal[:2])])
    times = np.concatenate([t[waiting], t[done]])
    out.append(
        _upper(
            "schedule",
            vid,
            off,
            0.0,
            tol.pos,
            times,
            f"distance from start before departure ({_fmt(dep)} s) / from goal after "
            f"finish_time ({_fmt(fin)} s)",
            "m",
        )
    )
    return out


# --- 2b. reported heading -------------------------------------------------------------------------
def _heading_checks(track: _Track, limits: Limits, kin: _Kinematics, tol: _Tol) -> list[Check]:
    """Reported heading along (forward) or against (reverse) the motion, and continuous."""
    vid, t = track.id, track.t
    s = track.traj.samples
    heading = np.asarray(s.heading, dtype=float)
    v_rep = np.asarray(s.v, dtype=float)
    K = t.size
    motion = np.arctan2(kin.velocity[:, 1], kin.velocity[:, 0])
    turn = _pad_ends(kin.turn, K)
    reversal = _pad_ends(kin.reversal, K, fill=False)
    moving = (kin.speed > MOVING_SPEED) & ~reversal
    err_fwd = np.abs(_wrap(heading - motion))
    err_rev = np.abs(_wrap(heading - motion - np.pi))
    # Where the reported speed is too small to trust its sign, either gear is accepted.
    v_sign_tol = REPORTED_V_REL * limits.v_max + REPORTED_V_ABS
    err = np.where(
        v_rep > v_sign_tol,
        err_fwd,
        np.where(v_rep < -v_sign_tol, err_rev, np.minimum(err_fwd, err_rev)),
    )
    out = [
        _upper(
            "heading.direction",
            vid,
            err[moving],
            0.0,
            HEADING_DIRECTION_TOL + turn[moving],
            t[moving],
            "angle between reported heading and direction of motion",
            "rad",
        )
    ]
    # Heading must be continuous (also across cusps) wherever the vehicle actually moves.
    # A jump is allowed as far as the motion itself turns over the neighbouring chords: a slow
    # vehicle on a tight (legal) curve turns a lot per sample. Where the chords reverse (a cusp)
    # the body must not turn with them, so no allowance there.
    rest_eps = 10.0 * tol.noise + 1e-12
    jumps = np.abs(_wrap(np.diff(heading)))
    step_moving = kin.chord > rest_eps
    d = np.diff(track.p, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    prev_ang = np.concatenate([ang[:1], ang[:-1]])
    next_ang = np.concatenate([ang[1:], ang[-1:]])
    motion_turn = np.abs(_wrap(next_ang - prev_ang))
    cusp_near = (np.abs(_wrap(ang - prev_ang)) > np.pi / 2) | (
        np.abs(_wrap(next_ang - ang)) > np.pi / 2
    )
    allowance = np.where(cusp_near | (kin.chord <= rest_eps), 0.0, motion_turn)
    out.append(
        _upper(
            "heading.continuity",
            vid,
            jumps[step_moving] - allowance[step_moving],
            HEADING_JUMP_MAX,
            0.0,
            kin.t_mid[step_moving],
            "heading change between consecutive samples",
            "rad",
        )
    )
    if not limits.allow_reverse:
        directions = [int(x) for x in track.traj.directions]
        reverse_speed = -v_rep
        chk = _upper(
            "reverse",
            vid,
            reverse_speed,
            0.0,
            REVERSE_SPEED_TOL,
            t,
            "reported reverse speed",
            "m/s",
        )
        if any(x < 0 for x in directions):
            chk = Check(
                "reverse",
                vid,
                False,
                chk.worst,
                0.0,
                f"reverse pieces {[i for i, x in enumerate(directions) if x < 0]} but "
                f"reversing is not allowed; {chk.message}",
                chk.time,
            )
        out.append(chk)
    return out


# --- 3. speeds and accelerations ------------------------------------------------------------------
def _dynamics_checks(
    track: _Track, limits: Limits, kin: _Kinematics, tol: _Tol
) -> tuple[list[Check], dict[str, float]]:
    """Speed, accelerations, friction ellipse, yaw rate, curvature; reported v vs derived."""
    vid, t = track.id, track.t
    t_in = t[1:-1]
    h_in = 0.5 * (kin.h[:-1] + kin.h[1:])  # (K-2,) time between the two chord midpoints
    v_noise = 2.0 * tol.noise / kin.h  # (K-1,)
    a_noise = 4.0 * tol.noise / np.minimum(kin.h[:-1], kin.h[1:]) ** 2  # (K-2,)
    rel = tol.rel
    out = [
        _upper(
            "speed",
            vid,
            kin.chord_speed,
            limits.v_max,
            rel * limits.v_max + v_noise,
            kin.t_mid,
            "mean speed over a step",
            "m/s",
        ),
        _upper(
            "accel.tangential",
            vid,
            np.abs(kin.a_t),
            limits.a_t_max,
            rel * limits.a_t_max + a_noise,
            t_in,
            "|a_t|",
            "m/s^2",
        ),
        _upper(
            "accel.radial",
            vid,
            kin.a_r,
            limits.a_r_max,
            rel * limits.a_r_max + a_noise,
            t_in,
            "|a_r|",
            "m/s^2",
        ),
    ]
    if limits.friction_ellipse:
        # eq. (24)-style friction ellipse; float noise is taken off each component first.
        at = np.maximum(np.abs(kin.a_t) - a_noise, 0.0) / limits.a_t_max
        ar = np.maximum(kin.a_r - a_noise, 0.0) / limits.a_r_max
        out.append(
            _upper(
                "accel.friction_ellipse",
                vid,
                at**2 + ar**2,
                1.0,
                (1.0 + rel) ** 2 - 1.0,
                t_in,
                "(a_t/a_t_max)^2 + (a_r/a_r_max)^2",
                "",
            )
        )

    ok_dir = kin.reliable
    d1, d2 = kin.d[:-1][ok_dir], kin.d[1:][ok_dir]
    c1, c2 = kin.chord[:-1][ok_dir], kin.chord[1:][ok_dir]
    theta = kin.turn[ok_dir]
    # A chord endpoint error of pos_noise turns a chord by up to 2 pos_noise / |d|.
    theta_noise = 2.0 * tol.noise * (1.0 / c1 + 1.0 / c2)
    span = _norm(d1 + d2)
    yaw_rate = theta / h_in[ok_dir]
    curvature = 2.0 * np.sin(theta) / span  # Menger curvature of three consecutive samples
    if limits.yaw_rate_max is not None:
        lim = float(limits.yaw_rate_max)
        out.append(
            _upper(
                "yaw_rate",
                vid,
                yaw_rate,
                lim,
                rel * lim + theta_noise / h_in[ok_dir],
                t_in[ok_dir],
                "yaw rate of the direction of motion",
                "rad/s",
            )
        )
    if limits.curvature_max is not None:
        lim = float(limits.curvature_max)
        noise = (2.0 * theta_noise + 4.0 * tol.noise * curvature) / span
        out.append(
            _upper(
                "curvature",
                vid,
                curvature,
                lim,
                rel * lim + noise,
                t_in[ok_dir],
                "path curvature",
                "1/m",
            )
        )

    # Reported arrays against the derived ones.  A central (or one-sided) difference is the mean
    # velocity over its window, which differs from the velocity at the sample by <= a_max h / 2.
    s = track.traj.samples
    a_max = math.hypot(limits.a_t_max, limits.a_r_max)
    v_err = np.abs(np.abs(np.asarray(s.v, dtype=float)) - kin.speed)
    allowance = a_max * float(np.max(kin.h)) / 2.0 + 2.0 * tol.noise / float(np.min(kin.h))
    out.append(
        _upper(
            "reported.v",
            vid,
            v_err,
            REPORTED_V_REL * limits.v_max + REPORTED_V_ABS,
            allowance,
            t,
            "| |reported v| - finite-difference speed |",
            "m/s",
        )
    )
    # Accelerations are only compared, not judged: the reported values are smoothed with the
    # [1, 2, 1] / 4 kernel that matches the averaging of a second difference; the derived ones
    # are projected on the reported body heading (a_t = dv/dt for the signed v).
    heading = np.asarray(s.heading, dtype=float)[1:-1]
    body = np.stack([np.cos(heading), np.sin(heading)], -1)
    a_t_body = np.einsum("ij,ij->i", kin.accel, body)
    a_r_body = np.abs(_cross(body, kin.accel))
    a_t_rep = _smooth121(np.asarray(s.a_t, dtype=float))
    a_r_rep = np.abs(_smooth121(np.asarray(s.a_r, dtype=float)))
    metrics = {
        "peak_speed": _peak(kin.chord_speed),
        "peak_a_t": _peak(np.abs(kin.a_t)),
        "peak_a_r": _peak(kin.a_r),
        "peak_yaw_rate": _peak(yaw_rate),
        "peak_curvature": _peak(curvature),
        "reported_v_error": _peak(v_err),
        "reported_a_t_error": _peak(np.abs(a_t_rep - a_t_body)),
        "reported_a_r_error": _peak(np.abs(a_r_rep - a_r_body)),
    }
    return out, metrics


# --- 4. the reported path -------------------------------------------------------------------------
def _path_checks(track: _Track, vehicle: Vehicle, tol: _Tol) -> tuple[list[Check], float]:
    """Samples on the Bezier path; pieces joined G1; path from start to goal pose."""
    vid, t, p = track.id, track.t, track.p
    seg = np.asarray(track.traj.segments, dtype=float)
    directions = np.asarray(track.traj.directions or [1] * len(seg), dtype=float)
    problems = []
    if seg.ndim != 3 or seg.shape[1:] != (4, 2) or seg.shape[0] == 0:
        problems.append(f"segments must have shape (n_pieces >= 1, 4, 2), got {seg.shape}")
    elif not np.all(np.isfinite(seg)):
        problems.append("segments contain non-finite control points")
    elif directions.shape != (seg.shape[0],) or not np.all(np.isin(directions, (-1.0, 1.0))):
        problems.append(f"directions must be one +1/-1 per piece, got {directions.tolist()}")
    out = [
        _verdict(
            "path.segments",
            vid,
            not problems,
            len(problems),
            0,
            problems[0] if problems else f"{seg.shape[0]} cubic Bezier pieces",
            None,
        )
    ]
    if problems:
        return out, math.nan

    polyline, sagitta = _bezier_polyline(seg)
    tree = shapely.STRtree(shapely.linestrings(polyline))
    _, dist = tree.query_nearest(shapely.points(p), return_distance=True, all_matches=False)
    out.append(
        _upper(
            "path.on_path",
            vid,
            dist,
            PATH_TOL,
            0.0,
            t,
            f"distance from a sample to the Bezier path (polyline sagitta <= {_fmt(sagitta)} m)",
            "m",
        )
    )
    gaps = _norm(seg[1:, 0] - seg[:-1, 3])
    out.append(
        _upper(
            "path.continuity",
            vid,
            gaps,
            0.0,
            PATH_JOIN_TOL,
            np.full(gaps.shape, np.nan),
            "gap between consecutive pieces",
            "m",
        )
    )
    t_start, t_end = _bezier_end_tangents(seg)  # (n, 2) each
    # At a gear change (directions flips) the path tangent reverses while the body heading is
    # continuous, so the joining tangents must be antiparallel there and parallel elsewhere.
    flip = directions[1:] != directions[:-1]
    nxt = np.where(flip[:, None], -t_start[1:], t_start[1:])
    kinks = _angle_between(t_end[:-1], nxt)
    out.append(
        _upper(
            "path.g1",
            vid,
            kinks,
            0.0,
            TANGENT_TOL,
            np.full(kinks.shape, np.nan),
            "tangent angle at a piece join (antiparallel expected at gear changes)",
            "rad",
        )
    )
    start = np.asarray(vehicle.start, dtype=float)
    goal = np.asarray(vehicle.goal, dtype=float)
    ends = np.array([np.hypot(*(seg[0, 0] - start[:2])), np.hypot(*(seg[-1, 3] - goal[:2]))])
    out.append(
        _upper(
            "path.endpoints",
            vid,
            ends,
            0.0,
            tol.pos,
            np.array([t[0], t[-1]]),
            "distance of the path ends from start / goal",
            "m",
        )
    )
    # A non-holonomic vehicle leaves along its start heading and arrives along its goal heading
    # (or against them when that piece is driven in reverse).
    want = np.array(
        [
            start[2] + (np.pi if directions[0] < 0 else 0.0),
            goal[2] + (np.pi if directions[-1] < 0 else 0.0),
        ]
    )
    have = np.arctan2([t_start[0, 1], t_end[-1, 1]], [t_start[0, 0], t_end[-1, 0]])
    out.append(
        _upper(
            "path.end_headings",
            vid,
            np.abs(_wrap(have - want)),
            0.0,
            TANGENT_TOL,
            np.array([t[0], t[-1]]),
            "path tangent vs start / goal heading",
            "rad",
        )
    )
    return out, float(np.max(dist))


def _bezier_polyline(seg: np.ndarray) -> tuple[np.ndarray, float]:
    """Dense polyline of cubic Bezier pieces ``seg`` ``(n, 4, 2)``.

    Returns its edges, shape ``(E, 2, 2)``, and the largest distance from an edge to its curve.
    With parameter step ``du`` the chord error of a piece is ``<= du^2 max|B''| / 8`` and
    ``max|B''| <= 6 max|P[i+2] - 2 P[i+1] + P[i]|``, so each piece gets enough points for
    ``SAGITTA_TOL`` (between 64 and 20000 points).
    """
    second = _norm(seg[:, 2:] - 2.0 * seg[:, 1:-1] + seg[:, :-2]).max(axis=1)  # (n,)
    counts = np.clip(np.ceil(np.sqrt(6.0 * second / (8.0 * SAGITTA_TOL))), 64, 20000).astype(int)
    edges = []
    for piece, m in zip(seg, counts):
        u = np.linspace(0.0, 1.0, m + 1)[:, None]
        w = 1.0 - u
        # Bernstein form of the cubic
        pts = w**3 * piece[0] + 3 * w**2 * u * piece[1] + 3 * w * u**2 * piece[2] + u**3 * piece[3]
        edges.append(np.stack([pts[:-1], pts[1:]], axis=1))
    sagitta = float(np.max(6.0 * second / (8.0 * counts.astype(float) ** 2)))
    return np.concatenate(edges), sagitta


def _bezier_end_tangents(seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent directions at ``u = 0`` and ``u = 1`` of pieces ``(n, 4, 2)``: two ``(n, 2)``.

    A zero-length handle makes the first derivative vanish; the tangent direction is then the
    limit direction, that of the next non-coincident control point.
    """
    scale = 1e-12 * max(1.0, float(np.max(np.abs(seg))))

    def first_nonzero(candidates: Sequence[np.ndarray]) -> np.ndarray:
        out = candidates[-1].copy()
        for cand in reversed(candidates[:-1]):
            out = np.where((_norm(cand) > scale)[:, None], cand, out)
        return out

    start = first_nonzero([seg[:, 1] - seg[:, 0], seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 0]])
    end = first_nonzero([seg[:, 3] - seg[:, 2], seg[:, 3] - seg[:, 1], seg[:, 3] - seg[:, 0]])
    return start, end


# --- 5. separation in continuous time -------------------------------------------------------------
def _separation_checks(
    sc: Scenario, tracks: list[_Track], tol: _Tol
) -> tuple[list[Check], dict[str, Any]]:
    """Pairwise separation over every interval, vectorised over (pairs x samples) in chunks."""
    checks: list[Check] = []
    metrics: dict[str, Any] = {
        "closest_approach": None,
        "closest_pair": None,
        "closest_time": None,
        "closest_approach_bound": None,
        "closest_bound_pair": None,
        "closest_bound_time": None,
        "min_separation_margin": None,
    }
    if not tracks:
        return checks, metrics
    ref = tracks[0].t
    dt_ref = float(np.min(np.diff(ref)))
    shared = [
        tr
        for tr in tracks
        if tr.t.size == ref.size and float(np.max(np.abs(tr.t - ref))) <= GRID_REL_TOL * dt_ref
    ]
    for tr in tracks:
        if tr not in shared:
            checks.append(
                _verdict(
                    "separation",
                    tr.id,
                    False,
                    math.nan,
                    math.nan,
                    f"not evaluated: time grid differs from that of {tracks[0].id}",
                )
            )
    n = len(shared)
    if n < 2:
        return checks, metrics
    t = ref
    h = np.diff(t)
    P = np.stack([tr.p for tr in shared])  # (n, K, 2)
    a_max = np.array([_a_max(sc.vehicle_limits(tr.index)) for tr in shared])
    dev = a_max / 8.0  # chord deviation bound per vehicle, times h^2
    ii, jj = np.triu_indices(n, 1)
    required = np.array(
        [float(sc.separation(shared[i].index, shared[j].index)) for i, j in zip(ii, jj)]
    )
    res = _closest_over_intervals(
        lambda idx: P[ii[idx]] - P[jj[idx]], ii.size, h, dev[ii] + dev[jj]
    )
    margin = res.bound - required
    bound_time = t[res.bound_k] + res.bound_s * h[res.bound_k]

    def pair_name(q: int) -> str:
        return f"{shared[ii[q]].id}-{shared[jj[q]].id}"

    failing = np.flatnonzero(margin < -tol.pos)
    for q in failing[np.argsort(margin[failing])]:
        checks.append(
            _verdict(
                "separation",
                pair_name(q),
                False,
                res.bound[q],
                required[q],
                f"continuous-time distance lower bound {_fmt(res.bound[q])} m below the required "
                f"{_fmt(required[q])} m (sampled closest {_fmt(res.sampled[q])} m at "
                f"t={_fmt(t[res.sampled_k[q]])} s)",
                float(bound_time[q]),
            )
        )
    if failing.size == 0:
        q = int(np.argmin(margin))
        checks.append(
            _verdict(
                "separation",
                pair_name(q),
                True,
                res.bound[q],
                required[q],
                f"all {ii.size} pairs separated; tightest pair lower bound {_fmt(res.bound[q])} m "
                f"vs required {_fmt(required[q])} m (tolerance {_fmt(tol.pos)} m)",
                float(bound_time[q]),
            )
        )
    qs = int(np.argmin(res.sampled))
    qb = int(np.argmin(res.bound))
    qm = int(np.argmin(margin))
    metrics.update(
        closest_approach=float(res.sampled[qs]),
        closest_pair=pair_name(qs),
        closest_time=float(t[res.sampled_k[qs]]),
        closest_approach_bound=float(res.bound[qb]),
        closest_bound_pair=pair_name(qb),
        closest_bound_time=float(bound_time[qb]),
        min_separation_margin=float(margin[qm]),
    )
    return checks, metrics


@dataclass(frozen=True)
class _Closest:
    """Per item (pair, or vehicle x obstacle): closest approach over all samples and intervals."""

    sampled: np.ndarray  # (n_items,) min distance at the samples, m
    sampled_k: np.ndarray  # (n_items,) index of that sample
    bound: np.ndarray  # (n_items,) min over intervals of chord distance minus deviation bound, m
    bound_k: np.ndarray  # (n_items,) interval index of that minimum
    bound_s: np.ndarray  # (n_items,) fraction of the interval in [0, 1] where it occurs


def _closest_over_intervals(
    relative: Callable[[np.ndarray], np.ndarray],
    n_items: int,
    h: np.ndarray,
    dev: np.ndarray,
) -> _Closest:
    """Closest approach of relative motions, linear between samples.

    ``relative(idx)`` returns the relative positions of items ``idx`` at every sample, shape
    ``(len(idx), K, 2)``; ``h`` ``(K-1,)`` are the steps and ``dev`` ``(n_items,)`` the
    chord-deviation coefficient subtracted as ``dev * h^2``.  Over an interval the relative
    position is ``D(s) = D0 + s E``, ``s`` in [0, 1], whose norm is smallest at
    ``s* = clip(-D0.E / E.E, 0, 1)``.  Items are processed in chunks of ``_PAIR_BUDGET`` elements.
    """
    K = h.size + 1
    step = max(1, _PAIR_BUDGET // K)
    sampled = np.empty(n_items)
    sampled_k = np.empty(n_items, dtype=int)
    bound = np.empty(n_items)
    bound_k = np.empty(n_items, dtype=int)
    bound_s = np.empty(n_items)
    for lo in range(0, n_items, step):
        idx = np.arange(lo, min(lo + step, n_items))
        rows = np.arange(idx.size)
        D = relative(idx)  # (c, K, 2)
        dist = _norm(D)  # (c, K)
        k = np.argmin(dist, axis=1)
        sampled[idx], sampled_k[idx] = dist[rows, k], k
        D0 = D[:, :-1]
        E = D[:, 1:] - D0  # (c, K-1, 2)
        ee = np.einsum("ckj,ckj->ck", E, E)
        de = np.einsum("ckj,ckj->ck", D0, E)
        s = np.clip(np.divide(-de, ee, out=np.zeros_like(ee), where=ee > 0), 0.0, 1.0)
        closest = _norm(D0 + E * s[..., None]) - dev[idx, None] * h[None, :] ** 2
        kb = np.argmin(closest, axis=1)
        bound[idx], bound_k[idx], bound_s[idx] = closest[rows, kb], kb, s[rows, kb]
    return _Closest(sampled, sampled_k, bound, bound_k, bound_s)


# --- 6. obstacles and workspace -------------------------------------------------------------------
def _environment_checks(
    sc: Scenario, tracks: list[_Track], tol: _Tol
) -> tuple[list[Check], dict[str, Any]]:
    """Every vehicle disc clear of every obstacle and inside the workspace, in continuous time."""
    checks: list[Check] = []
    metrics: dict[str, Any] = {
        "min_clearance": None,
        "min_clearance_vehicle": None,
        "min_clearance_obstacle": None,
        "min_workspace_margin": None,
    }
    obstacles = tuple(sc.obstacles or ())
    circles = [(i, o) for i, o in enumerate(obstacles) if isinstance(o, Circle)]
    others = [(i, o.shapely()) for i, o in enumerate(obstacles) if not isinstance(o, Circle)]
    centres = np.array([o.center for _, o in circles], dtype=float).reshape(-1, 2)
    radii = np.array([o.radius for _, o in circles], dtype=float)
    best: tuple[float, str, str] | None = None
    workspace_worst: float | None = None
    for tr in tracks:
        radius = float(sc.vehicles[tr.index].radius)
        dev = _a_max(sc.vehicle_limits(tr.index)) / 8.0
        h = np.diff(tr.t)
        # Candidates: (clearance, time, obstacle label) for the worst interval of each obstacle.
        cand: list[tuple[float, float, str]] = []
        if circles:
            res = _closest_over_intervals(
                lambda idx, p=tr.p: p[None, :, :] - centres[idx, None, :],
                len(circles),
                h,
                np.full(len(circles), dev),
            )
            clear = res.bound - radii - radius
            q = int(np.argmin(clear))
            cand.append(
                (
                    float(clear[q]),
                    float(tr.t[res.bound_k[q]] + res.bound_s[q] * h[res.bound_k[q]]),
                    f"obstacle {circles[q][0]} (circle)",
                )
            )
        if others:
            lines = shapely.linestrings(np.stack([tr.p[:-1], tr.p[1:]], axis=1))  # (K-1,)
            for i, geom in others:
                dist = shapely.distance(lines, geom)  # (K-1,)
                clear = dist - radius - dev * h**2
                k = int(np.argmin(clear))
                near = shapely.get_coordinates(shapely.shortest_line(lines[k], geom))[0]
                span = float(np.hypot(*(tr.p[k + 1] - tr.p[k])))
                frac = float(np.hypot(*(near - tr.p[k]))) / span if span > 0 else 0.0
                cand.append(
                    (
                        float(clear[k]),
                        float(tr.t[k] + frac * h[k]),
                        f"obstacle {i} ({type(obstacles[i]).__name__.lower()})",
                    )
                )
        if cand:
            clear, when, label = min(cand)
            ok = clear >= -tol.pos
            checks.append(
                _verdict(
                    "obstacle",
                    tr.id,
                    ok,
                    clear,
                    0.0,
                    f"clearance lower bound {_fmt(clear)} m from {label} "
                    f"({'clear' if ok else 'disc overlaps obstacle'}; tolerance {_fmt(tol.pos)} m)",
                    when,
                )
            )
            if best is None or clear < best[0]:
                best = (clear, tr.id, label)
        if sc.workspace is not None:
            xmin, ymin, xmax, ymax = (float(v) for v in sc.workspace)
            x, y = tr.p[:, 0], tr.p[:, 1]
            inside = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y]) - radius  # (K,)
            # The chord between two inside samples is inside (the box is convex); the motion
            # leaves the chord by at most dev h^2.
            margin = np.minimum(inside[:-1], inside[1:]) - dev * h**2
            k = int(np.argmin(margin))
            when = float(tr.t[k] if inside[k] <= inside[k + 1] else tr.t[k + 1])
            ok = bool(margin[k] >= -tol.pos)
            checks.append(
                _verdict(
                    "workspace",
                    tr.id,
                    ok,
                    float(margin[k]),
                    0.0,
                    f"smallest margin of the disc inside the workspace {_fmt(margin[k])} m "
                    f"({'inside' if ok else 'outside'}; tolerance {_fmt(tol.pos)} m)",
                    when,
                )
            )
            workspace_worst = (
                float(margin[k])
                if workspace_worst is None
                else min(workspace_worst, float(margin[k]))
            )
    if best is not None:
        metrics.update(
            min_clearance=best[0], min_clearance_vehicle=best[1], min_clearance_obstacle=best[2]
        )
    metrics["min_workspace_margin"] = workspace_worst
    return checks, metrics


# --- small numeric helpers ------------------------------------------------------------------------
def _norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of length 2: ``(..., 2) -> (...)``."""
    return np.hypot(a[..., 0], a[..., 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the planar cross product: ``(..., 2), (..., 2) -> (...)``."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unsigned angle in [0, pi] between vectors ``(..., 2)``; well conditioned near 0 and pi."""
    return np.arctan2(np.abs(_cross(a, b)), np.einsum("...j,...j->...", a, b))


def _wrap(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle difference mapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def _pad_ends(interior: np.ndarray, K: int, fill: Any = None) -> np.ndarray:
    """Extend a ``(K-2,)`` interior array to ``(K,)``: edge values, or ``fill`` if given."""
    if interior.size == 0:
        return np.full(K, 0 if fill is None else fill, dtype=interior.dtype)
    if fill is None:
        return np.concatenate([interior[:1], interior, interior[-1:]])
    return np.concatenate([[fill], interior, [fill]]).astype(interior.dtype)


def _smooth121(a: np.ndarray) -> np.ndarray:
    """``(K,) -> (K-2,)``: ``(a[k-1] + 2 a[k] + a[k+1]) / 4`` at interior samples."""
    return 0.25 * (a[:-2] + 2.0 * a[1:-1] + a[2:])


def _a_max(limits: Limits) -> float:
    """Largest acceleration magnitude the limits allow (conservative for the ellipse)."""
    return math.hypot(float(limits.a_t_max), float(limits.a_r_max))


def _peak(values: np.ndarray) -> float:
    return float(np.max(values)) if np.size(values) else math.nan


def _fmt(value: Any) -> str:
    if value is None:
        return "n/a"
    return f"{float(value):.6g}"


def _nan_low(value: float) -> float:
    return -math.inf if value is None or not math.isfinite(value) else value


def _json_float(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return _json_float(float(value))
    if isinstance(value, np.integer):
        return int(value)
    return value
