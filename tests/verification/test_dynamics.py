"""Speed, accelerations, friction ellipse, yaw rate and curvature from the samples: each
violation of a closed-form trajectory is caught alone, at the right value and time."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from verification.closed_forms import (
    A_R,
    A_T,
    R_ARC,
    V_MAX,
    Profile,
    failed_names,
    replace_samples,
    scenario,
    valid_plan,
)

from fleetplan.model.result import Samples, VehicleTrajectory
from fleetplan.model.scenario import Limits
from fleetplan.verification.dynamics import dynamics_checks
from fleetplan.verification.judge import verify
from fleetplan.verification.tolerances import Tol
from fleetplan.verification.tracks import Track, kinematics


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


def circle_track(R: float, omega: float, h: float, turns: float = 0.5):
    """A vehicle on a circle of radius ``R`` at constant yaw rate ``omega``, sampled every ``h``."""
    t = np.arange(round(turns * 2 * math.pi / (omega * h)) + 1) * h
    phi = omega * t
    p = R * np.stack([np.cos(phi), np.sin(phi)], -1)
    samples = Samples(
        t=t,
        x=p[:, 0],
        y=p[:, 1],
        heading=phi + math.pi / 2,
        v=np.full(t.shape, R * omega),
        a_t=np.zeros_like(t),
        a_r=np.full(t.shape, R * omega**2),
    )
    seg = np.zeros((1, 4, 2))  # the path is not looked at by the dynamics checks
    traj = VehicleTrajectory(
        id="c", finish_time=float(t[-1]), segments=seg, samples=samples, directions=(1,)
    )
    return Track(index=0, id="c", traj=traj, t=t, p=p)


def test_circle_at_constant_speed_closed_forms():
    R, omega, h = 2.0, 0.4, 0.05
    track = circle_track(R, omega, h)
    limits = Limits(v_max=1.0, a_t_max=0.5, a_r_max=0.5, yaw_rate_max=omega, curvature_max=1 / R)
    kin = kinematics(track.t, track.p, limits.v_max)
    checks, metrics = dynamics_checks(track, limits, kin, Tol(rel=0.0, pos=0.0, noise=1e-9))
    assert [c.name for c in checks] == [
        "speed",
        "accel.tangential",
        "accel.radial",
        "yaw_rate",
        "curvature",
        "reported.v",
    ]
    assert all(c.ok for c in checks), [c.message for c in checks if not c.ok]
    # Chord speed 2 R sin(omega h / 2) / h, a second difference 4 R sin^2(omega h / 2) / h^2:
    # both averages, both just below the true R omega and R omega^2.
    half = omega * h / 2
    assert metrics["peak_speed"] == pytest.approx(2 * R * math.sin(half) / h, rel=1e-12)
    assert metrics["peak_speed"] < R * omega
    assert metrics["peak_a_r"] == pytest.approx(4 * R * math.sin(half) ** 2 / h**2, rel=1e-9)
    assert metrics["peak_a_r"] < R * omega**2
    # Menger curvature and chord turn rate are exact on an arc.
    assert metrics["peak_curvature"] == pytest.approx(1 / R, rel=1e-9)
    assert metrics["peak_yaw_rate"] == pytest.approx(omega, rel=1e-9)
    assert metrics["peak_a_t"] == pytest.approx(0.0, abs=1e-9)


def test_speed_limit_is_judged_on_chord_speeds():
    # The true speed R omega = 0.8 m/s sits exactly at v_max; chord speeds are below it.
    R, omega, h = 2.0, 0.4, 0.05
    track = circle_track(R, omega, h)
    kin = kinematics(track.t, track.p, 0.8)
    tol = Tol(rel=0.0, pos=0.0, noise=0.0)
    chord = 2 * R * math.sin(omega * h / 2) / h
    for v_max, ok in ((0.8, True), (chord * (1 - 1e-9), False)):
        limits = Limits(v_max=v_max, a_t_max=1.0, a_r_max=1.0)
        (speed, *_), _ = dynamics_checks(track, limits, kin, tol)
        assert speed.name == "speed"
        assert speed.ok is ok
        assert speed.worst == pytest.approx(chord, rel=1e-12)
