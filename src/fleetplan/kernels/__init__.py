"""Compiled inner loops (numba) of the swarm's cost, and the one place that chooses numba or numpy.

The cost of one swarm batch is a chain of some hundred small numpy operations, each a pass over
arrays of a few thousand elements and a temporary: on the CL-CBS fleets numpy's per-call
overhead, not arithmetic, is most of the time (``benchmarks/bench_kernels.py`` measures each
kernel against its numpy original). Each kernel does one of those chains in a single loop over
the batch, with the same formulas in the same order; the numpy version stays the reference
(``tests/kernels/`` checks that the two agree) and the fallback when numba is missing or
``FLEETPLAN_JIT=0`` is set. The kernels live by what they compute: :mod:`.bezier` (the path
grid), :mod:`.profile` (velocity profiles and their sampling), :mod:`.clearance` (circles and
the workspace), :mod:`.traffic` (the planned vehicles), :mod:`.segments` (straight segments
against circles), :mod:`.words` (Reeds-Shepp words), with the scalar helpers they share in
:mod:`.scalar`.

A numpy reference function opts in with :func:`dispatch`. Compiled code is cached on disk
(``cache=True``): the first plan after an install compiles (about seven seconds, once), later
processes load it. numba checks a cached kernel against its own file only: after editing
:mod:`.scalar`, delete the ``__pycache__/*.nbi`` files of the kernels that call it. Importing
this package does not import numba; :func:`compiled` does, on first use.
"""

from __future__ import annotations

import functools
import inspect
import os
from collections.abc import Callable
from functools import cache
from types import ModuleType, SimpleNamespace
from typing import Any

from fleetplan.kernels import bezier, clearance, profile, scalar, segments, traffic, words

#: Returned by a compiled twin that cannot take this call (an option only numpy has).
FALLBACK = object()


def dispatch(
    compiled_twin: Callable[..., Any],
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The one place that chooses numba or numpy: decorates a numpy reference function.

    A call runs ``compiled_twin(kernels, *args, **kwargs)`` (``kernels``: the namespace of
    :func:`compiled`) when the kernels are compiled, unless it returns :data:`FALLBACK`; else the
    numpy reference, which stays reachable as ``.reference`` for the tests that compare the two.
    """

    def wrap(reference: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(reference)
        def choose(*args: Any, **kwargs: Any) -> Any:
            fast = compiled()
            if fast is not None:
                out = compiled_twin(fast, *args, **kwargs)
                if out is not FALLBACK:
                    return out
            return reference(*args, **kwargs)

        choose.reference = reference  # type: ignore[attr-defined]
        return choose

    return wrap


#: Each kernel module and the kernels it offers: the attributes of :func:`compiled`'s namespace.
#: Every other function defined in a kernel module is a helper; it is compiled too.
_OFFERED: dict[ModuleType, tuple[str, ...]] = {
    scalar: (),
    bezier: ("discretise_pieces",),
    profile: ("profile_box", "sample_track"),
    clearance: ("circle_segments", "clearance_circles"),
    traffic: ("traffic_intervals",),
    segments: ("segments_clear",),
    words: ("rs_words",),
}


@cache
def compiled() -> SimpleNamespace | None:
    """The compiled kernels, or None without numba or with ``FLEETPLAN_JIT=0``.

    Each is compiled on its first call (or loaded from the disk cache).
    """
    if os.environ.get("FLEETPLAN_JIT", "1").strip() == "0":
        return None
    try:
        import numba
    except ImportError:
        return None
    jit = numba.njit(cache=True, nogil=True, error_model="numpy")
    # (py_func: the Python function again when this runs a second time, after cache_clear.)
    jitted = {fn: jit(fn) for module in _OFFERED for fn in _own_functions(module)}
    # numba reads a kernel's globals when it compiles it, on its first call: every module's name
    # for a kernel or helper (its own or imported from a sibling) must by then mean compiled
    # code, so that kernels call compiled code.
    for module in _OFFERED:
        for name, value in list(vars(module).items()):
            fn = getattr(value, "py_func", value)
            if inspect.isfunction(fn) and fn in jitted:
                setattr(module, name, jitted[fn])
    return SimpleNamespace(
        **{name: getattr(module, name) for module, names in _OFFERED.items() for name in names}
    )


def _own_functions(module: ModuleType) -> list[Callable[..., Any]]:
    """The Python functions defined in ``module`` (the originals of any compiled already)."""
    found = (getattr(value, "py_func", value) for value in vars(module).values())
    return [fn for fn in found if inspect.isfunction(fn) and fn.__module__ == module.__name__]
