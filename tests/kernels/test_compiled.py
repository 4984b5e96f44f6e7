"""fleetplan.kernels: the switch between compiled kernels and numpy references.

:func:`kernels.compiled` compiles every function of every kernel module (helpers too, so that
kernels call compiled code) and offers the kernels under fixed names; :func:`kernels.dispatch`
runs the compiled twin unless the kernels are off or the twin declines with ``FALLBACK``.
"""

from __future__ import annotations

import inspect
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from fleetplan import kernels
from fleetplan.kernels import bezier, clearance, profile, scalar, segments, traffic, words

NEEDS_NUMBA = pytest.mark.skipif(kernels.compiled() is None, reason="numba not available")

OFFERED = {
    "discretise_pieces",
    "profile_box",
    "sample_track",
    "circle_segments",
    "clearance_circles",
    "traffic_intervals",
    "segments_clear",
    "rs_words",
}


@NEEDS_NUMBA
def test_the_kernels_are_used_unless_switched_off(monkeypatch: pytest.MonkeyPatch) -> None:
    assert kernels.compiled() is not None
    monkeypatch.setenv("FLEETPLAN_JIT", "0")
    kernels.compiled.cache_clear()
    try:
        assert kernels.compiled() is None
    finally:
        monkeypatch.delenv("FLEETPLAN_JIT")
        kernels.compiled.cache_clear()
    assert kernels.compiled() is not None


@NEEDS_NUMBA
def test_the_namespace_offers_every_kernel_by_its_name() -> None:
    fast = kernels.compiled()
    assert set(vars(fast)) == OFFERED


@NEEDS_NUMBA
@pytest.mark.parametrize("module", [scalar, bezier, profile, clearance, traffic, segments, words])
def test_every_function_of_a_kernel_module_is_compiled(module: Any) -> None:
    """Helpers included, and the names a module imported from a sibling too: a kernel that
    called a Python helper would run in numba's object mode or not compile at all."""
    kernels.compiled()
    names = [n for n, v in vars(module).items() if inspect.isfunction(getattr(v, "py_func", v))]
    assert names
    for name in names:
        value = getattr(module, name)
        assert hasattr(value, "py_func"), f"{module.__name__}.{name} is not compiled"
    if module is not scalar:
        for name in ("clip01", "maximum", "minimum", "segment_distance"):
            if name in vars(module):
                assert getattr(module, name) is getattr(scalar, name)


def _twice_twin(fast: Any, x: float, *, fallback: bool = False) -> Any:
    return kernels.FALLBACK if fallback else fast.double(x)


@kernels.dispatch(_twice_twin)
def twice(x: float, *, fallback: bool = False) -> float:
    """The numpy reference: 2 x."""
    return 2.0 * x


def test_dispatch_chooses_the_twin_the_fallback_or_the_reference(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[float] = []

    def double(x: float) -> float:
        calls.append(x)
        return 2.0 * x + 1.0  # tells the twin's result from the reference's

    monkeypatch.setattr(kernels, "compiled", lambda: SimpleNamespace(double=double))
    assert twice(3.0) == 7.0 and calls == [3.0]
    assert twice(3.0, fallback=True) == 6.0  # the twin declined: the reference ran
    monkeypatch.setattr(kernels, "compiled", lambda: None)
    assert twice(4.0) == 8.0 and calls == [3.0]
    assert twice.reference(5.0) == 10.0
    assert twice.__name__ == "twice" and twice.__doc__ == "The numpy reference: 2 x."


@NEEDS_NUMBA
def test_scalar_helpers_keep_numpy_nan_rules() -> None:
    kernels.compiled()
    nan = float("nan")
    for a, b in [(1.0, 2.0), (nan, 1.0), (1.0, nan), (-0.0, 0.0), (np.inf, 3.0)]:
        for helper, ref in ((scalar.maximum, np.maximum), (scalar.minimum, np.minimum)):
            np.testing.assert_array_equal(helper(a, b), ref(a, b))
    for x in (-1.0, 0.25, 3.0, nan, np.inf):
        np.testing.assert_array_equal(scalar.clip01(x), np.clip(x, 0.0, 1.0))
