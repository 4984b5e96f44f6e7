"""The two ways a check reaches its verdict: measured values under a limit (:func:`upper`), or a
verdict decided by the check itself (:func:`verdict`)."""

from __future__ import annotations

import math

import numpy as np

from fleetplan.verification.report import Check, fmt

__all__ = ["upper", "verdict"]


def upper(
    name: str,
    vehicle: str | None,
    values: np.ndarray,
    limit: float,
    allowance: np.ndarray | float,
    times: np.ndarray,
    what: str,
    unit: str,
) -> Check:
    """``values <= limit + allowance`` everywhere (NaN fails); reports the worst excess.

    ``values``, ``times`` and an array ``allowance`` share one shape ``(n,)``.
    """
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return Check(name, vehicle, True, math.nan, limit, f"{what}: nothing to check", None)
    bound = limit + np.broadcast_to(np.asarray(allowance, dtype=float), values.shape)
    excess = np.where(np.isnan(values), np.inf, values - bound)
    k = int(np.argmax(excess))
    ok = bool(excess[k] <= 0.0)
    relation = "within" if ok else "exceeds"
    msg = (
        f"{what} {fmt(values[k])} {unit} {relation} limit {fmt(limit)} {unit} "
        f"(allowed up to {fmt(bound[k])} {unit})"
    )
    return Check(name, vehicle, ok, float(values[k]), float(limit), msg, float(times[k]))


def verdict(
    name: str,
    vehicle: str | None,
    ok: bool,
    worst: float,
    limit: float,
    msg: str,
    time: float | None = None,
) -> Check:
    """A :class:`Check` with its fields made plain ``bool`` and ``float``."""
    return Check(name, vehicle, bool(ok), float(worst), float(limit), msg, time)
