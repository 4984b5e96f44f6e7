"""kernels.words.rs_words against routing.car.reeds_shepp's numpy Reeds-Shepp word table."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan import kernels
from fleetplan.routing.car.reeds_shepp import rs_words

pytestmark = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40))
def test_reeds_shepp_words_agree(both: Callable[..., tuple[Any, Any]], seed: int, n: int) -> None:
    """All 44 Reeds-Shepp words (lengths and validity) to random goals, some exactly on the
    start's axis or with its heading, where the sign conditions are at their edge."""
    rng = np.random.default_rng(seed)
    x, y, phi = rng.normal(0.0, 3.0, n), rng.normal(0.0, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    y[::3] = 0.0
    phi[::4] = 0.0
    fast, slow = both(lambda: rs_words(x, y, phi))
    np.testing.assert_array_equal(fast[1], slow[1])
    np.testing.assert_allclose(
        np.where(slow[1][..., None], fast[0], 0.0),
        np.where(slow[1][..., None], slow[0], 0.0),
        rtol=1e-9,
        atol=1e-12,
    )
