"""Finite-difference kinematics against closed forms: constant acceleration on an irregular grid
(exact), uniform circular motion (chord and second-difference closed forms), and a cusp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleetplan.verification.tracks import kinematics


def test_constant_acceleration_is_exact_on_an_irregular_grid():
    # p(t) = p0 + v0 t + a t^2 / 2: the second divided difference is a at every interior sample,
    # and a central difference is the velocity at the middle of its window.
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.05, size=60))
    p0, v0, a = np.array([1.0, -2.0]), np.array([0.8, 0.3]), np.array([-0.4, 0.9])
    p = p0 + v0 * t[:, None] + 0.5 * a * t[:, None] ** 2
    kin = kinematics(t, p, v_max=2.0)
    np.testing.assert_allclose(kin.accel, np.broadcast_to(a, kin.accel.shape), atol=1e-9)
    v_mid = v0 + a * (0.5 * (t[:-2] + t[2:]))[:, None]  # (K-2, 2)
    np.testing.assert_allclose(kin.velocity[1:-1], v_mid, atol=1e-12)
    # Chord speed: the mean velocity over the step is the velocity at its mid-time.
    v_step = v0 + a * kin.t_mid[:, None]
    np.testing.assert_allclose(kin.chord_speed, np.hypot(*v_step.T), atol=1e-12)
    # a_t and a_r split a along the central direction of motion.
    v_hat = v_mid / np.hypot(*v_mid.T)[:, None]
    np.testing.assert_allclose(kin.a_t, v_hat @ a, atol=1e-9)
    np.testing.assert_allclose(kin.a_r, np.abs(v_hat[:, 0] * a[1] - v_hat[:, 1] * a[0]), atol=1e-9)
    assert np.hypot(kin.a_t, kin.a_r) == pytest.approx(np.full(kin.a_t.shape, np.hypot(*a)))


def test_uniform_circular_motion_closed_forms():
    R, omega, h = 2.0, 0.7, 0.05  # m, rad/s, s
    t = np.arange(41) * h
    phi = omega * t
    p = R * np.stack([np.cos(phi), np.sin(phi)], -1)
    kin = kinematics(t, p, v_max=2.0)
    half = omega * h / 2
    # A chord spans 2 R sin(omega h / 2): its speed is below the true speed R omega.
    np.testing.assert_allclose(kin.chord_speed, 2 * R * math.sin(half) / h, rtol=1e-12)
    assert np.all(kin.chord_speed < R * omega)
    # The second difference points to the centre with |a| = 4 R sin^2(omega h / 2) / h^2.
    np.testing.assert_allclose(kin.a_r, 4 * R * math.sin(half) ** 2 / h**2, rtol=1e-9)
    np.testing.assert_allclose(kin.a_t, 0.0, atol=1e-9)
    np.testing.assert_allclose(kin.turn, omega * h, rtol=1e-9)
    assert kin.reliable.all()
    assert not kin.reversal.any()


def test_a_cusp_counts_all_acceleration_as_tangential():
    # Forward to x = 1 and back: the chords point apart at the turning sample.
    t = np.arange(5) * 0.1
    p = np.array([[0.0, 0.0], [0.6, 0.0], [1.0, 0.0], [0.7, 0.0], [0.2, 0.0]])
    kin = kinematics(t, p, v_max=10.0)
    assert kin.reversal.tolist() == [False, True, False]
    assert kin.turn[1] == pytest.approx(math.pi)
    assert kin.a_r[1] == 0.0
    assert kin.a_t[1] == pytest.approx(np.hypot(*kin.accel[1]))
    assert not kin.reliable[1]
