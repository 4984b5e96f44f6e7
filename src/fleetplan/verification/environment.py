"""Obstacles and workspace: every vehicle body clear of every obstacle and inside the workspace,
in continuous time.

A disc vehicle: chord motion less the chord-deviation bound (:mod:`fleetplan.verification.approach`);
circles in closed form, other shapes by shapely distances to the chords.  A rectangle vehicle:
the step bound (B1, B3) of :mod:`fleetplan.verification.bodies`, the rigid mid-heading body swept
along each chord; GEOS trees pick the obstacles near each chord and only those are measured.
The workspace takes the 8 vertices of each swept body, grown by ``delta``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from fleetplan.model.scenario import Circle, Scenario
from fleetplan.verification.approach import closest_over_intervals
from fleetplan.verification.bodies import (
    BODY_NEAR,
    Body,
    StepBodies,
    body_of,
    segments,
    swept_hulls,
)
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import Tol
from fleetplan.verification.tracks import Track
from fleetplan.verification.verdicts import verdict

__all__ = ["WORKSPACE_TOL", "environment_checks"]

#: m: a body may stick out of the workspace by this much (a corner exactly on a map edge), on
#: top of the verifier's ``pos_tol``; discs keep ``pos_tol`` alone.
WORKSPACE_TOL = 1e-6
_BATCH = 1024  # swept bodies measured at a time against the obstacles near them
_FAR = f"every obstacle (none within {BODY_NEAR:g} m)"  # the label of a clearance not measured

#: The worst clearance of a vehicle from one obstacle: (clearance m, time s, obstacle label).
_Candidate = tuple[float, float, str]


@dataclass(frozen=True)
class _Group:
    """Obstacles of one kind in a GEOS tree, for the bodies: circles as their centre points
    (their radii subtracted), other shapes as themselves (radii 0)."""

    tree: shapely.STRtree
    geoms: np.ndarray  # (G,) shapely geometries
    radii: np.ndarray  # (G,) m
    labels: list[str]  # (G,) "obstacle 3 (circle)"

    @classmethod
    def of(cls, geoms: list[Any], radii: np.ndarray, labels: list[str]) -> _Group | None:
        if not geoms:
            return None
        array = np.array(geoms, dtype=object)
        return cls(shapely.STRtree(array), array, radii, labels)


@dataclass(frozen=True)
class _Obstacles:
    """The scenario's obstacles split into circles (closed form) and other shapes; ``groups``
    the same two kinds in trees, for the bodies."""

    circles: list[tuple[int, Circle]]  # (scenario index, circle)
    centres: np.ndarray  # (C, 2) m
    radii: np.ndarray  # (C,) m
    others: list[tuple[int, Any, str]]  # (scenario index, shapely geometry, kind)
    groups: tuple[_Group, ...]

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
        groups = (
            _Group.of(
                list(shapely.points(centres)), radii, [f"obstacle {i} (circle)" for i, _ in circles]
            ),
            _Group.of(
                [g for _, g, _ in others],
                np.zeros(len(others)),
                [f"obstacle {i} ({kind})" for i, _, kind in others],
            ),
        )
        return cls(circles, centres, radii, others, tuple(g for g in groups if g is not None))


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
    """Every vehicle body clear of every obstacle and inside the workspace, in continuous time.

    Returns the checks and the clearance metrics (``None`` when there is nothing to measure).
    """
    checks: list[Check] = []
    obstacles = _Obstacles.of(sc)
    best: tuple[float, str, str] | None = None
    workspace_worst: float | None = None
    for tr in tracks:
        body = body_of(sc, tr.index)
        cand, workspace = _vehicle_environment(sc, tr, body, obstacles, tol)
        if cand:
            clear, when, label = min(cand)
            checks.append(_obstacle_check(tr.id, clear, when, label, tol, body.is_rectangle))
            if best is None or clear < best[0]:
                best = (clear, tr.id, label)
        if workspace is not None:
            checks.append(workspace)
            workspace_worst = (
                workspace.worst
                if workspace_worst is None
                else min(workspace_worst, workspace.worst)
            )
    metrics: dict[str, Any] = dict.fromkeys(
        ("min_clearance", "min_clearance_vehicle", "min_clearance_obstacle")
    )
    if best is not None and best[2] == _FAR:  # known only to exceed BODY_NEAR: unnamed
        metrics["min_clearance"] = best[0]
    elif best is not None:
        metrics.update(
            min_clearance=best[0], min_clearance_vehicle=best[1], min_clearance_obstacle=best[2]
        )
    metrics["min_workspace_margin"] = workspace_worst
    return checks, metrics


def _vehicle_environment(
    sc: Scenario, tr: Track, body: Body, obstacles: _Obstacles, tol: Tol
) -> tuple[list[_Candidate], Check | None]:
    """One vehicle's worst clearance from each kind of obstacle, and its workspace check (None
    without a workspace): a rectangle through (B1, B3), a disc along its chords."""
    if body.is_rectangle:
        steps = StepBodies.of(body, tr.t, tr.p, np.asarray(tr.traj.samples.heading, float))
        cand = [c for g in obstacles.groups for c in _worst_in_group(tr, steps, body, g)]
        if sc.workspace is None:
            return cand, None
        return cand, _body_workspace_check(tr, steps, sc.workspace, tol)
    disc = _Disc(tr, body.radius, body.a_bound / 8.0, np.diff(tr.t))
    cand = _worst_circle(disc, obstacles) + _worst_shapes(disc, obstacles)
    if sc.workspace is None:
        return cand, None
    return cand, _workspace_check(disc, sc.workspace, tol)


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


def _obstacle_check(
    vid: str, clear: float, when: float, label: str, tol: Tol, rectangle: bool
) -> Check:
    ok = clear >= -tol.pos
    what = "body" if rectangle else "disc"
    return verdict(
        "obstacle",
        vid,
        ok,
        clear,
        0.0,
        f"clearance lower bound {fmt(clear)} m from {label} "
        f"({'clear' if ok else what + ' overlaps obstacle'}; tolerance {fmt(tol.pos)} m)",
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


def _worst_in_group(tr: Track, steps: StepBodies, body: Body, group: _Group) -> list[_Candidate]:
    """The least clearance (B3) of the rectangle body from the obstacles of ``group``, exact up
    to :data:`BODY_NEAR`.

    The grown body never leaves ``reach + delta`` of its chord, so every (step, obstacle) whose
    clearance is at most ``BODY_NEAR`` has its chord within ``reach + delta + r + BODY_NEAR`` of
    the obstacle: a tree finds those, and only they are measured.  When none of them comes that
    close, the clearance is only known to be at least ``BODY_NEAR``, which is returned.
    """
    chords = segments(steps.p0, steps.p1)
    reach = body.reach + steps.delta  # (K-1,)
    r_max = float(np.max(group.radii))
    k, o = group.tree.query(chords, predicate="dwithin", distance=reach + r_max + BODY_NEAR)
    if k.size:
        clear, q, hull = _least_clearance(chords, steps, reach, group, (k, o))
        if clear <= BODY_NEAR:
            when = _time_near(tr, steps, int(k[q]), hull, group.geoms[o[q]])
            return [(clear, when, group.labels[o[q]])]
    return [(BODY_NEAR, math.nan, _FAR)]


def _least_clearance(
    chords: np.ndarray,
    steps: StepBodies,
    reach: np.ndarray,
    group: _Group,
    pairs: tuple[np.ndarray, np.ndarray],
) -> tuple[float, int, Any]:
    """The least clearance (B3) over the (step, obstacle) ``pairs`` ``(m,)`` each, the pair and
    its swept hull, if it is at most :data:`BODY_NEAR` (else ``inf``): branch and bound, the
    chord's distance less ``reach`` ``(K-1,)`` a lower bound, swept hulls measured in batches,
    nearest chords first, while they can do better."""
    k, o = pairs
    lower = shapely.distance(chords[k], group.geoms[o]) - reach[k] - group.radii[o]
    order = np.argsort(lower, kind="stable")
    best: tuple[float, int, Any] = (math.inf, -1, None)
    for lo in range(0, order.size, _BATCH):
        idx = order[lo : lo + _BATCH]
        if lower[idx[0]] > min(best[0], BODY_NEAR):
            break
        kk = k[idx]
        hulls = swept_hulls(steps.p0[kk], steps.p1[kk], steps.offsets[kk])
        clear = shapely.distance(hulls, group.geoms[o[idx]]) - group.radii[o[idx]] - steps.delta[kk]
        q = int(np.argmin(clear))
        if clear[q] < best[0]:
            best = (float(clear[q]), int(idx[q]), hulls[q])
    return best


def _time_near(tr: Track, steps: StepBodies, k: int, hull: Any, geom: Any) -> float:
    """When (s) in step ``k`` the swept body comes nearest ``geom``: the nearest point of
    ``hull`` projected on the chord."""
    near = shapely.get_coordinates(shapely.shortest_line(hull, geom))[0]
    chord = steps.p1[k] - steps.p0[k]
    span = float(chord @ chord)
    frac = float(np.clip((near - steps.p0[k]) @ chord / span, 0.0, 1.0)) if span > 0 else 0.0
    return float(tr.t[k] + frac * (tr.t[k + 1] - tr.t[k]))


def _body_workspace_check(
    tr: Track, steps: StepBodies, workspace: Sequence[float], tol: Tol
) -> Check:
    """The rectangle body inside the box ``workspace`` ``(xmin, ymin, xmax, ymax)`` over every
    step: the 8 vertices of its swept body (B3), each grown by ``delta``, inside the box."""
    xmin, ymin, xmax, ymax = (float(v) for v in workspace)
    ends = np.stack([steps.p0, steps.p1], axis=1)[:, :, None, :] + steps.offsets[:, None]
    x, y = ends[..., 0], ends[..., 1]  # (K-1, 2, 4): step end, vertex
    inside = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y]).min(axis=2)  # (K-1, 2)
    # The box is convex: the swept hull is inside when its vertices are.
    margin = inside.min(axis=1) - steps.delta
    k = int(np.argmin(margin))
    when = float(tr.t[k] if inside[k, 0] <= inside[k, 1] else tr.t[k + 1])
    allowed = WORKSPACE_TOL + tol.pos
    ok = bool(margin[k] >= -allowed)
    return verdict(
        "workspace",
        tr.id,
        ok,
        float(margin[k]),
        0.0,
        f"smallest margin of the body inside the workspace {fmt(margin[k])} m "
        f"({'inside' if ok else 'outside'}; tolerance {fmt(allowed)} m)",
        when,
    )
