"""Tolerances of the verifier: the fixed ones (module constants) and those of :func:`verify`.

The fixed tolerances only absorb float noise or state a documented modelling bound; the three
parameters of :func:`~fleetplan.verification.judge.verify` travel together as one :class:`Tol`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "GRID_REL_TOL",
    "HEADING_DIRECTION_TOL",
    "HEADING_JUMP_MAX",
    "HEADING_POSE_TOL",
    "MAKESPAN_REL_TOL",
    "MOVING_SPEED",
    "PATH_JOIN_TOL",
    "PATH_TOL",
    "RELIABLE_SPEED_FRACTION",
    "REPORTED_V_ABS",
    "REPORTED_V_REL",
    "REVERSE_SPEED_TOL",
    "SAGITTA_TOL",
    "TANGENT_TOL",
    "Tol",
]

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


@dataclass(frozen=True)
class Tol:
    """The tolerances given to :func:`~fleetplan.verification.judge.verify`."""

    rel: float  # relative slack on kinematic limits
    pos: float  # m, slack on positions and distances
    noise: float  # m, assumed float error of sample positions
