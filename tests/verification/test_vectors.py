"""Planar vector helpers: wrapping, unsigned angles, cross products."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleetplan.verification.vectors import angle_between, cross, norm, wrap


def test_wrap_maps_to_the_half_open_interval():
    angles = np.linspace(-10.0, 10.0, 2001)
    wrapped = wrap(angles)
    assert np.all((wrapped >= -math.pi) & (wrapped < math.pi))
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-12)
    assert wrap(math.pi) == pytest.approx(-math.pi)
    assert wrap(-math.pi) == pytest.approx(-math.pi)


def test_angle_between_is_unsigned_and_well_conditioned():
    a = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    b = np.array([[0.0, 3.0], [0.0, -3.0], [-1.0, 0.0], [1.0, 1e-10]])
    np.testing.assert_allclose(angle_between(a, b), [math.pi / 2, math.pi / 2, math.pi, 1e-10])
    # arccos of the normalised dot product would give 0 for the last pair.
    assert angle_between(a, b)[3] == pytest.approx(1e-10, rel=1e-12)


def test_norm_and_cross_over_the_last_axis():
    a = np.array([[[3.0, 4.0], [1.0, 0.0]]])  # (1, 2, 2)
    b = np.array([[[0.0, 1.0], [0.0, 1.0]]])
    assert norm(a).tolist() == [[5.0, 1.0]]
    assert cross(a, b).tolist() == [[3.0, 1.0]]
    assert cross(b, a).tolist() == [[-3.0, -1.0]]
