"""Every head-on vehicle keeps right by one common offset, all leaving at once.

Vehicles driving straight at each other (a swap, a crossing of lanes) each carry a keep-right
via-point (:func:`fleetplan.routing.via.keep_right_encoding`). Moving every such via-point right
by the same offset turns the crossing into a roundabout: for vehicles converging on one point
from symmetric directions no delay is needed at all, which vehicle-by-vehicle planning with
delays cannot find.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext

FloatArray = NDArray[np.float64]

ROUNDABOUT_MAX = 24
#: Offsets tried, in separations.
OFFSETS = (1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0)


@dataclass(frozen=True, eq=False)
class Roundabout:
    """The feasible roundabout of smallest makespan: its decision vectors and offset (m)."""

    xs: tuple[FloatArray, ...]
    offset_m: float


def head_on_ring(start: Candidate) -> list[tuple[int, float]]:
    """(vehicle, heading of its chord) of every vehicle on a two-piece keep-right route whose
    start and goal headings lie along its chord."""
    ring = []
    for i, enc in enumerate(start.encodings):
        if enc.n_via != 1 or enc.directions != (1, 1):
            continue
        chord = enc.goal[:2] - enc.start[:2]
        heading = float(np.arctan2(chord[1], chord[0]))
        turns = [np.angle(np.exp(1j * (h - heading))) for h in (enc.start[2], enc.goal[2])]
        if max(abs(t) for t in turns) < 0.05:
            ring.append((i, heading))
    return ring


def roundabout(ctx: SearchContext, start: Candidate) -> Roundabout | None:
    """The roundabout of ``start``'s route shapes (see the module docstring), if one works.

    A few offsets (1 to 3 separations) are evaluated jointly for the whole fleet in one batch;
    returns the feasible one of smallest makespan, or None. Only for fleets of up to
    ``ROUNDABOUT_MAX`` vehicles (the joint check is quadratic in N).
    """
    n = ctx.problem.size
    if n > ROUNDABOUT_MAX or not all(e.timing for e in start.encodings):
        return None
    ring = head_on_ring(start)
    if len(ring) < 2:
        return None
    sep = float(ctx.problem.contacts.max(initial=0.0))
    offsets = sep * np.array(OFFSETS)
    fc = ctx.fleet_cost(start.encodings, list(range(n)))
    # Each offset twice: with the shapes found alone, and with every piece's (d1, d2) at a third
    # of its chord, the same for all (a symmetric fleet then gets a symmetric plan).
    rows = np.concatenate(
        [
            np.repeat(np.concatenate(start.xs)[None], offsets.size, axis=0),
            np.repeat(fc.initial()[None], offsets.size, axis=0),
        ]
    )
    offsets = np.tile(offsets, 2)
    for i, heading in ring:
        enc = start.encodings[i]
        mid = 0.5 * (enc.start[:2] + enc.goal[:2])
        right = np.array([np.sin(heading), -np.cos(heading)])
        k = fc.slices[i].start + 2 * enc.pieces  # the via-point's (x, y, heading)
        rows[:, k : k + 2] = mid + offsets[:, None] * right
        rows[:, k + 2] = heading
    rows = np.clip(rows, fc.lower, fc.upper)
    for sl in fc.slices:  # everyone leaves at once, at full speed
        rows[:, sl.stop - 2] = 0.0
        rows[:, sl.stop - 1] = 1.0
    ev = fc.evaluate(rows)
    ctx.counters.evaluations += rows.shape[0]
    ok = np.flatnonzero(ev.feasible)
    if not ok.size:
        return None
    b = int(ok[np.argmin(ev.makespan[ok])])
    return Roundabout(tuple(rows[b, sl].copy() for sl in fc.slices), float(offsets[b]))
