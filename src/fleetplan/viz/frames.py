"""The time grid of an animation and the fleet's state on it (no drawing, no matplotlib).

Simulated time advances ``speed / fps`` seconds per frame over ``[0, makespan]``, the last instant
always included. Positions and headings between samples are interpolated linearly in time
(headings unwrapped first). A pair is too close when its centre distance is below its required
separation ``scenario.separation(i, j)``, or, for a pair with a rectangle, when the two bodies
(rectangle at the frame's pose and heading, or disc) are closer than ``scenario.min_clearance``.
Every animation format (GIF, MP4, the HTML player) uses this one grid, so frame ``k`` shows the
same instant in each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely

from fleetplan.model.result import Plan
from fleetplan.viz.draw import Fleet, match_fleet, separation_matrix

if TYPE_CHECKING:
    from fleetplan.model.scenario import Scenario

__all__ = [
    "MAX_FRAMES",
    "AnimationError",
    "FleetStates",
    "FrameState",
    "body_too_close_pairs",
    "check_rate",
    "fleet_states",
    "frame_count",
    "frame_state",
    "frame_times",
    "plan_makespan",
    "too_close_pairs",
]

MAX_FRAMES = 2000


class AnimationError(ValueError):
    """An animation cannot be made with these arguments (bad fps, speed, suffix, missing ffmpeg,
    too many frames)."""


def check_rate(fps: float, speed: float) -> float:
    """Validate ``fps`` and ``speed``; return the simulated seconds per frame."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise AnimationError(f"fps: expected a finite number > 0 (frames per second), got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise AnimationError(
            f"speed: expected a finite number > 0 (simulated seconds per real second), got {speed!r}"
        )
    return float(speed) / float(fps)


def plan_makespan(plan: Plan) -> float:
    """``plan.makespan`` (s), checked finite and >= 0."""
    makespan = float(plan.makespan)
    if not (math.isfinite(makespan) and makespan >= 0.0):
        raise AnimationError(f"plan.makespan: expected a finite time >= 0 s, got {plan.makespan!r}")
    return makespan


def frame_count(plan: Plan, fps: float, speed: float = 1.0) -> int:
    """Number of frames of an animation: one every ``speed / fps`` simulated seconds from 0
    through ``plan.makespan``, plus the makespan itself when the step does not land on it."""
    step = check_rate(fps, speed)
    makespan = plan_makespan(plan)
    # The relative tolerance keeps e.g. makespan 2.0, step 0.1 at 21 frames despite rounding.
    n_steps = math.floor(makespan / step + 1e-9)
    remainder = makespan - n_steps * step
    return n_steps + 1 + (1 if remainder > 1e-9 * max(1.0, makespan) else 0)


def frame_times(plan: Plan, fps: float, speed: float) -> np.ndarray:
    """Frame instants (s), shape ``(F,)``, with ``F == frame_count(plan, fps, speed)``."""
    n = frame_count(plan, fps, speed)
    times = np.arange(n, dtype=float) * check_rate(fps, speed)
    times[-1] = plan_makespan(plan)  # exactly the last instant, whether or not the step hit it
    return times


@dataclass(frozen=True)
class FrameState:
    """The fleet at one instant. Vehicle axis ``V`` follows ``plan.vehicles``.

    ``positions`` shape ``(V, 2)`` (m), ``headings`` shape ``(V,)`` (rad), ``too_close`` the pairs
    ``(k, l)``, ``k < l``, whose centre distance is below their required separation.
    """

    t: float
    positions: np.ndarray
    headings: np.ndarray
    too_close: frozenset[tuple[int, int]]


@dataclass(frozen=True)
class FleetStates:
    """The fleet at every frame: ``times`` ``(F,)`` (s), ``positions`` ``(F, V, 2)`` (m),
    ``headings`` ``(F, V)`` (rad, unwrapped: continuous in time), ``too_close`` one set of pairs
    ``(k, l)``, ``k < l``, per frame. ``V`` follows ``plan.vehicles``."""

    times: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    too_close: tuple[frozenset[tuple[int, int]], ...]

    def __len__(self) -> int:
        return int(self.times.size)

    def __getitem__(self, f: int) -> FrameState:
        return FrameState(
            float(self.times[f]), self.positions[f], self.headings[f], self.too_close[f]
        )


def fleet_states(scenario: Scenario, plan: Plan, times: np.ndarray) -> FleetStates:
    """The fleet interpolated at ``times`` ``(F,)``; before the first and after the last sample
    a vehicle holds its pose."""
    times = np.asarray(times, dtype=float)
    n_v = len(plan.vehicles)
    positions = np.empty((times.size, n_v, 2))
    headings = np.empty((times.size, n_v))
    for k, traj in enumerate(plan.vehicles):
        s = traj.samples
        positions[:, k, 0] = np.interp(times, s.t, s.x)
        positions[:, k, 1] = np.interp(times, s.t, s.y)
        # Unwrap first so that interpolating across +-pi does not spin the vehicle round.
        headings[:, k] = np.interp(times, s.t, np.unwrap(np.asarray(s.heading, dtype=float)))
    fleet = match_fleet(scenario, plan)
    close = too_close_pairs(positions, separation_matrix(scenario, fleet))
    bodies = body_too_close_pairs(positions, headings, fleet, float(scenario.min_clearance))
    merged = tuple(frozenset(a | b) for a, b in zip(close, bodies, strict=True))
    return FleetStates(times, positions, headings, merged)


def too_close_pairs(
    positions: np.ndarray, required: np.ndarray, *, max_elements: int = 4_000_000
) -> list[frozenset[tuple[int, int]]]:
    """Per frame, the pairs closer than ``required`` ``(V, V)``; ``positions`` ``(F, V, 2)``.

    Frames are taken in chunks of about ``max_elements`` distances, so memory stays bounded for
    large fleets.
    """
    n_f, n_v = positions.shape[:2]
    # A tiny tolerance so a pair planned to touch exactly the separation does not flash on
    # interpolation round-off.
    limit = np.triu(required - 1e-9, k=1)  # lower triangle and diagonal: never too close
    pairs: list[set[tuple[int, int]]] = [set() for _ in range(n_f)]
    chunk = max(1, max_elements // max(1, n_v * n_v))
    for start in range(0, n_f, chunk):
        p = positions[start : start + chunk]
        distance = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)  # (c, V, V)
        for f, k, l in zip(*np.nonzero(distance < limit[None]), strict=True):
            pairs[start + int(f)].add((int(k), int(l)))
    return [frozenset(p) for p in pairs]


def body_too_close_pairs(
    positions: np.ndarray,
    headings: np.ndarray,
    fleet: Fleet,
    clearance: float,
    *,
    max_elements: int = 4_000_000,
) -> list[frozenset[tuple[int, int]]]:
    """Per frame, the pairs ``(k, l)`` with a rectangle whose bodies overlap or are closer than
    ``clearance`` (m); ``positions`` ``(F, V, 2)``, ``headings`` ``(F, V)``.

    Pairs whose bounding discs (radius: each body's reach) stay ``clearance`` apart are skipped;
    the others are measured by shapely, a rectangle as its polygon, a disc as its centre less
    its radius. Frames are taken in chunks of about ``max_elements`` pair distances.
    """
    n_f, n_v = positions.shape[:2]
    rect = np.array([fp is not None for fp in fleet.footprints], dtype=bool)
    reach = np.array(
        [r if fp is None else fp.reach for fp, r in zip(fleet.footprints, fleet.radii, strict=True)]
    )
    radii = np.asarray(fleet.radii, dtype=float)
    k_idx, l_idx = np.triu_indices(n_v, k=1)
    keep = rect[k_idx] | rect[l_idx]
    k_idx, l_idx = k_idx[keep], l_idx[keep]
    pairs: list[set[tuple[int, int]]] = [set() for _ in range(n_f)]
    chunk = max(1, max_elements // max(1, k_idx.size))
    for start in range(0, n_f if k_idx.size else 0, chunk):
        p = positions[start : start + chunk]  # (c, V, 2)
        d = np.linalg.norm(p[:, l_idx] - p[:, k_idx], axis=-1)  # (c, P)
        f, q = np.nonzero(d - reach[k_idx] - reach[l_idx] < clearance)
        if not f.size:
            continue
        f = f + start
        k, l = k_idx[q], l_idx[q]
        a = _bodies(fleet, positions, headings, f, k)
        b = _bodies(fleet, positions, headings, f, l)
        # The same tiny tolerance as for centres: bodies planned to touch do not flash; bodies
        # that overlap (distance 0) do, touching or not.
        close = shapely.distance(a, b) - radii[k] - radii[l] < clearance - 1e-9
        close |= shapely.intersects(a, b) & ~shapely.touches(a, b)
        for fi, ki, li in zip(f[close], k[close], l[close], strict=True):
            pairs[int(fi)].add((int(ki), int(li)))
    return [frozenset(p) for p in pairs]


def _bodies(
    fleet: Fleet, positions: np.ndarray, headings: np.ndarray, f: np.ndarray, k: np.ndarray
) -> np.ndarray:
    """Geometries ``(m,)`` of vehicles ``k`` at frames ``f`` (both ``(m,)``): a rectangle's
    polygon, a disc's centre."""
    out = shapely.points(positions[f, k])
    for v in np.unique(k):
        footprint = fleet.footprints[int(v)]
        if footprint is None:
            continue
        at = k == v
        poses = np.concatenate([positions[f[at], v], headings[f[at], v][:, None]], axis=1)
        out[at] = shapely.polygons(footprint.corners_at(poses))
    return out


def frame_state(scenario: Scenario, plan: Plan, t: float) -> FrameState:
    """The fleet state at time ``t`` (s), as one animation frame shows it."""
    return fleet_states(scenario, plan, np.array([float(t)]))[0]
