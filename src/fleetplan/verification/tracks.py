"""One vehicle's trajectory as the verifier sees it, and its kinematics re-derived from samples.

Array conventions (samples first): one vehicle has ``K`` samples, times ``t`` of shape ``(K,)``,
positions ``p`` of shape ``(K, 2)``, step chords ``d = p[1:] - p[:-1]`` of shape ``(K-1, 2)`` with
steps ``h = t[1:] - t[:-1]`` ``(K-1,)``; quantities at interior samples have shape ``(K-2,)``.

Why finite differences can be trusted without a large tolerance
---------------------------------------------------------------
* A chord speed ``|p[k+1] - p[k]| / h`` is the norm of the *mean* velocity over the step, so it
  never exceeds the peak true speed.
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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fleetplan.model.result import VehicleTrajectory
from fleetplan.verification.tolerances import MOVING_SPEED, RELIABLE_SPEED_FRACTION
from fleetplan.verification.vectors import cross, norm

__all__ = ["Kinematics", "Track", "kinematics"]


@dataclass(frozen=True)
class Track:
    """A structurally sound vehicle trajectory: finite arrays, ``K >= 2``, increasing ``t``."""

    index: int  # index of the vehicle in the scenario
    id: str
    traj: VehicleTrajectory
    t: np.ndarray  # (K,)
    p: np.ndarray  # (K, 2)


@dataclass(frozen=True)
class Kinematics:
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


def kinematics(t: np.ndarray, p: np.ndarray, v_max: float) -> Kinematics:
    """Finite differences of positions ``p`` ``(K, 2)`` on times ``t`` ``(K,)``, ``K >= 2``.

    ``v_max`` (m/s) sets the speed above which the direction of motion counts as reliable.
    """
    h = np.diff(t)
    d = np.diff(p, axis=0)
    chord = norm(d)
    velocity = np.empty_like(p)
    velocity[0] = d[0] / h[0]
    velocity[-1] = d[-1] / h[-1]
    d1, d2, h1, h2 = d[:-1], d[1:], h[:-1], h[1:]
    velocity[1:-1] = (d1 + d2) / (h1 + h2)[:, None]
    speed = norm(velocity)
    accel = 2.0 * (d2 / h2[:, None] - d1 / h1[:, None]) / (h1 + h2)[:, None]
    dot = np.einsum("ij,ij->i", d1, d2)
    turn = np.arctan2(np.abs(cross(d1, d2)), dot)
    # Chords pointing apart (dot <= 0) mean a cusp or rest: there the direction of motion is
    # undefined and the acceleration of a non-holonomic vehicle is along its body, so all of it
    # is counted as tangential.
    reversal = dot <= 0.0
    v_in, s_in = velocity[1:-1], speed[1:-1]
    split = (s_in > MOVING_SPEED) & ~reversal
    v_hat = v_in / np.where(split, s_in, 1.0)[:, None]
    a_t = np.where(split, np.einsum("ij,ij->i", accel, v_hat), norm(accel))
    a_r = np.where(split, np.abs(cross(v_hat, accel)), 0.0)
    reliable = (s_in > RELIABLE_SPEED_FRACTION * v_max) & ~reversal & (chord[:-1] > 0)
    reliable &= chord[1:] > 0
    return Kinematics(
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
