"""geometry.encoding: a vehicle's slice of a particle as a chain of cubic pieces and a timing.

Checked exactly where the formulas are exact (every piece's end points are the poses it was
given, joins are shared, the inner control points lie at d1 and d2 along the end headings,
eqs. 6-7) and to rounding where a trigonometric function is involved; :meth:`encode` inverts
:meth:`decode`.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan.geometry.bezier import CubicBezier
from fleetplan.geometry.encoding import (
    D_MAX_FRACTION,
    D_MIN_FRACTION,
    SCALE_MIN,
    VehicleEncoding,
)

START = np.array([0.0, 0.0, 0.3])
GOAL = np.array([8.0, 3.0, -0.4])
VIA = np.array([[2.5, 1.5, 0.6], [5.5, 2.0, -2.9]])
HALF = np.array([[0.5, 0.5, 0.4], [0.5, 0.5, 0.4]])


def chain(directions: tuple[int, ...], *, timing: bool = True) -> VehicleEncoding:
    """Three pieces through two via-points, driven in ``directions``."""
    return VehicleEncoding(START, GOAL, VIA, HALF, directions, timing, 4.0)


def random_particles(enc: VehicleEncoding, rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = enc.bounds()
    return rng.uniform(lo, hi, size=(n, enc.dim))


def unit(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


DIRECTIONS = [(1, 1, 1), (1, -1, 1), (-1, -1, -1), (-1, 1, 1)]


@pytest.mark.parametrize("timing", [False, True])
def test_layout_dim_bounds_and_initial_agree(timing: bool) -> None:
    enc = chain((1, -1, 1), timing=timing)
    assert enc.pieces == 3 and enc.n_via == 2
    assert enc.dim == 2 * 3 + 3 * 2 + (2 if timing else 0)
    lo, hi = enc.bounds()
    x0 = enc.initial()
    assert lo.shape == hi.shape == x0.shape == (enc.dim,)
    assert np.all(lo <= x0) and np.all(x0 <= hi)
    chords = np.linalg.norm(np.diff(enc.poses()[:, :2], axis=0), axis=-1)
    np.testing.assert_array_equal(lo[:6], D_MIN_FRACTION * np.repeat(chords, 2))
    np.testing.assert_array_equal(hi[:6], D_MAX_FRACTION * np.repeat(chords, 2))
    np.testing.assert_array_equal(lo[6:12], (VIA - HALF).ravel())
    np.testing.assert_array_equal(hi[6:12], (VIA + HALF).ravel())
    if timing:
        np.testing.assert_array_equal(lo[-2:], [0.0, SCALE_MIN])
        np.testing.assert_array_equal(hi[-2:], [4.0, 1.0])
        np.testing.assert_array_equal(x0[-2:], [0.0, 1.0])  # no delay, full speed


@pytest.mark.parametrize("timing", [False, True])
def test_decode_shapes_and_timing(timing: bool) -> None:
    enc = chain((1, 1, 1), timing=timing)
    x = random_particles(enc, np.random.default_rng(0), 7)
    cp, delay, scale = enc.decode(x)
    assert cp.shape == (7, 3, 4, 2) and delay.shape == scale.shape == (7,)
    if timing:
        np.testing.assert_array_equal(delay, x[:, -2])
        np.testing.assert_array_equal(scale, x[:, -1])
    else:
        np.testing.assert_array_equal(delay, np.zeros(7))
        np.testing.assert_array_equal(scale, np.ones(7))
    # One particle as a vector is a batch of one.
    one, _, _ = enc.decode(x[0])
    np.testing.assert_array_equal(one, cp[:1])


@pytest.mark.parametrize("directions", DIRECTIONS)
def test_decode_endpoints_and_joins_are_exact(directions: tuple[int, ...]) -> None:
    enc = chain(directions)
    x = random_particles(enc, np.random.default_rng(1), 20)
    cp, _, _ = enc.decode(x)
    via = x[:, 6:12].reshape(20, 2, 3)
    np.testing.assert_array_equal(cp[:, 0, 0], np.broadcast_to(START[:2], (20, 2)))
    np.testing.assert_array_equal(cp[:, -1, 3], np.broadcast_to(GOAL[:2], (20, 2)))
    # Each via-point is the end of one piece and the start of the next (the chain is joined).
    np.testing.assert_array_equal(cp[:, :-1, 3], via[..., :2])
    np.testing.assert_array_equal(cp[:, 1:, 0], via[..., :2])


@pytest.mark.parametrize("directions", DIRECTIONS)
def test_decode_inner_points_lie_along_the_headings(directions: tuple[int, ...]) -> None:
    """Eqs. (6)-(7): X1 = X0 + d1 t0 and X2 = X3 - d2 t3, with t the unit tangent: the body
    heading forward, the heading turned by pi in reverse. Hence the chain is G1 at every join."""
    enc = chain(directions)
    x = random_particles(enc, np.random.default_rng(2), 20)
    cp, _, _ = enc.decode(x)
    d = x[:, :6].reshape(20, 3, 2)
    via = x[:, 6:12].reshape(20, 2, 3)
    heading = np.concatenate(
        [np.full((20, 1), START[2]), via[..., 2], np.full((20, 1), GOAL[2])], axis=1
    )  # (P, pieces + 1): the body heading at every pose of the chain
    sign = np.asarray(directions, dtype=float)[None, :, None]
    t_start = sign * unit(heading[:, :-1])
    t_end = sign * unit(heading[:, 1:])
    np.testing.assert_allclose(cp[:, :, 1], cp[:, :, 0] + d[..., 0:1] * t_start, atol=1e-12)
    np.testing.assert_allclose(cp[:, :, 2], cp[:, :, 3] - d[..., 1:2] * t_end, atol=1e-12)
    # The curve's own tangent at both ends (B'(0) = 3 (X1 - X0), B'(1) = 3 (X3 - X2)).
    curve = CubicBezier(cp)
    np.testing.assert_allclose(curve.derivative(0.0)[..., 0, :], 3.0 * d[..., 0:1] * t_start)
    np.testing.assert_allclose(curve.derivative(1.0)[..., 0, :], 3.0 * d[..., 1:2] * t_end)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), which=st.sampled_from(DIRECTIONS), n=st.integers(1, 9))
def test_encode_inverts_decode(seed: int, which: tuple[int, ...], n: int) -> None:
    enc = chain(which)
    x = random_particles(enc, np.random.default_rng(seed), n)
    cp, delay, scale = enc.decode(x)
    back = enc.encode(cp, delay, scale)
    assert back.shape == x.shape
    np.testing.assert_allclose(back, x, rtol=1e-12, atol=1e-12)
    again, delay2, scale2 = enc.decode(back)
    np.testing.assert_allclose(again, cp, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(delay2, delay)
    np.testing.assert_array_equal(scale2, scale)


def test_encode_picks_the_via_heading_nearest_the_initial_one() -> None:
    """A heading is only known modulo 2 pi from the curve: encode returns the value within pi
    of the initial via-point's (here -2.9 rad, near the -pi / pi seam)."""
    enc = chain((1, 1, 1), timing=False)
    x = enc.initial()
    x[11] = -3.25  # past -pi: the same direction as 2 pi - 3.25
    back = enc.encode(enc.decode(x)[0])[0]
    assert back[11] == pytest.approx(-3.25, abs=1e-12)


def test_direct_initial_guess_is_the_straight_segment_at_thirds() -> None:
    """No via-point, d1 = d2 = chord / 3, start and goal headings along the chord: the cubic is
    the straight segment with its control points at the thirds (zero curvature everywhere)."""
    goal = np.array([6.0, 8.0, np.arctan2(8.0, 6.0)])
    enc = VehicleEncoding.direct(np.array([0.0, 0.0, goal[2]]), goal)
    assert enc.dim == 2
    np.testing.assert_allclose(enc.initial(), [10.0 / 3.0, 10.0 / 3.0])
    cp, _, _ = enc.decode(enc.initial())
    np.testing.assert_allclose(cp[0, 0], [[0, 0], [2, 8 / 3], [4, 16 / 3], [6, 8]], atol=1e-12)
    assert np.max(np.abs(CubicBezier(cp).curvature(np.linspace(0, 1, 11)))) < 1e-9


def test_reverse_piece_tangent_points_against_the_body() -> None:
    enc = VehicleEncoding.direct(
        np.array([1.0, 1.0, 0.0]), np.array([-3.0, 1.0, 0.0]), direction=-1
    )
    cp, _, _ = enc.decode(np.array([1.0, 2.0]))
    np.testing.assert_allclose(cp[0, 0], [[1, 1], [0, 1], [-1, 1], [-3, 1]], atol=1e-12)


def test_chords_use_min_scale_for_a_turn_on_the_spot() -> None:
    pose = np.array([2.0, 2.0, 0.0])
    turn = np.array([2.05, 2.0, np.pi])
    enc = VehicleEncoding.direct(pose, turn).with_scale(1.2)
    np.testing.assert_array_equal(enc.chords(), [1.2])  # 0.05 m < 0.25 x 1.2 m
    far = VehicleEncoding.direct(pose, np.array([5.0, 6.0, 0.0])).with_scale(1.2)
    np.testing.assert_array_equal(far.chords(), [5.0])


def test_d_initial_is_clipped_to_the_bounds() -> None:
    enc = VehicleEncoding(
        START, GOAL, np.zeros((0, 3)), np.zeros((0, 3)), (1,), d_initial=np.array([[1e3, 1.0]])
    )
    chord = float(np.linalg.norm(GOAL[:2] - START[:2]))
    np.testing.assert_allclose(enc.initial(), [D_MAX_FRACTION * chord, 1.0])
