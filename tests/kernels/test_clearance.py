"""kernels.clearance (circle_segments, clearance_circles) against geometry.obstacles' numpy
references."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.geometry.bezier import discretise
from fleetplan.geometry.obstacles import ObstacleField

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


def scene(
    rng: np.random.Generator, cp: np.ndarray
) -> tuple[np.ndarray, np.ndarray, ObstacleField, np.ndarray]:
    """Node points ``(R, M, 2)`` and sagitta of ``cp``'s grid, circles near the paths (some
    overlapping them) and far, inside a workspace, and a radius per path ``(R,)``."""
    grid = discretise(cp, 10)
    rows = cp.shape[0]
    on_path = grid.points.reshape(-1, 2)[rng.integers(0, rows * grid.s.shape[-1], 6)]
    centers = np.concatenate([on_path + rng.normal(0.0, 0.5, (6, 2)), rng.normal(0.0, 3.0, (6, 2))])
    field = ObstacleField(centers, rng.uniform(0.1, 1.5, 12), workspace=(-9, -9, 9, 9))
    return grid.points, grid.sagitta, field, rng.uniform(0.1, 0.5, rows)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 5), pieces=st.integers(1, 3))
def test_clearance_agrees(
    random_paths: Callable[..., np.ndarray],
    both: Callable[..., tuple[Any, Any]],
    same: Callable[[Any, Any], None],
    seed: int,
    rows: int,
    pieces: int,
) -> None:
    """With the hull broad phase and without, with and without the bulge: the kernel against
    the reference, and the whole call on both paths."""
    rng = np.random.default_rng(seed)
    cp = random_paths(rng, rows, pieces)
    points, sagitta, field, radius = scene(rng, cp)
    for hull in (cp, None):
        for bulge in (sagitta, None):
            args = (points, radius, hull, bulge)
            ref = ObstacleField.clearance.reference(field, *args)
            same(field.clearance(*args), ref)
            same(*both(lambda args=args: field.clearance(*args)))
    assert np.any(ref.violation > 0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 5), pieces=st.integers(1, 3))
def test_circle_segments_agree(
    random_paths: Callable[..., np.ndarray],
    same: Callable[[Any, Any], None],
    seed: int,
    rows: int,
    pieces: int,
) -> None:
    """The segment distances alone (what a field with polygons takes from the kernel)."""
    rng = np.random.default_rng(seed)
    cp = random_paths(rng, rows, pieces)
    points, _, field, radius = scene(rng, cp)
    for hull in (cp, None):
        same(
            field.circle_segments(points, radius, hull),
            ObstacleField.circle_segments.reference(field, points, radius, hull),
        )
