"""kernels.profile (profile_box, sample_track) against motion.profile's numpy references."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.geometry.bezier import discretise
from fleetplan.motion.profile import grid_profile, sample_grid_track

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 6), pieces=st.integers(1, 3))
def test_grid_profile_and_sampling_agree(
    random_paths: Callable[..., np.ndarray],
    same: Callable[[Any, Any], None],
    seed: int,
    rows: int,
    pieces: int,
) -> None:
    rng = np.random.default_rng(seed)
    grid = discretise(random_paths(rng, rows, pieces), 12, rng.choice([-1, 1], size=pieces))
    limits = tuple(rng.uniform(0.5, 3.0, rows) for _ in range(3))  # v_max, a_t_max, a_r_max
    opts = {
        "yaw_rate_max": np.where(rng.random(rows) < 0.5, np.inf, rng.uniform(0.5, 2.0, rows)),
        "curvature_max": rng.uniform(0.1, 2.0, rows),
    }
    ref = grid_profile.reference(grid, *limits, **opts)
    same(grid_profile(grid, *limits, **opts), ref)
    horizon = float(np.max(np.where(np.isfinite(ref.duration), ref.duration, 0.0)))
    times = np.arange(0.0, horizon + 2.0, 0.05)
    delay, scale = rng.uniform(0.0, 1.0, rows), rng.uniform(0.3, 1.0, rows)
    for sag in (grid.sagitta, None):
        args = (ref, grid.points, sag, times, delay, scale)
        same(sample_grid_track(*args), sample_grid_track.reference(*args))


def test_friction_ellipse_is_numpys_alone(same: Callable[[Any, Any], None]) -> None:
    """The compiled twin declines the friction ellipse (eq. 24): the reference runs."""
    grid = discretise(np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 1.0]]]), 16)
    ell = grid_profile(grid, 2.0, 1.0, 1.0, friction_ellipse=True)
    same(ell, grid_profile.reference(grid, 2.0, 1.0, 1.0, friction_ellipse=True))
    box = grid_profile(grid, 2.0, 1.0, 1.0)
    assert ell.duration > box.duration  # the ellipse couples the two limits: slower
