"""Planned vehicles as moving obstacles for the next one, and who is in a vehicle's way."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.motion.profile import sample_grid_track
from fleetplan.search.bodies import sample_headings
from fleetplan.search.context import SearchContext
from fleetplan.search.cost import Traffic

FloatArray = NDArray[np.float64]


def trajectory(
    ctx: SearchContext, i: int, encoding: VehicleEncoding, x: FloatArray, times: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Vehicle i's positions ``(K, 2)`` at ``times`` ``(K,)`` on the search grid, and their
    distance bound ``(K,)`` from the true curve."""
    t = ctx.track(i, encoding, x)
    pos, dev = sample_grid_track(t.profile, t.grid.points, t.grid.sagitta, times, t.delay, t.scale)
    assert dev is not None
    return pos[0], dev[0]


def headings(
    ctx: SearchContext, i: int, encoding: VehicleEncoding, x: FloatArray, times: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Vehicle i's body heading units ``(K, 2)`` at ``times`` and their angle bounds ``(K,)``
    (see :func:`fleetplan.search.bodies.sample_headings`)."""
    t = ctx.track(i, encoding, x)
    unit, err = sample_headings(t.profile, t.grid, encoding.directions, times, t.delay, t.scale)
    return unit[0], err[0]


def _parked_heading(ctx: SearchContext, j: int, k: int) -> tuple[FloatArray, FloatArray]:
    h = float(ctx.problem.starts[j, 2])
    return np.broadcast_to([np.cos(h), np.sin(h)], (k, 2)).copy(), np.zeros(k)


def horizon_of(
    ctx: SearchContext, encodings: Sequence[VehicleEncoding], planned: Mapping[int, FloatArray]
) -> float:
    """When the last of the ``planned`` vehicles stops (s; 0 for none)."""
    return max([ctx.finish(j, encodings[j], x) for j, x in planned.items()] + [0.0])


def parked_time(ctx: SearchContext, j: int) -> float:
    """How long (s) vehicle j, still to plan, is kept parked at its start as an obstacle.

    It is at its start at t = 0 whatever it does later; it is kept there for the time it needs
    to drive clear of it (twice the separation from rest), after which it is out of the picture
    (its own turn will avoid the others).
    """
    spec = ctx.problem.specs[j]
    reach = 2.0 * float(ctx.problem.contacts[j].max(initial=0.0)) + 2.0 * spec.radius
    return float(np.sqrt(2.0 * reach / spec.a_t_max))


def traffic_for(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    free: Sequence[int],
    fixed: Mapping[int, FloatArray],
    parked: Sequence[int],
    horizon: float,
    vanish: frozenset[int] = frozenset(),
) -> Traffic | None:
    """Moving obstacles for ``free``: ``fixed`` (planned) vehicles and ``parked`` ones at start.

    The planned vehicles are sampled until ``horizon`` (s) and held at their goals after. The
    planned vehicles in ``vanish`` are out of the picture once they arrive (they are about to be
    re-planned to arrive later, see :func:`fleetplan.search.prioritized.repair.swap_with_blocker`).
    """
    others = list(fixed) + list(parked)
    if not others:
        return None
    dt = ctx.cost.dt_check
    t_park = {j: parked_time(ctx, j) for j in parked}
    # The samples must outlast the parked time, since the last sample is held for ever.
    horizon = max([horizon] + list(t_park.values())) + dt
    times = np.arange(int(np.ceil(horizon / dt)) + 2) * dt
    moving = [trajectory(ctx, j, encodings[j], x, times) for j, x in fixed.items()]
    pos = [p for p, _ in moving]
    deviation = [e for _, e in moving]
    until = [
        float(np.ceil(ctx.finish(j, encodings[j], x) / dt)) if j in vanish else np.inf
        for j, x in fixed.items()
    ]
    for j in parked:
        start = np.asarray(ctx.problem.starts[j, :2], dtype=float)
        pos.append(np.broadcast_to(start, (times.size, 2)).copy())
        deviation.append(np.zeros(times.size))
        until.append(float(np.searchsorted(times, t_park[j], side="right")))
    a_bound = np.array([ctx.problem.specs[j].a_bound for j in fixed] + [0.0] * len(parked))
    sep = ctx.problem.separation[np.ix_(list(free), others)]
    traffic = Traffic(np.stack(pos), a_bound, sep, dt, np.stack(deviation), np.asarray(until))
    if not ctx.problem.bodies:
        return traffic
    bodies = tuple(ctx.problem.bodies[j] for j in others)
    if not any(b.rectangle for b in bodies):
        return dataclasses.replace(traffic, bodies=bodies)
    turned = [headings(ctx, j, encodings[j], x, times) for j, x in fixed.items()]
    turned += [_parked_heading(ctx, j, times.size) for j in parked]
    units = np.stack([u for u, _ in turned])
    err = np.stack([e for _, e in turned])
    return dataclasses.replace(traffic, bodies=bodies, units=units, unit_err=err)


def blockers(
    ctx: SearchContext,
    i: int,
    encoding: VehicleEncoding,
    x: FloatArray,
    traffic: Traffic,
    others: Sequence[int],
) -> list[int]:
    """The vehicles of ``others`` (the rows of ``traffic``) that vehicle i's trajectory ``x``
    comes closer to than the cost allows, at the traffic's time samples: the separation plus
    the search's margin plus both samples' distance bounds from the true curves (a plan that
    fails by less than the margin is as failed as one that collides)."""
    dt = traffic.dt
    k = max(traffic.positions.shape[1], int(np.ceil(ctx.finish(i, encoding, x) / dt)) + 2)
    pos, dev = trajectory(ctx, i, encoding, x, np.arange(k) * dt)  # (K, 2), (K,)
    dist = np.linalg.norm(traffic.padded(k) - pos[None], axis=2)  # (G, K)
    dist -= traffic.padded_deviation(k) + dev[None]
    dist[np.arange(k)[None, :] >= np.asarray(traffic.until)[:, None]] = np.inf
    need = ctx.problem.contacts[i, list(others)] if len(others) else traffic.separation[0]
    gap = dist.min(axis=1) - need - ctx.cost.margin
    return [others[g] for g in np.flatnonzero(gap < 0.0)]


def goals_on_path(
    ctx: SearchContext, i: int, encoding: VehicleEncoding, x: FloatArray, others: Sequence[int]
) -> list[int]:
    """The vehicles of ``others`` whose goal discs vehicle i's path ``x`` runs through (closer
    than separation plus the search's margin), in the order of ``others``.

    A failed plan may show no close approach at all (it swerved out of the workspace, or into
    an obstacle, to keep clear), so the blockers of its own path are found this way too.
    """
    pts = ctx.track(i, encoding, x).grid.points[0]  # (M, 2)
    out = []
    for j in others:
        goal = np.asarray(ctx.problem.goals[j, :2], dtype=float)
        reach = ctx.problem.contacts[i, j] + ctx.cost.margin
        if float(np.min(np.linalg.norm(pts - goal, axis=1))) < reach:
            out.append(j)
    return out


def path_neighbours(
    ctx: SearchContext,
    encodings: Sequence[VehicleEncoding],
    xs: Mapping[int, FloatArray],
    i: int,
) -> list[int]:
    """Vehicles whose search-grid paths come within separation of vehicle i's path."""
    pi = ctx.track(i, encodings[i], xs[i]).grid.points[0]
    out = []
    for j, x in xs.items():
        if j == i:
            continue
        pj = ctx.track(j, encodings[j], x).grid.points[0]
        d = np.linalg.norm(pi[:, None, :] - pj[None, :, :], axis=-1).min()
        if d < ctx.problem.contacts[i, j] + 1e-9:
            out.append(j)
    return out


def allow_wait(encoding: VehicleEncoding, horizon: float) -> VehicleEncoding:
    """``encoding`` free to wait at its start until every planned vehicle has stopped
    (``horizon``, s).

    The delay bound starts at the longest time alone; in a dense fleet the vehicle that must
    let others pass first may have to wait longer than that. Waiting until all planned vehicles
    have arrived leaves only their parked discs in its way, so a larger bound never removes a
    plan, and the swarm only uses what it needs (the makespan is minimised).
    """
    if encoding.timing and horizon > encoding.delay_max:
        return encoding.with_timing(True, horizon)
    return encoding


def seed_rows(x: FloatArray, delay_max: float, n: int) -> FloatArray:
    """Initial rows ``(n, dim)`` for one vehicle: its path ``x`` leaving at a spread of
    delays up to ``delay_max`` (s), at full speed."""
    rows = np.repeat(np.asarray(x)[None], n, axis=0)
    # Quadratic spacing: most seeds leave early, a few wait long.
    rows[:, -2] = delay_max * np.linspace(0.0, 1.0, n) ** 2
    rows[:, -1] = 1.0
    return rows
