"""The reported heading: along (forward) or against (reverse) the direction of motion derived
from the samples, continuous wherever the vehicle moves (also across cusps), and no reversing
where the scenario forbids it."""

from __future__ import annotations

from typing import Any

import numpy as np

from fleetplan.model.scenario import Limits
from fleetplan.verification.report import Check
from fleetplan.verification.tolerances import (
    HEADING_DIRECTION_TOL,
    HEADING_JUMP_MAX,
    MOVING_SPEED,
    REPORTED_V_ABS,
    REPORTED_V_REL,
    REVERSE_SPEED_TOL,
    Tol,
)
from fleetplan.verification.tracks import Kinematics, Track
from fleetplan.verification.vectors import wrap
from fleetplan.verification.verdicts import upper

__all__ = ["heading_checks"]


def heading_checks(track: Track, limits: Limits, kin: Kinematics, tol: Tol) -> list[Check]:
    """Reported heading along (forward) or against (reverse) the motion, and continuous."""
    heading = np.asarray(track.traj.samples.heading, dtype=float)  # (K,)
    v_rep = np.asarray(track.traj.samples.v, dtype=float)  # (K,)
    out = [
        _direction_check(track, heading, v_rep, limits, kin),
        _continuity_check(track, heading, kin, tol),
    ]
    if not limits.allow_reverse:
        out.append(_reverse_check(track, v_rep))
    return out


def _direction_check(
    track: Track, heading: np.ndarray, v_rep: np.ndarray, limits: Limits, kin: Kinematics
) -> Check:
    """Heading vs direction of motion at moving samples, the sign of the reported ``v`` ``(K,)``
    choosing the gear; the chord turn at a sample is allowed on top of the base tolerance."""
    t = track.t
    K = t.size
    motion = np.arctan2(kin.velocity[:, 1], kin.velocity[:, 0])
    turn = _pad_ends(kin.turn, K)
    reversal = _pad_ends(kin.reversal, K, fill=False)
    moving = (kin.speed > MOVING_SPEED) & ~reversal
    err_fwd = np.abs(wrap(heading - motion))
    err_rev = np.abs(wrap(heading - motion - np.pi))
    # Where the reported speed is too small to trust its sign, either gear is accepted.
    v_sign_tol = REPORTED_V_REL * limits.v_max + REPORTED_V_ABS
    err = np.where(
        v_rep > v_sign_tol,
        err_fwd,
        np.where(v_rep < -v_sign_tol, err_rev, np.minimum(err_fwd, err_rev)),
    )
    return upper(
        "heading.direction",
        track.id,
        err[moving],
        0.0,
        HEADING_DIRECTION_TOL + turn[moving],
        t[moving],
        "angle between reported heading and direction of motion",
        "rad",
    )


def _continuity_check(track: Track, heading: np.ndarray, kin: Kinematics, tol: Tol) -> Check:
    """Heading jumps between consecutive samples ``(K-1,)`` over the steps that move."""
    # Heading must be continuous (also across cusps) wherever the vehicle actually moves.
    # A jump is allowed as far as the motion itself turns over the neighbouring chords: a slow
    # vehicle on a tight (legal) curve turns a lot per sample. Where the chords reverse (a cusp)
    # the body must not turn with them, so no allowance there.
    rest_eps = 10.0 * tol.noise + 1e-12
    jumps = np.abs(wrap(np.diff(heading)))
    step_moving = kin.chord > rest_eps
    ang = np.arctan2(kin.d[:, 1], kin.d[:, 0])  # (K-1,) chord directions
    prev_ang = np.concatenate([ang[:1], ang[:-1]])
    next_ang = np.concatenate([ang[1:], ang[-1:]])
    motion_turn = np.abs(wrap(next_ang - prev_ang))
    cusp_near = (np.abs(wrap(ang - prev_ang)) > np.pi / 2) | (
        np.abs(wrap(next_ang - ang)) > np.pi / 2
    )
    allowance = np.where(cusp_near | (kin.chord <= rest_eps), 0.0, motion_turn)
    return upper(
        "heading.continuity",
        track.id,
        jumps[step_moving] - allowance[step_moving],
        HEADING_JUMP_MAX,
        0.0,
        kin.t_mid[step_moving],
        "heading change between consecutive samples",
        "rad",
    )


def _reverse_check(track: Track, v_rep: np.ndarray) -> Check:
    """No reverse pieces and no reported reverse speed, when reversing is not allowed."""
    vid = track.id
    directions = [int(x) for x in track.traj.directions]
    chk = upper(
        "reverse", vid, -v_rep, 0.0, REVERSE_SPEED_TOL, track.t, "reported reverse speed", "m/s"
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
    return chk


def _pad_ends(interior: np.ndarray, K: int, fill: Any = None) -> np.ndarray:
    """Extend a ``(K-2,)`` interior array to ``(K,)``: edge values, or ``fill`` if given."""
    if interior.size == 0:
        return np.full(K, 0 if fill is None else fill, dtype=interior.dtype)
    if fill is None:
        return np.concatenate([interior[:1], interior, interior[-1:]])
    return np.concatenate([[fill], interior, [fill]]).astype(interior.dtype)
