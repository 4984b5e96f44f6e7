"""Speeds and accelerations from the samples: speed, tangential and radial acceleration, the
friction ellipse, yaw rate and curvature against the limits; the reported ``v`` against the
derived speed (the reported accelerations are only measured, as metrics).

Curvature is the Menger curvature of three consecutive samples, ``2 sin(theta) / |d1 + d2|``
(``theta`` the turn between chords): exact on circular arcs, whereas ``|v x a| / |v|^3`` from
central differences overshoots an arc by ``1 / cos^2(omega dt / 2)``.  Yaw rate is the chord
turn ``theta`` over the time between chord midpoints, exact on arcs at constant speed.

Absolute allowances only absorb float noise: positions exact to ``pos_noise`` metres bound the
noise of a first difference by ``2 pos_noise / h`` and of a second difference by
``4 pos_noise / h^2``.
"""

from __future__ import annotations

import math

import numpy as np

from fleetplan.model.scenario import Limits
from fleetplan.verification.report import Check
from fleetplan.verification.tolerances import REPORTED_V_ABS, REPORTED_V_REL, Tol
from fleetplan.verification.tracks import Kinematics, Track
from fleetplan.verification.vectors import cross, norm
from fleetplan.verification.verdicts import upper

__all__ = ["dynamics_checks"]


def dynamics_checks(
    track: Track, limits: Limits, kin: Kinematics, tol: Tol
) -> tuple[list[Check], dict[str, float]]:
    """Speed, accelerations, friction ellipse, yaw rate, curvature; reported v vs derived.

    Returns the checks and this vehicle's metrics (peaks and reported-array errors).
    """
    out = _limit_checks(track, limits, kin, tol)
    turn_checks, yaw_rate, curvature = _turn_checks(track, limits, kin, tol)
    out += turn_checks
    v_check, v_err = _reported_v_check(track, limits, kin, tol)
    out.append(v_check)
    a_t_err, a_r_err = _reported_accel_errors(track, kin)
    metrics = {
        "peak_speed": _peak(kin.chord_speed),
        "peak_a_t": _peak(np.abs(kin.a_t)),
        "peak_a_r": _peak(kin.a_r),
        "peak_yaw_rate": _peak(yaw_rate),
        "peak_curvature": _peak(curvature),
        "reported_v_error": _peak(v_err),
        "reported_a_t_error": _peak(a_t_err),
        "reported_a_r_error": _peak(a_r_err),
    }
    return out, metrics


def _limit_checks(track: Track, limits: Limits, kin: Kinematics, tol: Tol) -> list[Check]:
    """Chord speeds ``(K-1,)`` under ``v_max``; ``|a_t|``, ``a_r`` ``(K-2,)`` under theirs."""
    vid, t_in, rel = track.id, track.t[1:-1], tol.rel
    v_noise = 2.0 * tol.noise / kin.h  # (K-1,)
    a_noise = _accel_noise(kin, tol)
    out = [
        upper(
            "speed",
            vid,
            kin.chord_speed,
            limits.v_max,
            rel * limits.v_max + v_noise,
            kin.t_mid,
            "mean speed over a step",
            "m/s",
        ),
        upper(
            "accel.tangential",
            vid,
            np.abs(kin.a_t),
            limits.a_t_max,
            rel * limits.a_t_max + a_noise,
            t_in,
            "|a_t|",
            "m/s^2",
        ),
        upper(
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
        out.append(_ellipse_check(track, limits, kin, tol, a_noise))
    return out


def _accel_noise(kin: Kinematics, tol: Tol) -> np.ndarray:
    """``(K-2,)`` float-noise bound of a second difference, ``4 pos_noise / h^2``, m/s^2."""
    return 4.0 * tol.noise / np.minimum(kin.h[:-1], kin.h[1:]) ** 2


def _ellipse_check(
    track: Track, limits: Limits, kin: Kinematics, tol: Tol, a_noise: np.ndarray
) -> Check:
    """``(a_t / a_t_max)^2 + (a_r / a_r_max)^2 <= 1`` at interior samples."""
    # eq. (24)-style friction ellipse; float noise is taken off each component first.
    at = np.maximum(np.abs(kin.a_t) - a_noise, 0.0) / limits.a_t_max
    ar = np.maximum(kin.a_r - a_noise, 0.0) / limits.a_r_max
    return upper(
        "accel.friction_ellipse",
        track.id,
        at**2 + ar**2,
        1.0,
        (1.0 + tol.rel) ** 2 - 1.0,
        track.t[1:-1],
        "(a_t/a_t_max)^2 + (a_r/a_r_max)^2",
        "",
    )


def _turn_checks(
    track: Track, limits: Limits, kin: Kinematics, tol: Tol
) -> tuple[list[Check], np.ndarray, np.ndarray]:
    """Yaw rate and curvature where the direction of motion is reliable.

    Returns the checks (for the limits the scenario sets) and the yaw rates and curvatures at
    the reliable interior samples, two ``(R,)`` arrays.
    """
    ok_dir = kin.reliable
    t_in = track.t[1:-1][ok_dir]
    h_in = (0.5 * (kin.h[:-1] + kin.h[1:]))[ok_dir]  # time between the two chord midpoints
    c1, c2 = kin.chord[:-1][ok_dir], kin.chord[1:][ok_dir]
    theta = kin.turn[ok_dir]
    # A chord endpoint error of pos_noise turns a chord by up to 2 pos_noise / |d|.
    theta_noise = 2.0 * tol.noise * (1.0 / c1 + 1.0 / c2)
    span = norm(kin.d[:-1][ok_dir] + kin.d[1:][ok_dir])
    yaw_rate = theta / h_in
    curvature = 2.0 * np.sin(theta) / span  # Menger curvature of three consecutive samples
    out = []
    if limits.yaw_rate_max is not None:
        lim = float(limits.yaw_rate_max)
        allowance = tol.rel * lim + theta_noise / h_in
        what = "yaw rate of the direction of motion"
        out.append(upper("yaw_rate", track.id, yaw_rate, lim, allowance, t_in, what, "rad/s"))
    if limits.curvature_max is not None:
        lim = float(limits.curvature_max)
        noise = (2.0 * theta_noise + 4.0 * tol.noise * curvature) / span
        allowance = tol.rel * lim + noise
        out.append(
            upper("curvature", track.id, curvature, lim, allowance, t_in, "path curvature", "1/m")
        )
    return out, yaw_rate, curvature


def _reported_v_check(
    track: Track, limits: Limits, kin: Kinematics, tol: Tol
) -> tuple[Check, np.ndarray]:
    """``| |reported v| - derived speed |`` ``(K,)`` within its tolerance; returns it too."""
    # A central (or one-sided) difference is the mean velocity over its window, which differs
    # from the velocity at the sample by <= a_max h / 2.
    a_max = math.hypot(limits.a_t_max, limits.a_r_max)
    v_err = np.abs(np.abs(np.asarray(track.traj.samples.v, dtype=float)) - kin.speed)
    allowance = a_max * float(np.max(kin.h)) / 2.0 + 2.0 * tol.noise / float(np.min(kin.h))
    check = upper(
        "reported.v",
        track.id,
        v_err,
        REPORTED_V_REL * limits.v_max + REPORTED_V_ABS,
        allowance,
        track.t,
        "| |reported v| - finite-difference speed |",
        "m/s",
    )
    return check, v_err


def _reported_accel_errors(track: Track, kin: Kinematics) -> tuple[np.ndarray, np.ndarray]:
    """``|a_t|`` and ``|a_r|`` errors ``(K-2,)`` of the reported accelerations.

    Accelerations are only compared, not judged: the reported values are smoothed with the
    [1, 2, 1] / 4 kernel that matches the averaging of a second difference; the derived ones
    are projected on the reported body heading (a_t = dv/dt for the signed v).
    """
    s = track.traj.samples
    heading = np.asarray(s.heading, dtype=float)[1:-1]
    body = np.stack([np.cos(heading), np.sin(heading)], -1)
    a_t_body = np.einsum("ij,ij->i", kin.accel, body)
    a_r_body = np.abs(cross(body, kin.accel))
    a_t_rep = _smooth121(np.asarray(s.a_t, dtype=float))
    a_r_rep = np.abs(_smooth121(np.asarray(s.a_r, dtype=float)))
    return np.abs(a_t_rep - a_t_body), np.abs(a_r_rep - a_r_body)


def _smooth121(a: np.ndarray) -> np.ndarray:
    """``(K,) -> (K-2,)``: ``(a[k-1] + 2 a[k] + a[k+1]) / 4`` at interior samples."""
    return 0.25 * (a[:-2] + 2.0 * a[1:-1] + a[2:])


def _peak(values: np.ndarray) -> float:
    return float(np.max(values)) if np.size(values) else math.nan
