"""Settings of the path planner (particle swarm over Bezier paths) and of its cost."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AllowInfNan, Field, Strict

from fleetplan.model.fields import NonNegativeNumber, PositiveNumber, SchemaModel

__all__ = ["PlannerConfig"]


class PlannerConfig(SchemaModel):
    """Settings of the path planner (particle swarm over Bezier paths) and its cost.

    Attributes:
        seed: seed of the ``numpy.random.Generator`` behind every random draw (int >= 0).
        particles: swarm size (int >= 2).
        iterations: swarm iterations (int >= 1).
        method: ``"joint"`` optimises all vehicles in one swarm, ``"prioritized"`` one vehicle
            at a time against the already planned ones, ``"auto"`` lets the planner choose.
        cost: ``"makespan"`` minimises the latest finish time (plus conflict penalties);
            ``"paper"`` is the paper's eq. (1) with the weights ``k_*`` below.
        c0: inertia weight of the swarm update (>= 0).
        c1: cognitive (own best) acceleration coefficient (>= 0).
        c2: social (swarm best) acceleration coefficient (>= 0).
        velocity_clamp: largest particle step per iteration, as a fraction of each variable's
            range, in (0, 1].
        timing: whether to also search departure delays and speed scales: ``"on"``,
            ``"off"``, or ``"auto"`` (the planner decides).
        nodes_per_piece: samples per Bezier piece for the velocity profile (int >= 8).
        dt_check: time step (s) of the separation and clearance checks (> 0).
        time_limit: wall-clock budget (s, > 0), or ``None`` for no limit.
        k_t: eq. (1) weight of the travel time (>= 0).
        k_nd_restricted: eq. (1) weight of intrusions into the restricted (collision) zone.
        k_nd_safe: eq. (1) weight of intrusions into the safety zone (>= 0).
    """

    seed: Annotated[int, Strict(), Field(ge=0)] = 0
    particles: Annotated[int, Strict(), Field(ge=2)] = 30
    iterations: Annotated[int, Strict(), Field(ge=1)] = 50
    method: Literal["auto", "joint", "prioritized"] = "auto"
    cost: Literal["makespan", "paper"] = "makespan"
    c0: NonNegativeNumber = 1.0
    c1: NonNegativeNumber = 2.0
    c2: NonNegativeNumber = 2.0
    velocity_clamp: Annotated[float, Strict(), AllowInfNan(False), Field(gt=0, le=1)] = 0.2
    timing: Literal["auto", "off", "on"] = "auto"
    nodes_per_piece: Annotated[int, Strict(), Field(ge=8)] = 48
    dt_check: PositiveNumber = 0.02
    time_limit: PositiveNumber | None = None
    k_t: NonNegativeNumber = 1.0
    k_nd_restricted: NonNegativeNumber = 1000.0
    k_nd_safe: NonNegativeNumber = 10.0
