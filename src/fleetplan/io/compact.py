"""Compact columns of numbers for large result files: fixed decimals, written as integer steps.

A column of ``K`` floats rounded to ``decimals`` places is the integers ``q = rint(x 10^d)``;
it is written as ``{"decimals": d, "delta": [q[0], q[1] - q[0], ...]}`` and read back as
``cumsum(delta) / 10^d``, the very floats ``round(x, d)`` gives (``10^d`` is exact for
``d <= 22``, so each value is the double nearest its decimal). The steps of a smooth trajectory
are short integers, and a vehicle at rest writes ``0`` per sample, so a column costs a few
bytes a value instead of the 17 digits of an exact float.

A uniform time grid made by ``numpy.linspace`` is written as ``{"start": t0, "stop": tK,
"count": K}`` and rebuilt bit for bit. A plain list of numbers is the exact layout; every reader
here accepts all three (:func:`unpack_column`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["MAX_DECIMALS", "MAX_EXACT_INT", "pack_column", "pack_grid", "unpack_column"]

#: Integers up to this size are exact as doubles (and in every JSON reader): the largest |q|.
MAX_EXACT_INT = 2**53
#: ``10^d`` and every integer step must be exact in float64.
MAX_DECIMALS = 15


def pack_column(values: np.ndarray, decimals: int) -> dict[str, Any] | list[float]:
    """``values`` ``(K,)`` rounded to ``decimals`` places as integer steps (module docstring).

    Falls back to the exact list when the rounded integers would not be exact (a magnitude
    of ``2^53 / 10^decimals`` or more) or a value is not finite.
    """
    x = np.asarray(values, dtype=float)
    if not 0 <= decimals <= MAX_DECIMALS:
        raise ValueError(f"decimals: expected 0 to {MAX_DECIMALS}, got {decimals}")
    scaled = x * 10.0**decimals
    if not (np.all(np.isfinite(scaled)) and np.all(np.abs(scaled) < MAX_EXACT_INT)):
        return x.tolist()
    q = np.rint(scaled).astype(np.int64)
    return {"decimals": int(decimals), "delta": np.diff(q, prepend=0).tolist()}


def pack_grid(t: np.ndarray) -> dict[str, Any] | None:
    """``t`` ``(K,)`` as ``{"start", "stop", "count"}`` when ``numpy.linspace`` rebuilds it bit
    for bit, else None."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        return None
    grid = {"start": float(t[0]), "stop": float(t[-1]), "count": int(t.size)}
    if not np.array_equal(np.linspace(grid["start"], grid["stop"], grid["count"]), t):
        return None
    return grid


def unpack_column(column: Any, what: str) -> np.ndarray:
    """The floats ``(K,)`` of a column in any of the three layouts; ``ValueError`` or
    ``TypeError`` naming ``what`` (e.g. ``"samples.x"``) for a malformed one."""
    if not isinstance(column, dict):
        return np.asarray(column, dtype=float)
    if set(column) == {"start", "stop", "count"}:
        return _unpack_grid(column, what)
    if set(column) == {"decimals", "delta"}:
        return _unpack_steps(column, what)
    raise ValueError(
        f"{what}: expected a list of numbers, {{decimals, delta}} or {{start, stop, count}}, "
        f"got the keys {sorted(column)}"
    )


def _unpack_grid(column: dict[str, Any], what: str) -> np.ndarray:
    count = column["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ValueError(f"{what}.count: expected a whole number >= 0, got {count!r}")
    start, stop = (_number(column[key], f"{what}.{key}") for key in ("start", "stop"))
    return np.linspace(start, stop, count)


def _unpack_steps(column: dict[str, Any], what: str) -> np.ndarray:
    decimals = column["decimals"]
    if isinstance(decimals, bool) or not isinstance(decimals, int):
        raise TypeError(f"{what}.decimals: expected a whole number, got {decimals!r}")
    if not 0 <= decimals <= MAX_DECIMALS:
        raise ValueError(f"{what}.decimals: expected 0 to {MAX_DECIMALS}, got {decimals}")
    delta = column["delta"]
    if not isinstance(delta, list):
        raise TypeError(f"{what}.delta: expected a list of whole numbers")
    try:
        steps = np.asarray(delta) if delta else np.zeros(0, dtype=np.int64)
    except (OverflowError, ValueError):
        steps = np.asarray([0.5])  # reported below as not whole numbers
    if steps.ndim != 1 or steps.dtype.kind != "i":
        raise ValueError(f"{what}.delta: expected a list of whole numbers below 2^53")
    # The running sums in float64 first: an int64 sum would wrap around silently.
    if steps.size and float(np.max(np.abs(np.cumsum(steps, dtype=float)))) >= MAX_EXACT_INT:
        raise ValueError(f"{what}.delta: a value reaches 2^53 (not exact as a float)")
    return np.cumsum(steps, dtype=np.int64) / 10.0**decimals


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{what}: expected a number, got {value!r}")
    return float(value)
