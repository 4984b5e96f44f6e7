"""Separation in continuous time: every pair of vehicles on the shared time grid at least the
required distance apart over every sampling interval (a lower bound, see
:mod:`fleetplan.verification.approach`), vectorised over pairs x samples in chunks."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleetplan.model.scenario import Scenario
from fleetplan.verification.approach import Closest, closest_over_intervals, max_acceleration
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import GRID_REL_TOL, Tol
from fleetplan.verification.tracks import Track
from fleetplan.verification.verdicts import verdict

__all__ = ["separation_checks"]

_METRICS = (
    "closest_approach",
    "closest_pair",
    "closest_time",
    "closest_approach_bound",
    "closest_bound_pair",
    "closest_bound_time",
    "min_separation_margin",
)


@dataclass(frozen=True)
class _Pairs:
    """Every pair ``(P,)`` of vehicles on the shared grid ``t`` ``(K,)``, closest approaches."""

    t: np.ndarray  # (K,) s
    names: list[str]  # (P,) "v1-v2"
    required: np.ndarray  # (P,) required separation, m
    res: Closest
    margin: np.ndarray  # (P,) lower bound minus required, m
    bound_time: np.ndarray  # (P,) time of the lower bound, s


def separation_checks(
    sc: Scenario, tracks: list[Track], tol: Tol
) -> tuple[list[Check], dict[str, Any]]:
    """Pairwise separation over every interval; a vehicle off the shared grid fails unjudged.

    Returns the checks and the closest-approach metrics (``None`` when there is no pair).
    """
    metrics: dict[str, Any] = dict.fromkeys(_METRICS)
    if not tracks:
        return [], metrics
    shared, checks = _shared_grid(tracks)
    if len(shared) < 2:
        return checks, metrics
    pairs = _pairs(sc, shared)
    checks += _pair_checks(pairs, tol)
    res, margin = pairs.res, pairs.margin
    qs, qb, qm = int(np.argmin(res.sampled)), int(np.argmin(res.bound)), int(np.argmin(margin))
    metrics.update(
        closest_approach=float(res.sampled[qs]),
        closest_pair=pairs.names[qs],
        closest_time=float(pairs.t[res.sampled_k[qs]]),
        closest_approach_bound=float(res.bound[qb]),
        closest_bound_pair=pairs.names[qb],
        closest_bound_time=float(pairs.bound_time[qb]),
        min_separation_margin=float(margin[qm]),
    )
    return checks, metrics


def _shared_grid(tracks: list[Track]) -> tuple[list[Track], list[Check]]:
    """The tracks on the time grid of the first one, and a failed check for each other track."""
    ref = tracks[0].t
    dt_ref = float(np.min(np.diff(ref)))
    shared = [
        tr
        for tr in tracks
        if tr.t.size == ref.size and float(np.max(np.abs(tr.t - ref))) <= GRID_REL_TOL * dt_ref
    ]
    msg = f"not evaluated: time grid differs from that of {tracks[0].id}"
    checks = [
        verdict("separation", tr.id, False, math.nan, math.nan, msg)
        for tr in tracks
        if tr not in shared
    ]
    return shared, checks


def _pairs(sc: Scenario, shared: list[Track]) -> _Pairs:
    """Closest approach of every pair of ``shared`` tracks, less both chord-deviation bounds."""
    t = shared[0].t
    h = np.diff(t)
    P = np.stack([tr.p for tr in shared])  # (n, K, 2)
    dev = np.array([max_acceleration(sc.vehicle_limits(tr.index)) for tr in shared]) / 8.0
    ii, jj = np.triu_indices(len(shared), 1)
    required = np.array(
        [float(sc.separation(shared[i].index, shared[j].index)) for i, j in zip(ii, jj)]
    )
    res = closest_over_intervals(lambda idx: P[ii[idx]] - P[jj[idx]], ii.size, h, dev[ii] + dev[jj])
    return _Pairs(
        t=t,
        names=[f"{shared[i].id}-{shared[j].id}" for i, j in zip(ii, jj)],
        required=required,
        res=res,
        margin=res.bound - required,
        bound_time=t[res.bound_k] + res.bound_s * h[res.bound_k],
    )


def _pair_checks(pairs: _Pairs, tol: Tol) -> list[Check]:
    """One failed check per pair too close, worst first; else one passed check, the tightest."""
    res, required, margin, t = pairs.res, pairs.required, pairs.margin, pairs.t
    failing = np.flatnonzero(margin < -tol.pos)
    checks = [
        verdict(
            "separation",
            pairs.names[q],
            False,
            res.bound[q],
            required[q],
            f"continuous-time distance lower bound {fmt(res.bound[q])} m below the required "
            f"{fmt(required[q])} m (sampled closest {fmt(res.sampled[q])} m at "
            f"t={fmt(t[res.sampled_k[q]])} s)",
            float(pairs.bound_time[q]),
        )
        for q in failing[np.argsort(margin[failing])]
    ]
    if failing.size:
        return checks
    q = int(np.argmin(margin))
    return [
        verdict(
            "separation",
            pairs.names[q],
            True,
            res.bound[q],
            required[q],
            f"all {margin.size} pairs separated; tightest pair lower bound {fmt(res.bound[q])} m "
            f"vs required {fmt(required[q])} m (tolerance {fmt(tol.pos)} m)",
            float(pairs.bound_time[q]),
        )
    ]
