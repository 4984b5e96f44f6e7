"""kernels.segments.segments_clear against routing's numpy code: the visibility graph's
segment test (routing.via.Router) and the car search's chord test (routing.car.collision)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance
from fleetplan.kernels import scalar
from fleetplan.routing.car.collision import Collider
from fleetplan.routing.via import Router

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60))
def test_router_segments_agree(
    both: Callable[..., tuple[Any, Any]], same: Callable[[Any, Any], None], seed: int, n: int
) -> None:
    """The visibility graph's segment test against grown circles, some segments blocked."""
    rng = np.random.default_rng(seed)
    field = ObstacleField(rng.uniform(0.0, 20.0, (8, 2)), rng.uniform(0.5, 2.0, 8))
    router = Router(field, 0.5)
    a, b = rng.uniform(0.0, 20.0, (n, 2)), rng.uniform(0.0, 20.0, (n, 2))
    same(*both(lambda: router.segments_free(a, b)))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 8), samples=st.integers(2, 30))
def test_car_route_collider_agrees(
    both: Callable[..., tuple[Any, Any]],
    same: Callable[[Any, Any], None],
    seed: int,
    rows: int,
    samples: int,
) -> None:
    """The car search's chord test against circles (routing.car.collision.Collider), some
    chords blocked."""
    rng = np.random.default_rng(seed)
    field = ObstacleField(rng.uniform(0.0, 10.0, (6, 2)), rng.uniform(0.2, 1.0, 6))
    collider = Collider(field, 0.5, 0.01)
    points = np.cumsum(rng.normal(0.0, 0.4, (rows, samples, 2)), axis=1) + 5.0
    same(*both(lambda: collider.free_chords(points)))


def test_segment_distance_is_obstacles_segment_point_distance() -> None:
    """The scalar helper every segment kernel uses, against the numpy formula, degenerate
    segments (a = b) and points beyond either end included."""
    kernels.compiled()
    rng = np.random.default_rng(7)
    a, b, c = (rng.normal(0.0, 2.0, (200, 2)) for _ in range(3))
    b[::10] = a[::10]
    ref = segment_point_distance(a, b, c)
    got = [scalar.segment_distance(*a[i], *b[i], *c[i]) for i in range(200)]
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)
