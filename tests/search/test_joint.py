"""The joint swarm's warm start, and the candidate plans it hands back."""

from __future__ import annotations

import numpy as np

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.search.candidate import Candidate
from fleetplan.search.joint import seeded_population


def test_seeded_population_starts_at_the_warm_start_inside_the_box() -> None:
    rng = np.random.default_rng(0)
    lower, upper = np.zeros(4), np.array([1.0, 2.0, 3.0, 4.0])
    warm = np.array([0.5, 1.0, 2.9, 0.1])
    rows = seeded_population(rng, warm, lower, upper, 30)
    assert rows.shape == (15, 4)
    np.testing.assert_array_equal(rows[0], warm)
    assert np.all(rows >= lower) and np.all(rows <= upper)
    # Scattered by 15 % of the box around the warm start: most rows within three of that.
    spread = np.abs(rows[1:] - warm) / (0.15 * (upper - lower))
    assert np.mean(spread < 3.0) > 0.95
    assert seeded_population(rng, warm, lower, upper, 1).shape == (1, 4)


def test_candidate_with_timing_and_route_shapes() -> None:
    fwd = VehicleEncoding.direct(np.zeros(3), np.array([1.0, 0.0, 0.0]))
    rev = VehicleEncoding.direct(np.zeros(3), np.array([-1.0, 0.0, 0.0]), direction=-1)
    cand = Candidate.of([fwd, rev], [fwd.initial(), rev.initial()])
    assert cand.route_shapes == ("F", "R")
    timed = cand.with_timing(3.0)
    assert all(e.timing and e.delay_max == 3.0 for e in timed.encodings)
    for x, e in zip(timed.xs, timed.encodings):
        assert x.shape == (e.dim,) and tuple(x[-2:]) == (0.0, 1.0)
