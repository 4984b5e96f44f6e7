"""What the kernel tests share: running a call on both paths and comparing the results.

Each kernel module's tests compare the compiled kernels with the numpy reference they replace,
either through a dispatched function's ``.reference`` or by running the same call once with
the kernels and once with ``kernels.compiled`` returning None (the numpy path throughout). The
formulas are the same in the same order; the tolerance covers the matrix product's summation
order in numpy's Bezier evaluation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from fleetplan import kernels

Both = Callable[[Callable[[], Any]], tuple[Any, Any]]
Same = Callable[[Any, Any], None]
Paths = Callable[[np.random.Generator, int, int], np.ndarray]


def run_both(fn: Callable[[], Any]) -> tuple[Any, Any]:
    """``fn()`` with the compiled kernels, then on the numpy path."""
    fast = fn()
    with pytest.MonkeyPatch.context() as m:
        m.setattr(kernels, "compiled", lambda: None)
        slow = fn()
    return fast, slow


def assert_agree(fast: Any, slow: Any) -> None:
    """Two results field by field (dataclasses, tuples or arrays): equal up to rounding."""
    if dataclasses.is_dataclass(fast):
        for f in dataclasses.fields(fast):
            assert_agree(getattr(fast, f.name), getattr(slow, f.name))
        return
    if fast is None or slow is None:
        assert fast is None and slow is None
        return
    if isinstance(fast, tuple):
        assert len(fast) == len(slow)
        for a, b in zip(fast, slow):
            assert_agree(a, b)
        return
    a, b = np.asarray(fast), np.asarray(slow)
    assert a.shape == b.shape
    if a.dtype.kind in "biu":
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


def chains(rng: np.random.Generator, rows: int, pieces: int) -> np.ndarray:
    """Control points ``(rows, pieces, 4, 2)`` of chains joined end to start, some legs empty."""
    cp = rng.normal(0.0, 3.0, size=(rows, pieces, 4, 2))
    cp[:, 1:, 0] = cp[:, :-1, 3]
    empty = rng.random(rows) < 0.2
    cp[empty, 0, 1] = cp[empty, 0, 0]
    return cp


@pytest.fixture(scope="session")
def both() -> Both:
    """:func:`run_both`."""
    return run_both


@pytest.fixture(scope="session")
def same() -> Same:
    """:func:`assert_agree`."""
    return assert_agree


@pytest.fixture(scope="session")
def random_paths() -> Paths:
    """:func:`chains`."""
    return chains
