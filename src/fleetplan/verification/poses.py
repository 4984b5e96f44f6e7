"""Poses, rest and schedule: each vehicle at its start pose at the first sample and its goal pose
at the last, at rest at both ends, at its start before departure and its goal after finishing."""

from __future__ import annotations

import numpy as np

from fleetplan.model.scenario import Limits, Vehicle
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import GRID_REL_TOL, HEADING_POSE_TOL, Tol
from fleetplan.verification.tracks import Kinematics, Track
from fleetplan.verification.vectors import norm, wrap
from fleetplan.verification.verdicts import upper

__all__ = ["pose_checks"]


def pose_checks(
    track: Track, vehicle: Vehicle, limits: Limits, kin: Kinematics, tol: Tol
) -> list[Check]:
    """Start and goal pose at the first and last sample, at rest at both ends, the schedule."""
    start = np.asarray(vehicle.start, dtype=float)  # (3,) x, y, heading
    goal = np.asarray(vehicle.goal, dtype=float)
    out = []
    for label, k, pose in (("start", 0, start), ("goal", -1, goal)):
        out += _pose_at(track, label, k, pose, tol)
    out += [
        _rest_at(track, label, k, limits, kin, tol) for label, k in (("start", 0), ("goal", -1))
    ]
    out.append(_schedule_check(track, start, goal, kin, tol))
    return out


def _pose_at(track: Track, label: str, k: int, pose: np.ndarray, tol: Tol) -> list[Check]:
    """Position and reported heading of sample ``k`` against ``pose`` ``(3,)``."""
    vid, t = track.id, track.t
    heading = np.asarray(track.traj.samples.heading, dtype=float)
    dist = float(np.hypot(*(track.p[k] - pose[:2])))
    err = abs(wrap(heading[k] - pose[2]))
    return [
        upper(
            f"pose.{label}_position",
            vid,
            np.array([dist]),
            0.0,
            tol.pos,
            t[[k]],
            f"distance of the {'first' if k == 0 else 'last'} sample from the {label}",
            "m",
        ),
        upper(
            f"pose.{label}_heading",
            vid,
            np.array([err]),
            0.0,
            HEADING_POSE_TOL,
            t[[k]],
            f"{label} heading error",
            "rad",
        ),
    ]


def _rest_at(track: Track, label: str, k: int, limits: Limits, kin: Kinematics, tol: Tol) -> Check:
    """At rest at the end ``k`` (0 or -1): the end step no longer than from rest."""
    # From rest a vehicle covers at most a_t_max h^2 / 2 in its first step (one that is already
    # moving covers ~ v0 h); the same holds backwards in time for the last step.
    bound = 0.5 * limits.a_t_max * kin.h[k] ** 2
    return upper(
        f"rest.{label}",
        track.id,
        kin.chord[[k]],
        bound,
        tol.rel * bound + tol.pos,
        kin.t_mid[[k]],
        f"displacement over the {'first' if k == 0 else 'last'} step",
        "m",
    )


def _schedule_check(
    track: Track, start: np.ndarray, goal: np.ndarray, kin: Kinematics, tol: Tol
) -> Check:
    """Before its departure a vehicle waits at its start; from its finish time on, at its goal."""
    t, p = track.t, track.p
    dep, fin = float(track.traj.departure), float(track.traj.finish_time)
    eps_t = GRID_REL_TOL * float(np.max(kin.h))
    waiting = t <= dep + eps_t
    done = t >= fin - eps_t
    off = np.concatenate([norm(p[waiting] - start[:2]), norm(p[done] - goal[:2])])
    times = np.concatenate([t[waiting], t[done]])
    return upper(
        "schedule",
        track.id,
        off,
        0.0,
        tol.pos,
        times,
        f"distance from start before departure ({fmt(dep)} s) / from goal after "
        f"finish_time ({fmt(fin)} s)",
        "m",
    )
