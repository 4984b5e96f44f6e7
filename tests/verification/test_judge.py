"""Tests of the independent verifier on hand-built closed-form trajectories.

No planner is involved: trajectories are exact closed forms (a rest-to-rest trapezoid or
triangle speed profile along a straight line or a circular arc), sampled exactly.  Each test
corrupts one aspect and asserts that exactly the expected checks fail.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.verification.judge import CHECK_NAMES, _closest_over_intervals, verify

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


# --- a valid plan and the closed forms it must reproduce --------------------------------------
def test_valid_plan_passes_and_metrics_match_closed_forms():
    report = verify(scenario(), valid_plan())
    assert report.ok, report.summary()
    assert report.violations == ()
    m = report.metrics
    # Finite differences of exact samples are averages: they reach the limits, never exceed them.
    assert m["peak_speed"]["v1"] == pytest.approx(V_MAX, abs=1e-9)
    assert m["peak_speed"]["v1"] <= V_MAX + 1e-12
    assert m["peak_a_t"]["v1"] == pytest.approx(A_T, abs=1e-6)
    assert m["peak_a_t"]["v1"] <= A_T + 1e-9
    # Arc at cruise: a_r = v^2 / R, curvature 1 / R (Menger curvature is exact on a circle).
    assert m["peak_a_r"]["v2"] == pytest.approx(V_MAX**2 / R_ARC, rel=1e-4)
    assert m["peak_a_r"]["v2"] <= V_MAX**2 / R_ARC + 1e-9
    assert m["peak_curvature"]["v2"] == pytest.approx(1 / R_ARC, rel=1e-7)
    assert m["peak_yaw_rate"]["v2"] == pytest.approx(V_MAX / R_ARC, rel=1e-7)
    assert m["peak_a_r"]["v1"] == pytest.approx(0.0, abs=1e-6)
    # Samples lie on the exact circle; the 45-degree Bezier pieces are within 4.2e-6 R of it.
    assert m["path_deviation"]["v2"] < 1e-5
    assert m["closest_pair"] == "v1-v2"
    p1, p2 = (v.samples.positions for v in valid_plan().vehicles)
    assert m["closest_approach"] == pytest.approx(np.hypot(*(p1 - p2).T).min(), abs=1e-12)
    assert m["closest_approach_bound"] <= m["closest_approach"]
    names = {c.name for c in report.checks}
    assert {"speed", "accel.tangential", "separation", "path.on_path"} <= names
    assert names <= set(CHECK_NAMES)


def test_report_round_trip_and_summary():
    plan = valid_plan()
    from_dict = verify(scenario(), plan.to_dict())
    assert from_dict.ok
    text = json.dumps(from_dict.to_dict())  # JSON-safe: no NaN, no numpy types
    assert '"ok": true' in text
    assert "OK" in from_dict.summary()
    with pytest.raises(ValueError, match="rel_tol"):
        verify(scenario(), plan, rel_tol=-1.0)


def test_verifier_imports_nothing_of_what_it_judges():
    code = (
        "import json, sys, fleetplan.verification.judge; "
        "print(json.dumps([m for m in sys.modules if m.startswith('fleetplan')]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout))
    assert loaded <= {
        "fleetplan",
        "fleetplan.model",
        "fleetplan.model.result",
        "fleetplan.model.scenario",
        "fleetplan.verification",
        "fleetplan.verification.judge",
    }


# --- kinematic violations ---------------------------------------------------------------------
def test_speed_too_high_is_caught_alone():
    fast = Profile(5.0, 1.25 * V_MAX, A_T)  # consistent reported arrays: only the speed is wrong
    report = verify(scenario(), valid_plan(v1_profile=fast))
    assert failed_names(report) == {"speed"}
    (chk,) = report.failed("speed")
    assert chk.vehicle == "v1"
    assert chk.worst == pytest.approx(1.25, abs=1e-9)
    assert chk.limit == V_MAX
    # Mid-cruise of the fast profile.
    assert fast.t1 <= chk.time <= fast.t2


def test_time_scaled_plan_breaks_speed_and_accelerations():
    plan = valid_plan()
    f = 0.8  # same positions, 25 % faster clock: v / 0.8, a / 0.64
    vehicles = []
    for v in plan.vehicles:
        s = v.samples
        samples = Samples(
            t=s.t * f,
            x=s.x,
            y=s.y,
            heading=s.heading,
            v=s.v / f,
            a_t=s.a_t / f**2,
            a_r=s.a_r / f**2,
        )
        vehicles.append(dataclasses.replace(v, samples=samples, finish_time=v.finish_time * f))
    scaled = dataclasses.replace(
        plan, vehicles=tuple(vehicles), dt=plan.dt * f, makespan=plan.makespan * f
    )
    report = verify(scenario(), scaled)
    # The first and last steps cover more than a_t_max dt^2 / 2 too: they are not "from rest".
    assert failed_names(report) == {
        "speed",
        "accel.tangential",
        "accel.radial",
        "rest.start",
        "rest.goal",
    }
    assert report.failed("accel.tangential")[0].worst == pytest.approx(A_T / f**2, rel=1e-6)


def test_velocity_kink_is_an_acceleration_spike():
    # Replace part of the acceleration phase by linear interpolation: constant speed in between,
    # so the speed jumps (by -0.25 and +0.25 m/s) at both ends of the window.
    plan = valid_plan()
    x = plan.vehicle("v1").samples.x.copy()
    x[50:151] = np.linspace(x[50], x[150], 101)
    report = verify(scenario(), replace_samples(plan, "v1", x=x))
    # The closed-form reported speed no longer matches the samples at the kinks either.
    assert failed_names(report) == {"accel.tangential", "reported.v"}
    chk = report.failed("accel.tangential")[0]
    assert chk.worst == pytest.approx(0.25 / 0.01, rel=0.05)
    assert chk.time == pytest.approx(0.5, abs=0.011) or chk.time == pytest.approx(1.5, abs=0.011)


def test_jittered_sample_is_a_radial_spike():
    plan = valid_plan()
    y = plan.vehicle("v1").samples.y.copy()
    y[350] += 1e-4  # 0.1 mm sideways: a_r ~ 2e-4 / dt^2 = 2 m/s^2 at that sample
    report = verify(scenario(), replace_samples(plan, "v1", y=y))
    assert failed_names(report) == {"accel.radial"}
    chk = report.failed("accel.radial")[0]
    assert chk.worst == pytest.approx(2e-4 / 0.01**2, rel=1e-3)
    assert chk.time == pytest.approx(plan.vehicle("v1").samples.t[350])


def test_friction_ellipse_couples_the_accelerations():
    # v2 accelerates at a_t_max while already turning: inside the box, outside the ellipse.
    limits = {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R, "friction_ellipse": True}
    report = verify(scenario(limits=limits), valid_plan())
    assert failed_names(report) == {"accel.friction_ellipse"}
    assert report.failed("accel.friction_ellipse")[0].vehicle == "v2"


@pytest.mark.parametrize(
    ("key", "ok_limit", "bad_limit"), [("curvature_max", 0.7, 0.6), ("yaw_rate_max", 0.7, 0.6)]
)
def test_curvature_and_yaw_rate_limits(key, ok_limit, bad_limit):
    # On v2's arc curvature is 1/1.5 = 0.667 1/m and the yaw rate at cruise 0.667 rad/s.
    base = {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R}
    plan = valid_plan()
    assert verify(scenario(limits={**base, key: ok_limit}), plan).ok
    report = verify(scenario(limits={**base, key: bad_limit}), plan)
    name = key.removesuffix("_max")
    assert failed_names(report) == {name}
    assert report.failed(name)[0].worst == pytest.approx(1 / R_ARC, rel=1e-6)


# --- poses and rest ---------------------------------------------------------------------------
def test_wrong_start_pose():
    vehicles = [
        {"id": "v1", "start": [-5.0, 0.05, 0.0], "goal": [0.0, 0.0, 0.0], "radius": 0.2},
        {"id": "v2", "start": [0.0, 3.0, 0.0], "goal": [0.0, 6.0, -math.pi], "radius": 0.2},
    ]  # v2's goal heading written as -pi: the same angle, must pass
    report = verify(scenario(vehicles=vehicles), valid_plan())
    assert failed_names(report) == {"pose.start_position", "path.endpoints", "schedule"}
    assert all(c.vehicle == "v1" for c in report.violations)
    assert report.failed("pose.start_position")[0].worst == pytest.approx(0.05)

    vehicles[0]["start"] = [-5.0, 0.0, 0.1]
    report = verify(scenario(vehicles=vehicles), valid_plan())
    assert failed_names(report) == {"pose.start_heading", "path.end_headings"}


def test_not_at_rest_at_start():
    rolling = Profile(5.0, V_MAX, A_T, v0=0.5)  # starts at 0.5 m/s
    report = verify(scenario(), valid_plan(v1_profile=rolling))
    assert failed_names(report) == {"rest.start"}
    assert report.failed("rest.start")[0].worst == pytest.approx(0.5 * 0.01, rel=0.02)


# --- separation -------------------------------------------------------------------------------
def crossing(offset: float, dt: float = 0.05) -> tuple[Scenario, Plan, float]:
    """Two vehicles on parallel lanes ``offset`` apart, head-on, meeting mid-interval."""
    T = 6.05  # = 121 steps of 0.05 s: they meet at T/2, halfway between two samples
    L = T - V_MAX / A_T  # trapezoid duration is L / v + v / a
    prof = Profile(L, V_MAX, A_T)
    assert prof.T == pytest.approx(T)
    t = np.linspace(0.0, prof.T, 122)
    a = drive("a", Line((0.0, 0.0), 0.0, L), prof, t)
    b = drive("b", Line((L, offset), math.pi, L), prof, t)
    sc = Scenario.from_dict(
        {
            "name": "crossing",
            "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R},
            "min_separation": SEP,
            "vehicles": [
                {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [L, 0.0, 0.0]},
                {"id": "b", "start": [L, offset, math.pi], "goal": [0.0, offset, math.pi]},
            ],
        }
    )
    return sc, make_plan([a, b], name="crossing"), prof.T


def test_separation_between_samples_is_caught():
    sc, plan, T = crossing(offset=0.498)
    pa, pb = plan.vehicles[0].samples.positions, plan.vehicles[1].samples.positions
    sampled = np.min(np.hypot(*(pa - pb).T))
    # A sampled-only check would pass: at the nearest samples they are 0.05 m short of meeting.
    assert sampled == pytest.approx(math.hypot(0.498, 0.1 / 2), abs=1e-9)
    assert sampled > SEP
    report = verify(sc, plan)
    assert failed_names(report) == {"separation"}
    (chk,) = report.failed("separation")
    assert chk.vehicle == "a-b"
    assert chk.limit == SEP
    assert chk.time == pytest.approx(T / 2, abs=1e-9)
    a_max = math.hypot(A_T, A_R)
    assert chk.worst == pytest.approx(0.498 - 2 * a_max * 0.05**2 / 8, abs=1e-9)


def test_separation_closed_form_when_clear():
    sc, plan, T = crossing(offset=0.6)
    report = verify(sc, plan)
    assert report.ok, report.summary()
    m = report.metrics
    assert m["closest_approach"] == pytest.approx(math.hypot(0.6, 0.05), abs=1e-9)
    assert m["closest_approach_bound"] == pytest.approx(
        0.6 - 2 * math.hypot(A_T, A_R) * 0.05**2 / 8, abs=1e-9
    )
    assert m["closest_bound_time"] == pytest.approx(T / 2, abs=1e-9)


def test_closest_over_intervals_matches_brute_force_and_chunking(monkeypatch):
    rng = np.random.default_rng(7)
    K, n = 40, 30
    P = np.cumsum(rng.normal(scale=0.3, size=(n, K, 2)), axis=1)
    h = np.full(K - 1, 0.1)
    dev = np.zeros(n)
    res = _closest_over_intervals(lambda idx: P[idx], n, h, dev)
    # Brute force: dense linear interpolation of every interval.
    s = np.linspace(0.0, 1.0, 2001)
    dense = P[:, :-1, None, :] + (P[:, 1:, None, :] - P[:, :-1, None, :]) * s[None, None, :, None]
    brute = np.hypot(dense[..., 0], dense[..., 1]).reshape(n, -1).min(axis=1)
    assert np.all(res.bound <= brute + 1e-12)
    assert np.allclose(res.bound, brute, atol=1e-3)
    assert np.allclose(res.sampled, np.hypot(P[..., 0], P[..., 1]).min(axis=1))
    import fleetplan.verification.judge as verify_module

    monkeypatch.setattr(verify_module, "_PAIR_BUDGET", 3 * K)  # 3 items per chunk
    chunked = _closest_over_intervals(lambda idx: P[idx], n, h, dev)
    assert np.array_equal(chunked.bound, res.bound)
    assert np.array_equal(chunked.bound_k, res.bound_k)


# --- obstacles and workspace ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("obstacle", "clearance"),
    [
        ({"circle": {"center": [-2.5, 0.5], "radius": 0.25}}, 0.05),
        ({"circle": {"center": [-2.5, 0.5], "radius": 0.35}}, -0.05),
        ({"polygon": [[-3.0, 0.25], [-2.0, 0.25], [-2.0, 0.6], [-3.0, 0.6]]}, 0.05),
        ({"polygon": [[-3.0, 0.15], [-2.0, 0.15], [-2.0, 0.6], [-3.0, 0.6]]}, -0.05),
    ],
)
def test_obstacle_clearance(obstacle, clearance):
    report = verify(scenario(obstacles=[obstacle]), valid_plan())
    chk = next(c for c in report.checks if c.name == "obstacle" and c.vehicle == "v1")
    chord_bound = math.hypot(A_T, A_R) * 0.01**2 / 8
    assert chk.worst == pytest.approx(clearance - chord_bound, abs=1e-9)
    assert report.metrics["min_clearance_vehicle"] == "v1"
    if clearance > 0:
        assert report.ok, report.summary()
    else:
        assert failed_names(report) == {"obstacle"}
        assert not chk.ok
    if "circle" in obstacle:
        # v1 passes x = -2.5 mid-cruise: 1 m of acceleration, then 1.5 m at 1 m/s.
        assert chk.time == pytest.approx(2.0 + 1.5, abs=0.01)


def test_workspace_left_between_start_and_goal():
    # v2's half circle bulges to x = 1.5 (+ radius 0.2) while its start and goal sit at x = 0.
    assert verify(scenario(workspace=[-6.0, -1.0, 2.0, 7.0]), valid_plan()).ok
    report = verify(scenario(workspace=[-6.0, -1.0, 1.6, 7.0]), valid_plan())
    assert failed_names(report) == {"workspace"}
    (chk,) = report.failed("workspace")
    assert chk.vehicle == "v2"
    # The nearest sample is within half a step (0.0033 rad) of x = 1.5: 1.5 (1 - cos) < 1e-5 m.
    assert chk.worst == pytest.approx(
        1.6 - 1.5 - 0.2 - math.hypot(A_T, A_R) * 0.01**2 / 8, abs=1e-5
    )
    # At x = 1.5 a quarter of the way round, 1.5 * pi / 2 = 2.36 m along: t = 2 + 1.36 s.
    assert chk.time == pytest.approx(2.0 + (R_ARC * math.pi / 2 - 1.0), abs=0.01)


# --- path and heading -------------------------------------------------------------------------
def test_sample_off_the_reported_path():
    # Report a path bent 3 mm sideways in the middle (two pieces, still G1 and along the poses).
    m = np.array([-2.5, 3e-3])
    seg = np.array(
        [
            [[-5.0, 0.0], [-4.0, 0.0], [-3.5, 3e-3], m],
            [m, [-1.5, 3e-3], [-1.0, 0.0], [0.0, 0.0]],
        ]
    )
    plan = valid_plan()
    t = plan.vehicles[0].samples.t
    bent = drive("v1", V1_LINE, V1_PROFILE, t, segments=seg)
    report = verify(scenario(), make_plan([bent, plan.vehicles[1]]))
    assert failed_names(report) == {"path.on_path"}
    assert report.failed("path.on_path")[0].worst == pytest.approx(3e-3, rel=0.05)


def test_path_pieces_must_join_g1():
    plan = valid_plan()
    seg = plan.vehicle("v2").segments.copy()
    seg[1, 1] += [0.0, 0.01]  # turn the start handle of the second piece: a corner at the join
    v2 = dataclasses.replace(plan.vehicle("v2"), segments=seg)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert "path.g1" in failed_names(report)
    assert failed_names(report) <= {"path.g1", "path.on_path"}
    seg = plan.vehicle("v2").segments.copy()
    seg[2, 0] += [1e-6, 0.0]  # a gap of 1 um between pieces
    v2 = dataclasses.replace(plan.vehicle("v2"), segments=seg)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert "path.continuity" in failed_names(report)


def test_heading_glitch():
    plan = valid_plan()
    heading = plan.vehicle("v1").samples.heading.copy()
    heading[350] += 0.6
    report = verify(scenario(), replace_samples(plan, "v1", heading=heading))
    assert failed_names(report) == {"heading.continuity", "heading.direction"}
    assert report.failed("heading.continuity")[0].worst == pytest.approx(0.6)


def cusp_plan(report_motion_heading: bool = False) -> tuple[Plan, dict]:
    """Forward 1 m along x, stop, reverse 0.5 m: a cusp in the middle of a sampling interval."""
    fwd, back = Profile(1.0, V_MAX, A_T), Profile(0.5, V_MAX, A_T)
    t = grid(fwd.T + back.T)
    s1, v1, a1 = fwd(t)
    s2, v2, a2 = back(np.maximum(t - fwd.T, 0.0))
    rev = t > fwd.T
    x = np.where(rev, 1.0 - s2, s1)
    v = np.where(rev, -v2, v1)  # signed speed along the body
    a_t = np.where(rev, -a2, a1)
    heading = np.where(rev & report_motion_heading, np.pi, 0.0)
    if report_motion_heading:
        v = np.abs(v)
    samples = Samples(
        t=t, x=x, y=np.zeros_like(t), heading=heading, v=v, a_t=a_t, a_r=np.zeros_like(t)
    )
    seg = np.array(
        [
            [[0.0, 0.0], [1 / 3, 0.0], [2 / 3, 0.0], [1.0, 0.0]],
            [[1.0, 0.0], [5 / 6, 0.0], [2 / 3, 0.0], [0.5, 0.0]],
        ]
    )
    traj = VehicleTrajectory(
        id="c",
        finish_time=fwd.T + back.T,
        segments=seg,
        samples=samples,
        directions=(1, -1),
        path_length=1.5,
    )
    doc = {
        "name": "cusp",
        "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R, "allow_reverse": True},
        "vehicles": [{"id": "c", "start": [0.0, 0.0, 0.0], "goal": [0.5, 0.0, 0.0]}],
    }
    return make_plan([traj], name="cusp"), doc


def test_reverse_gear_cusp():
    plan, doc = cusp_plan()
    assert np.all(np.diff(plan.vehicles[0].samples.t) > 0)
    report = verify(Scenario.from_dict(doc), plan)
    assert report.ok, report.summary()
    # Reversing when the scenario forbids it.
    doc["limits"]["allow_reverse"] = False
    assert failed_names(verify(Scenario.from_dict(doc), plan)) == {"reverse"}


def test_heading_must_stay_continuous_across_a_cusp():
    # A planner that reports the direction of motion instead of the body heading: it flips by pi
    # at the cusp, and the final heading is wrong.
    plan, doc = cusp_plan(report_motion_heading=True)
    report = verify(Scenario.from_dict(doc), plan)
    assert failed_names(report) == {"heading.continuity", "pose.goal_heading"}
    assert report.failed("heading.continuity")[0].worst == pytest.approx(math.pi)


# --- structure --------------------------------------------------------------------------------
def test_missing_vehicle():
    plan = valid_plan()
    report = verify(scenario(), dataclasses.replace(plan, vehicles=plan.vehicles[:1]))
    assert failed_names(report) == {"structure.vehicles"}
    assert "v2" in report.failed("structure.vehicles")[0].message


def test_non_uniform_time_grid():
    t = grid(7.0)
    t[300] += 0.3 * (t[1] - t[0])  # positions re-sampled exactly at the shifted time
    report = verify(scenario(), valid_plan(t=t))
    assert failed_names(report) == {"structure.time_grid"}
    assert {c.vehicle for c in report.violations} == {"v1", "v2"}
    assert report.failed("structure.time_grid")[0].worst == pytest.approx(0.3, rel=1e-6)


def test_broken_arrays_and_makespan():
    plan = valid_plan()
    x = plan.vehicle("v2").samples.x.copy()
    x[5] = np.nan
    report = verify(scenario(), replace_samples(plan, "v2", x=x))
    assert failed_names(report) == {"structure.arrays"}
    report = verify(scenario(), dataclasses.replace(plan, makespan=plan.makespan + 0.5))
    assert failed_names(report) == {"structure.time_grid", "structure.makespan"}


def test_vehicles_on_different_grids_cannot_be_separated():
    plan = valid_plan()
    t2 = grid(7.0, dt=0.02)
    v2 = drive("v2", V2_ARC, V2_PROFILE, t2)
    report = verify(scenario(), dataclasses.replace(plan, vehicles=(plan.vehicles[0], v2)))
    assert failed_names(report) == {"structure.time_grid", "separation"}
    assert report.failed("separation")[0].vehicle == "v2"


def test_many_vehicles_fast_enough():
    # 60 vehicles on parallel lanes 1 m apart; 1770 pairs x 701 samples.
    n = 60
    t = grid(V1_PROFILE.T)
    trajs = [drive(f"u{i}", Line((-5.0, float(i)), 0.0, 5.0), V1_PROFILE, t) for i in range(n)]
    sc = Scenario.from_dict(
        {
            "name": "lanes",
            "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R},
            "min_separation": SEP,
            "vehicles": [
                {"id": f"u{i}", "start": [-5.0, float(i), 0.0], "goal": [0.0, float(i), 0.0]}
                for i in range(n)
            ],
        }
    )
    report = verify(sc, make_plan(trajs, name="lanes"))
    assert report.ok, report.summary()
    assert report.metrics["closest_approach"] == pytest.approx(1.0)
