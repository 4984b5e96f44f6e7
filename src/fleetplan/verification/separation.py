"""Separation in continuous time, over every sampling interval of the shared time grid.

Two rules, vectorised over pairs x samples in chunks:

* the pose rule: reference points at least ``scenario.separation(i, j)`` apart (a lower bound
  through the chord-deviation bound of :mod:`fleetplan.verification.approach`); judged for every
  pair of discs and for any pair whose required distance is > 0 (``min_separation``);
* the body rule, for every pair with a rectangle: the two bodies at least
  ``scenario.min_clearance`` apart, through the step bound (B1, B2) of
  :mod:`fleetplan.verification.bodies`; checked as ``separation.body``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleetplan.model.scenario import Scenario
from fleetplan.verification.approach import Closest, closest_over_intervals, max_acceleration
from fleetplan.verification.bodies import (
    BODY_NEAR,
    Body,
    PairGaps,
    StepBodies,
    body_of,
    closest_body_gaps,
    sampled_gaps,
)
from fleetplan.verification.report import Check, fmt
from fleetplan.verification.tolerances import GRID_REL_TOL, Tol
from fleetplan.verification.tracks import Track
from fleetplan.verification.vectors import norm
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
    "closest_body_gap",
    "closest_body_pair",
    "closest_body_time",
)
_DETAILED = 50  # failing body pairs whose message quotes the closest sampled gap


@dataclass(frozen=True)
class _Pairs:
    """Every pair ``(P,)`` of vehicles on the shared grid ``t`` ``(K,)``, closest approaches."""

    t: np.ndarray  # (K,) s
    names: list[str]  # (P,) "v1-v2"
    required: np.ndarray  # (P,) required separation, m
    judged: np.ndarray  # (P,) bool: the pose rule applies (two discs, or required > 0)
    res: Closest
    margin: np.ndarray  # (P,) lower bound minus required, m
    bound_time: np.ndarray  # (P,) time of the lower bound, s


def separation_checks(
    sc: Scenario, tracks: list[Track], tol: Tol
) -> tuple[list[Check], dict[str, Any]]:
    """Pairwise separation over every interval; a vehicle off the shared grid fails unjudged.

    Returns the checks and the closest-approach metrics (``None`` when there is no pair; the
    body metrics ``None`` without a pair that has a rectangle).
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
    qs, qb = int(np.argmin(res.sampled)), int(np.argmin(res.bound))
    metrics.update(
        closest_approach=float(res.sampled[qs]),
        closest_pair=pairs.names[qs],
        closest_time=float(pairs.t[res.sampled_k[qs]]),
        closest_approach_bound=float(res.bound[qb]),
        closest_bound_pair=pairs.names[qb],
        closest_bound_time=float(pairs.bound_time[qb]),
    )
    if np.any(pairs.judged):
        metrics["min_separation_margin"] = float(np.min(margin[pairs.judged]))
    body_checks, body_metrics = _body_checks(sc, shared, tol)
    metrics.update(body_metrics)
    return checks + body_checks, metrics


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
    disc = np.array([sc.vehicle_footprint(tr.index) is None for tr in shared])
    res = closest_over_intervals(lambda idx: P[ii[idx]] - P[jj[idx]], ii.size, h, dev[ii] + dev[jj])
    return _Pairs(
        t=t,
        names=[f"{shared[i].id}-{shared[j].id}" for i, j in zip(ii, jj)],
        required=required,
        judged=(disc[ii] & disc[jj]) | (required > 0.0),
        res=res,
        margin=res.bound - required,
        bound_time=t[res.bound_k] + res.bound_s * h[res.bound_k],
    )


def _pair_checks(pairs: _Pairs, tol: Tol) -> list[Check]:
    """One failed check per judged pair too close, worst first; else one passed check, the
    tightest; none when no pair is judged by the pose rule."""
    res, required, t = pairs.res, pairs.required, pairs.t
    if not np.any(pairs.judged):
        return []
    margin = np.where(pairs.judged, pairs.margin, np.inf)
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
            f"all {int(np.sum(pairs.judged))} pairs separated; tightest pair lower bound {fmt(res.bound[q])} m "
            f"vs required {fmt(required[q])} m (tolerance {fmt(tol.pos)} m)",
            float(pairs.bound_time[q]),
        )
    ]


def _body_checks(sc: Scenario, shared: list[Track], tol: Tol) -> tuple[list[Check], dict[str, Any]]:
    """The body rule for every pair with a rectangle: one failed ``separation.body`` check per
    pair too close, worst first; else one passed check, the tightest pair."""
    bodies = [body_of(sc, tr.index) for tr in shared]
    rect = np.array([b.is_rectangle for b in bodies])
    ii, jj = np.triu_indices(len(shared), 1)
    keep = rect[ii] | rect[jj]
    ii, jj = ii[keep], jj[keep]
    if ii.size == 0:
        return [], {}
    clearance = float(sc.min_clearance)
    steps = [StepBodies.of(b, tr.t, tr.p, _heading(tr)) for b, tr in zip(bodies, shared)]
    gaps = closest_body_gaps(steps, ii, jj, clearance + BODY_NEAR)
    names = [f"{shared[i].id}-{shared[j].id}" for i, j in zip(ii, jj)]
    when = _gap_times(shared[0].t, gaps)
    q = int(np.argmin(gaps.gap))
    measured = bool(gaps.step[q] >= 0)  # else every pair is beyond the threshold, unnamed
    metrics = {
        "closest_body_gap": float(gaps.gap[q]),
        "closest_body_pair": names[q] if measured else None,
        "closest_body_time": float(when[q]) if measured else None,
    }
    margin = gaps.gap - clearance
    failing = np.flatnonzero(margin < -tol.pos)
    failing = failing[np.argsort(margin[failing], kind="stable")]
    checks = []
    for rank, q in enumerate(failing):
        i, j = ii[q], jj[q]
        detail, time = "", float(when[q])
        if rank < _DETAILED:
            detail, sampled_time = _sampled_detail(
                (bodies[i], bodies[j]), (shared[i], shared[j]), clearance
            )
            time = time if sampled_time is None else sampled_time
        msg = (
            f"continuous-time body gap lower bound {fmt(gaps.gap[q])} m below min_clearance "
            f"{fmt(clearance)} m{detail}"
        )
        checks.append(
            verdict("separation.body", names[q], False, gaps.gap[q], clearance, msg, time)
        )
    if checks:
        return checks, metrics
    q = int(np.argmin(margin))
    at_least = "at least " if gaps.step[q] < 0 else ""
    msg = (
        f"all {ii.size} pairs with a rectangle body apart; tightest pair lower bound "
        f"{at_least}{fmt(gaps.gap[q])} m vs min_clearance {fmt(clearance)} m "
        f"(tolerance {fmt(tol.pos)} m)"
    )
    time = None if math.isnan(when[q]) else float(when[q])
    return [verdict("separation.body", names[q], True, gaps.gap[q], clearance, msg, time)], metrics


def _heading(track: Track) -> np.ndarray:
    """The body heading at every sample ``(K,)``: the reported one (checked by .headings)."""
    return np.asarray(track.traj.samples.heading, dtype=float)


def _gap_times(t: np.ndarray, gaps: PairGaps) -> np.ndarray:
    """Time (s) of each pair's least gap ``(P,)``; NaN where it was never measured exactly."""
    k = np.clip(gaps.step, 0, None)
    h = np.diff(t)
    return np.where(gaps.step >= 0, t[k] + gaps.s * h[k], np.nan)


def _sampled_detail(
    bodies: tuple[Body, Body], tracks: tuple[Track, Track], clearance: float
) -> tuple[str, float | None]:
    """The closest the two bodies come at the samples, for a failure message, and its time
    when they are too close there: over the samples where their centre discs come within
    ``clearance``, the least signed gap (negative: the depth of the overlap)."""
    a, b = tracks
    ha, hb = _heading(a), _heading(b)
    centre_gap = norm(bodies[1].centres(b.p, hb) - bodies[0].centres(a.p, ha))
    idx = np.flatnonzero(centre_gap - bodies[0].rho - bodies[1].rho < clearance)
    if idx.size == 0:
        return "; at every sample the bodies are at least min_clearance apart", None
    g = sampled_gaps(bodies, (a.p[idx], b.p[idx]), (ha[idx], hb[idx]))
    k = int(np.argmin(g))
    when = float(a.t[idx[k]])
    what = "overlap by" if g[k] < 0 else "come within"
    text = f"; at the samples the bodies {what} {fmt(abs(g[k]))} m at t={fmt(when)} s"
    return text, (when if g[k] < clearance else None)
