"""Obstacles and workspace: every vehicle disc clear of every obstacle and inside the workspace,
in continuous time (chord motion less the chord-deviation bound, see
:mod:`fleetplan.verification.approach`).  Circles are measured in closed form; other shapes by
shapely distances to the chords."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from fleetplan.model.scenario import Circle, Scenario
from fleetplan.verification.approach import closest_over_intervals, max_acceleration
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import Tol
from fleetplan.verification.tracks import Track
from fleetplan.verification.verdicts import verdict

__all__ = ["environment_checks"]

#: The worst clearance of a vehicle from one obstacle: (clearance m, time s, obstacle label).
_Candidate = tuple[float, float, str]


@dataclass(frozen=True)
class _Obstacles:
    """The scenario's obstacles split into circles (closed form) and other shapes."""

    circles: list[tuple[int, Circle]]  # (scenario index, circle)
    centres: np.ndarray  # (C, 2) m
    radii: np.ndarray  # (C,) m
    others: list[tuple[int, Any, str]]  # (scenario index, shapely geometry, kind)

    @classmethod
    def of(cls, sc: Scenario) -> _Obstacles:
        obstacles = tuple(sc.obstacles or ())
        circles = [(i, o) for i, o in enumerate(obstacles) if isinstance(o, Circle)]
        others = [
            (i, o.shapely(), type(o).__name__.lower())
            for i, o in enumerate(obstacles)
            if not isinstance(o, Circle)
        ]
        centres = np.array([o.center for _, o in circles], dtype=float).reshape(-1, 2)
        radii = np.array([o.radius for _, o in circles], dtype=float)
        return cls(circles, centres, radii, others)


@dataclass(frozen=True)
class _Disc:
    """One vehicle's disc along its track, and its chord-deviation coefficient."""

    track: Track
    radius: float  # m
    dev: float  # chord deviation bound per h^2, m/s^2
    h: np.ndarray  # (K-1,) steps, s


def environment_checks(
    sc: Scenario, tracks: list[Track], tol: Tol
) -> tuple[list[Check], dict[str, Any]]:
    """Every vehicle disc clear of every obstacle and inside the workspace, in continuous time.

    Returns the checks and the clearance metrics (``None`` when there is nothing to measure).
    """
    checks: list[Check] = []
    obstacles = _Obstacles.of(sc)
    best: tuple[float, str, str] | None = None
    workspace_worst: float | None = None
    for tr in tracks:
        disc = _Disc(
            tr,
            float(sc.vehicles[tr.index].radius),
            max_acceleration(sc.vehicle_limits(tr.index)) / 8.0,
            np.diff(tr.t),
        )
        cand = _worst_circle(disc, obstacles) + _worst_shapes(disc, obstacles)
        if cand:
            clear, when, label = min(cand)
            checks.append(_obstacle_check(tr.id, clear, when, label, tol))
            if best is None or clear < best[0]:
                best = (clear, tr.id, label)
        if sc.workspace is not None:
            chk = _workspace_check(disc, sc.workspace, tol)
            checks.append(chk)
            workspace_worst = (
                chk.worst if workspace_worst is None else min(workspace_worst, chk.worst)
            )
    metrics: dict[str, Any] = dict.fromkeys(
        ("min_clearance", "min_clearance_vehicle", "min_clearance_obstacle")
    )
    if best is not None:
        metrics.update(
            min_clearance=best[0], min_clearance_vehicle=best[1], min_clearance_obstacle=best[2]
        )
    metrics["min_workspace_margin"] = workspace_worst
    return checks, metrics


def _worst_circle(disc: _Disc, obstacles: _Obstacles) -> list[_Candidate]:
    """The least clearance from any circle, over every interval (none without circles)."""
    if not obstacles.circles:
        return []
    tr, h, n = disc.track, disc.h, len(obstacles.circles)
    res = closest_over_intervals(
        lambda idx, p=tr.p: p[None, :, :] - obstacles.centres[idx, None, :],
        n,
        h,
        np.full(n, disc.dev),
    )
    clear = res.bound - obstacles.radii - disc.radius
    q = int(np.argmin(clear))
    when = float(tr.t[res.bound_k[q]] + res.bound_s[q] * h[res.bound_k[q]])
    return [(float(clear[q]), when, f"obstacle {obstacles.circles[q][0]} (circle)")]


def _worst_shapes(disc: _Disc, obstacles: _Obstacles) -> list[_Candidate]:
    """The least clearance from each non-circle obstacle, over every chord ``(K-1,)``."""
    tr, h = disc.track, disc.h
    if not obstacles.others:
        return []
    lines = shapely.linestrings(np.stack([tr.p[:-1], tr.p[1:]], axis=1))  # (K-1,)
    out = []
    for i, geom, kind in obstacles.others:
        dist = shapely.distance(lines, geom)  # (K-1,)
        clear = dist - disc.radius - disc.dev * h**2
        k = int(np.argmin(clear))
        near = shapely.get_coordinates(shapely.shortest_line(lines[k], geom))[0]
        span = float(np.hypot(*(tr.p[k + 1] - tr.p[k])))
        frac = float(np.hypot(*(near - tr.p[k]))) / span if span > 0 else 0.0
        out.append((float(clear[k]), float(tr.t[k] + frac * h[k]), f"obstacle {i} ({kind})"))
    return out


def _obstacle_check(vid: str, clear: float, when: float, label: str, tol: Tol) -> Check:
    ok = clear >= -tol.pos
    return verdict(
        "obstacle",
        vid,
        ok,
        clear,
        0.0,
        f"clearance lower bound {fmt(clear)} m from {label} "
        f"({'clear' if ok else 'disc overlaps obstacle'}; tolerance {fmt(tol.pos)} m)",
        when,
    )


def _workspace_check(disc: _Disc, workspace: Sequence[float], tol: Tol) -> Check:
    """The disc inside the box ``workspace`` ``(xmin, ymin, xmax, ymax)`` over every interval."""
    tr, h = disc.track, disc.h
    xmin, ymin, xmax, ymax = (float(v) for v in workspace)
    x, y = tr.p[:, 0], tr.p[:, 1]
    inside = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y]) - disc.radius  # (K,)
    # The chord between two inside samples is inside (the box is convex); the motion
    # leaves the chord by at most dev h^2.
    margin = np.minimum(inside[:-1], inside[1:]) - disc.dev * h**2
    k = int(np.argmin(margin))
    when = float(tr.t[k] if inside[k] <= inside[k + 1] else tr.t[k + 1])
    ok = bool(margin[k] >= -tol.pos)
    return verdict(
        "workspace",
        tr.id,
        ok,
        float(margin[k]),
        0.0,
        f"smallest margin of the disc inside the workspace {fmt(margin[k])} m "
        f"({'inside' if ok else 'outside'}; tolerance {fmt(tol.pos)} m)",
        when,
    )
