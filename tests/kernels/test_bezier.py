"""kernels.bezier.discretise_pieces against geometry.bezier.discretise's numpy reference."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.geometry.bezier import discretise

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(1, 6),
    pieces=st.integers(1, 4),
    nodes=st.integers(2, 24),
    extra=st.integers(0, 5),
    conservative=st.booleans(),
    yaw=st.booleans(),
)
def test_discretise_agrees(
    random_paths: Callable[..., np.ndarray],
    same: Callable[[Any, Any], None],
    seed: int,
    rows: int,
    pieces: int,
    nodes: int,
    extra: int,
    conservative: bool,
    yaw: bool,
) -> None:
    rng = np.random.default_rng(seed)
    cp = random_paths(rng, rows, pieces).reshape(rows, 1, pieces, 4, 2)  # batch (rows, 1)
    dirs = rng.choice([-1, 1], size=pieces)
    args = (cp, nodes, dirs)
    opts = {"conservative": conservative, "yaw": yaw, "extra_samples": extra}
    same(discretise(*args, **opts), discretise.reference(*args, **opts))


def test_discretise_checks_its_input_on_both_paths() -> None:
    cp = np.zeros((1, 4, 2))
    for fn in (discretise, discretise.reference):
        with pytest.raises(ValueError, match="nodes_per_piece"):
            fn(cp, 1)
