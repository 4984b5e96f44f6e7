"""The closest approach of relative chord motions: brute force, chunking and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleetplan.model.scenario import Limits
from fleetplan.verification import approach
from fleetplan.verification.approach import closest_over_intervals, max_acceleration


def test_closest_over_intervals_matches_brute_force_and_chunking(monkeypatch):
    rng = np.random.default_rng(7)
    K, n = 40, 30
    P = np.cumsum(rng.normal(scale=0.3, size=(n, K, 2)), axis=1)
    h = np.full(K - 1, 0.1)
    dev = np.zeros(n)
    res = closest_over_intervals(lambda idx: P[idx], n, h, dev)
    # Brute force: dense linear interpolation of every interval.
    s = np.linspace(0.0, 1.0, 2001)
    dense = P[:, :-1, None, :] + (P[:, 1:, None, :] - P[:, :-1, None, :]) * s[None, None, :, None]
    brute = np.hypot(dense[..., 0], dense[..., 1]).reshape(n, -1).min(axis=1)
    assert np.all(res.bound <= brute + 1e-12)
    assert np.allclose(res.bound, brute, atol=1e-3)
    assert np.allclose(res.sampled, np.hypot(P[..., 0], P[..., 1]).min(axis=1))
    monkeypatch.setattr(approach, "_PAIR_BUDGET", 3 * K)  # 3 items per chunk
    chunked = closest_over_intervals(lambda idx: P[idx], n, h, dev)
    assert np.array_equal(chunked.bound, res.bound)
    assert np.array_equal(chunked.bound_k, res.bound_k)


def test_closest_approach_of_two_passing_chords_is_closed_form():
    # Relative motion from (-1, d) to (1, d) in one step: closest d at the middle, and the
    # sampled closest hypot(1, d) at either end.
    d, h, dev = 0.3, 0.2, 0.5
    D = np.array([[[-1.0, d], [1.0, d]]])  # (1, K=2, 2)
    res = closest_over_intervals(lambda idx: D[idx], 1, np.array([h]), np.array([dev]))
    assert res.bound[0] == pytest.approx(d - dev * h**2, abs=1e-15)
    assert res.bound_k[0] == 0
    assert res.bound_s[0] == pytest.approx(0.5, abs=1e-15)
    assert res.sampled[0] == pytest.approx(math.hypot(1.0, d), abs=1e-15)


def test_a_resting_pair_keeps_its_distance():
    # No relative motion (E = 0): the fraction is 0 and the bound is the distance itself.
    D = np.tile([[2.0, 0.0]], (5, 1))[None]  # (1, 5, 2)
    res = closest_over_intervals(lambda idx: D[idx], 1, np.full(4, 0.1), np.zeros(1))
    assert res.bound[0] == 2.0
    assert res.bound_s[0] == 0.0


def test_max_acceleration_is_the_box_corner():
    limits = Limits(v_max=1.0, a_t_max=3.0, a_r_max=4.0, friction_ellipse=True)
    assert max_acceleration(limits) == pytest.approx(5.0, abs=1e-15)
