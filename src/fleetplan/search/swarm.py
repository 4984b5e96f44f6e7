"""Particle swarm optimisation (paper eqs. 25-26), vectorised over the swarm.

Eq. (26): dx(k+1) = c0 dx(k) + c1 r1 (pbest - x(k)) + c2 r2 (gbest - x(k));
eq. (25): x(k+1) = x(k) + dx(k+1), with r1, r2 uniform in [0, 1] (drawn per particle and per
dimension). With the paper's c0 = 1 the swarm has no damping, so two safeguards keep it bounded:

* velocity clamping: |dx_d| <= clamp * (upper_d - lower_d), where ``clamp`` falls linearly from
  ``velocity_clamp`` to a tenth of it over the run, so late iterations search locally;
* absorbing bounds: a coordinate leaving [lower, upper] is put back on the bound and its velocity
  component is zeroed.

The objective is called once per iteration with the whole swarm, ``(n_particles, dim)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Objective = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True)
class SwarmSettings:
    particles: int = 30
    iterations: int = 50
    c0: float = 1.0  # inertia (eq. 26)
    c1: float = 2.0  # cognitive
    c2: float = 2.0  # social
    velocity_clamp: float = 0.2  # fraction of each variable's range
    #: Stop early once the best cost is below ``settled_below`` (a feasible plan) and has not
    #: improved by more than 1e-4 (relative) for this many iterations; None: run them all.
    patience: int | None = None
    settled_below: float = float("inf")


@dataclass(frozen=True)
class SwarmResult:
    """``best_x`` ``(dim,)``; ``history`` ``(iterations + 1,)`` best cost after each step."""

    best_x: FloatArray
    best_cost: float
    history: FloatArray
    evaluations: int
    iterations: int
    stopped_early: bool


def minimise(
    objective: Objective,
    lower: FloatArray,
    upper: FloatArray,
    settings: SwarmSettings,
    rng: np.random.Generator,
    *,
    initial: FloatArray | None = None,
    on_iteration: Callable[[int, float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> SwarmResult:
    """Minimise ``objective`` over the box [lower, upper] (each ``(dim,)``).

    ``initial`` ``(n0, dim)`` seeds the first rows of the swarm (clipped into the box; rows past
    ``settings.particles`` are dropped); the rest start uniformly at random. ``on_iteration(k,
    best_cost)`` is called after every iteration, ``should_stop()`` before each one: a True
    ends the search with the best found so far.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    span = upper - lower
    n, dim = settings.particles, lower.size
    x = lower + rng.random((n, dim)) * span
    if initial is not None and len(initial):
        init = np.clip(np.asarray(initial, dtype=float)[:n], lower, upper)
        x[: len(init)] = init
    dx = (rng.random((n, dim)) - 0.5) * settings.velocity_clamp * span

    cost = np.asarray(objective(x), dtype=float)
    evaluations = n
    pbest, pbest_cost = x.copy(), cost.copy()
    g = int(np.argmin(cost))
    gbest, gbest_cost = x[g].copy(), float(cost[g])
    history = [gbest_cost]
    stopped = False
    k = 0
    for k in range(1, settings.iterations + 1):
        if should_stop is not None and should_stop():
            stopped = True
            k -= 1
            break
        x, dx = _step(x, dx, pbest, gbest, (lower, upper), settings, k, rng)
        cost = np.asarray(objective(x), dtype=float)
        evaluations += n
        better = cost < pbest_cost
        pbest[better] = x[better]
        pbest_cost[better] = cost[better]
        g = int(np.argmin(pbest_cost))
        if pbest_cost[g] < gbest_cost:
            gbest, gbest_cost = pbest[g].copy(), float(pbest_cost[g])
        history.append(gbest_cost)
        if on_iteration is not None:
            on_iteration(k, gbest_cost)
        if _settled(history, settings, k):
            break
    return SwarmResult(gbest, gbest_cost, np.asarray(history), evaluations, k, stopped)


def _step(
    x: FloatArray,
    dx: FloatArray,
    pbest: FloatArray,
    gbest: FloatArray,
    box: tuple[FloatArray, FloatArray],
    settings: SwarmSettings,
    k: int,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray]:
    """Iteration ``k`` (from 1) of eqs. (25-26) on positions ``x`` and velocities ``dx``
    ``(n, dim)``: the new pair, clamped and kept in ``box`` = (lower, upper)."""
    lower, upper = box
    span = upper - lower
    frac = (k - 1) / max(settings.iterations - 1, 1)
    vmax = settings.velocity_clamp * (1.0 - 0.9 * frac) * span
    r1 = rng.random(x.shape)
    r2 = rng.random(x.shape)
    dx = settings.c0 * dx + settings.c1 * r1 * (pbest - x) + settings.c2 * r2 * (gbest - x)
    dx = np.clip(dx, -vmax, vmax)
    x = x + dx
    out = (x < lower) | (x > upper)
    x = np.clip(x, lower, upper)
    dx[out] = 0.0
    return x, dx


def _settled(history: list[float], settings: SwarmSettings, k: int) -> bool:
    """Whether the best cost (``history[-1]``) is feasible and has not improved by more than
    1e-4 (relative) in the last ``settings.patience`` iterations."""
    p = settings.patience
    best = history[-1]
    return (
        p is not None
        and k > p
        and best < settings.settled_below
        and history[-1 - p] - best <= 1e-4 * abs(history[-1 - p])
    )
