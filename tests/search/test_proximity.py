"""The pruned close-approach search agrees, to the last bit, with testing every pair at every
sample; and a box bound never skips a pair that comes too close."""

from __future__ import annotations

import numpy as np
import pytest

from fleetplan.search.cost import interval_min_distance
from fleetplan.search.proximity import FINE_SAMPLES, block_width, proximity


def brute_force(pos, required, deviation):
    """Every pair, every interval: (misses as (i, j, k, distance, gap), closest)."""
    misses, closest = [], float("inf")
    v = pos.shape[0]
    for i in range(v):
        for j in range(i + 1, v):
            rel = pos[i] - pos[j]
            closest = min(closest, float(np.linalg.norm(rel, axis=-1).min()))
            if rel.shape[0] < 2:
                continue
            dmin = interval_min_distance(rel) - deviation[i] - deviation[j]
            gap = dmin - required[i, j]
            k = int(np.argmin(gap))
            if gap[k] < -1e-9:
                misses.append((i, j, k, float(dmin[k]), float(gap[k])))
    return misses, (closest if v > 1 else float("inf"))


def random_walks(rng, v, k, side, step):
    """``v`` random walks of ``k`` samples in a square of ``side`` m: ``(v, k, 2)``."""
    start = rng.uniform(0.0, side, (v, 1, 2))
    moves = rng.normal(0.0, step, (v, k - 1, 2))
    return np.concatenate([start, start + np.cumsum(moves, axis=1)], axis=1)


@pytest.mark.parametrize(
    ("v", "k", "side", "seed", "step"),
    [
        (2, 2, 3.0, 0, 0.05),
        (5, 40, 2.0, 1, 0.05),
        (30, 333, 20.0, 2, 0.05),
        (80, 17, 15.0, 3, 0.3),
        (12, 1000, 8.0, 4, 0.05),
        (40, 500, 6.0, 6, 0.004),
    ],
)
def test_same_as_every_pair(v, k, side, seed, step):
    rng = np.random.default_rng(seed)
    pos = random_walks(rng, v, k, side, step)
    required = rng.uniform(0.3, 1.5, (v, v))
    required = np.triu(required, 1) + np.triu(required, 1).T
    deviation = rng.uniform(0.0, 1e-3, v)
    expected, closest = brute_force(pos, required, deviation)
    found = proximity(pos, required, deviation)
    assert [(m.i, m.j, m.k, m.distance, m.gap) for m in found.misses] == expected
    assert found.closest == closest
    assert expected or v == 2  # the scenes do have pairs too close


@pytest.mark.parametrize("axis", [0, 1])
def test_same_in_a_column(axis):
    """Vehicles in one column (every x the same, or every y): the sweep takes the other axis
    and still skips nothing."""
    rng = np.random.default_rng(5)
    pos = random_walks(rng, 25, 700, 12.0, 0.04)
    pos[..., axis] = 0.0
    required = np.full((25, 25), 0.8)
    expected, closest = brute_force(pos, required, np.zeros(25))
    found = proximity(pos, required, np.zeros(25))
    assert [(m.i, m.j, m.k, m.distance, m.gap) for m in found.misses] == expected
    assert found.closest == closest and expected


def test_blocks_span_a_short_reach():
    """Slow tracks (small steps) get the longest blocks, fast ones (a coarse time grid) one
    sample per block."""
    t = np.linspace(0.0, 1.0, 101)[None, :, None]
    assert block_width(np.concatenate([t, 0 * t], axis=-1)) == FINE_SAMPLES  # 1 cm steps
    assert block_width(np.concatenate([200 * t, 0 * t], axis=-1)) == 1  # 2 m steps
    assert block_width(np.zeros((3, 10, 2))) == FINE_SAMPLES  # at rest


def test_far_pairs_only_closest():
    """Vehicles far apart: no miss, and the closest approach is still exact."""
    t = np.linspace(0.0, 1.0, 5 * FINE_SAMPLES + 3)
    pos = np.stack(
        [np.stack([t * 10.0 + 100.0 * q, np.full_like(t, 3.0 * q)], -1) for q in range(4)]
    )
    pos[2, :, 1] += np.sin(7 * t)
    required = np.full((4, 4), 1.0)
    found = proximity(pos, required, np.zeros(4))
    assert found.misses == ()
    assert found.closest == brute_force(pos, required, np.zeros(4))[1]


def test_crossing_between_samples():
    """Two vehicles crossing between samples: the samples are far apart, the chords meet."""
    pos = np.array([[[-1.0, 0.0], [1.0, 0.0]], [[0.0, -1.0], [0.0, 1.0]]])
    found = proximity(pos, np.full((2, 2), 0.5), np.zeros(2))
    assert len(found.misses) == 1
    assert found.misses[0].distance == pytest.approx(0.0, abs=1e-12)
    assert found.closest == pytest.approx(np.sqrt(2.0))


def test_one_vehicle_and_one_sample():
    assert proximity(np.zeros((1, 10, 2)), np.zeros((1, 1)), np.zeros(1)).closest == np.inf
    pos = np.array([[[0.0, 0.0]], [[3.0, 4.0]]])
    found = proximity(pos, np.full((2, 2), 9.0), np.zeros(2))
    assert found.misses == () and found.closest == 5.0
