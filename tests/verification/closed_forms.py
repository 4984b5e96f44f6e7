"""Closed-form trajectories for the verifier's tests, sampled exactly; no planner involved.

Rest-to-rest (or v0-to-rest) trapezoid or triangle speed profiles along a straight line or a
circular arc, their cubic Bezier paths, and the two-vehicle scene every test starts from: v1
drives 5 m along x, v2 a half circle of radius ``R_ARC``.  A test corrupts one aspect and asserts
that exactly the expected checks fail.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario

V_MAX, A_T, A_R = 1.0, 0.5, 0.8
R_ARC = 1.5  # m: v2's half circle; a_r at cruise = V_MAX^2 / R_ARC = 0.667 < A_R
SEP = 0.5


# --- closed-form building blocks ------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Profile:
    """Rest-to-rest (or v0-to-rest) trapezoid/triangle speed profile over length ``L``."""

    L: float
    v: float
    a: float
    v0: float = 0.0

    @property
    def vc(self) -> float:
        # Triangle when the cruise speed cannot be reached.
        if (2 * self.v**2 - self.v0**2) / (2 * self.a) <= self.L:
            return self.v
        return math.sqrt((2 * self.a * self.L + self.v0**2) / 2)

    @property
    def t1(self) -> float:
        return (self.vc - self.v0) / self.a

    @property
    def t2(self) -> float:
        d_acc = (self.vc**2 - self.v0**2) / (2 * self.a)
        d_dec = self.vc**2 / (2 * self.a)
        return self.t1 + (self.L - d_acc - d_dec) / self.vc

    @property
    def T(self) -> float:
        return self.t2 + self.vc / self.a

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length, speed and its rate at times ``t`` ``(K,)``; at rest at L after T."""
        t = np.asarray(t, dtype=float)
        a, v0, vc, t1, t2, T = self.a, self.v0, self.vc, self.t1, self.t2, self.T
        s1 = v0 * t1 + 0.5 * a * t1**2
        s2 = s1 + vc * (t2 - t1)
        tau = np.clip(t - t2, 0.0, T - t2)
        s = np.where(
            t < t1,
            v0 * t + 0.5 * a * t**2,
            np.where(t < t2, s1 + vc * (t - t1), s2 + vc * tau - 0.5 * a * tau**2),
        )
        s = np.where(t >= T, self.L, s)
        sd = np.where(t < t1, v0 + a * t, np.where(t < t2, vc, np.maximum(vc - a * tau, 0.0)))
        sdd = np.where(t < t1, a, np.where(t < t2, 0.0, -a))
        sdd = np.where(t >= T, 0.0, sdd)
        return s, sd, sdd


@dataclasses.dataclass(frozen=True)
class Line:
    start: tuple[float, float]
    heading: float
    length: float

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions ``(K, 2)``, headings ``(K,)`` and signed curvatures ``(K,)`` at ``s``."""
        u = np.array([math.cos(self.heading), math.sin(self.heading)])
        return (
            np.asarray(self.start) + s[:, None] * u,
            np.full(s.shape, self.heading),
            np.zeros(s.shape),
        )

    def segments(self) -> np.ndarray:
        p0 = np.asarray(self.start, dtype=float)
        u = np.array([math.cos(self.heading), math.sin(self.heading)])
        return np.array(
            [[p0, p0 + u * self.length / 3, p0 + u * 2 * self.length / 3, p0 + u * self.length]]
        )


@dataclasses.dataclass(frozen=True)
class Arc:
    """Left-turning circular arc, centre ``c``, radius ``R``, from polar angle ``phi0``."""

    c: tuple[float, float]
    R: float
    phi0: float
    sweep: float

    @property
    def length(self) -> float:
        return self.R * self.sweep

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi = self.phi0 + s / self.R
        p = np.asarray(self.c) + self.R * np.stack([np.cos(phi), np.sin(phi)], -1)
        return p, phi + np.pi / 2, np.full(s.shape, 1.0 / self.R)

    def segments(self, pieces: int = 4) -> np.ndarray:
        """The standard cubic Bezier arc approximation, ``pieces`` equal sub-arcs, exact G1."""
        c = np.asarray(self.c, dtype=float)
        out = []
        edges = self.phi0 + np.linspace(0.0, self.sweep, pieces + 1)
        for alpha, beta in itertools.pairwise(edges):
            k = 4.0 / 3.0 * math.tan((beta - alpha) / 4.0) * self.R
            p0 = c + self.R * np.array([math.cos(alpha), math.sin(alpha)])
            p3 = c + self.R * np.array([math.cos(beta), math.sin(beta)])
            t0 = np.array([-math.sin(alpha), math.cos(alpha)])
            t3 = np.array([-math.sin(beta), math.cos(beta)])
            out.append([p0, p0 + k * t0, p3 - k * t3, p3])
        return np.array(out)


def grid(T: float, dt: float = 0.01) -> np.ndarray:
    """Uniform grid from 0 to exactly T (so that the makespan equals the latest finish)."""
    n = math.ceil(T / dt - 1e-9)
    return np.linspace(0.0, T, n + 1)


def drive(
    vid: str, route: Line | Arc, profile: Profile, t: np.ndarray, segments=None
) -> VehicleTrajectory:
    """Sample ``profile`` along ``route`` exactly at ``t``; reported v, a_t, a_r from the closed form."""
    s, sd, sdd = profile(t)
    p, heading, kappa = route.at(s)
    samples = Samples(t=t, x=p[:, 0], y=p[:, 1], heading=heading, v=sd, a_t=sdd, a_r=sd**2 * kappa)
    seg = route.segments() if segments is None else segments
    return VehicleTrajectory(
        id=vid,
        finish_time=profile.T,
        segments=seg,
        samples=samples,
        directions=(1,) * len(seg),
        path_length=route.length,
    )


def make_plan(trajectories: list[VehicleTrajectory], name: str = "verify-test") -> Plan:
    t = trajectories[0].samples.t
    return Plan(
        scenario=name,
        feasible=True,
        makespan=float(t[-1]),
        min_separation=0.0,
        dt=float(t[1] - t[0]),
        vehicles=tuple(trajectories),
    )


def scenario(**changes) -> Scenario:
    doc = {
        "name": "verify-test",
        "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R},
        "min_separation": SEP,
        "vehicles": [
            {"id": "v1", "start": [-5.0, 0.0, 0.0], "goal": [0.0, 0.0, 0.0], "radius": 0.2},
            {"id": "v2", "start": [0.0, 3.0, 0.0], "goal": [0.0, 6.0, math.pi], "radius": 0.2},
        ],
    }
    doc.update(changes)
    return Scenario.from_dict(doc)


V1_LINE = Line((-5.0, 0.0), 0.0, 5.0)
V2_ARC = Arc((0.0, 4.5), R_ARC, -math.pi / 2, math.pi)  # (0, 3) heading 0 -> (0, 6) heading pi
V1_PROFILE = Profile(5.0, V_MAX, A_T)  # accelerate 2 s, cruise 3 s, decelerate 2 s: T = 7
V2_PROFILE = Profile(V2_ARC.length, V_MAX, A_T)


def valid_plan(t: np.ndarray | None = None, v1_profile: Profile = V1_PROFILE) -> Plan:
    if t is None:
        t = grid(max(v1_profile.T, V2_PROFILE.T))
    return make_plan([drive("v1", V1_LINE, v1_profile, t), drive("v2", V2_ARC, V2_PROFILE, t)])


def failed_names(report) -> set[str]:
    return {c.name for c in report.violations}


def replace_samples(plan: Plan, vid: str, **arrays) -> Plan:
    vehicles = []
    for v in plan.vehicles:
        if v.id == vid:
            v = dataclasses.replace(v, samples=dataclasses.replace(v.samples, **arrays))
        vehicles.append(v)
    return dataclasses.replace(plan, vehicles=tuple(vehicles))
