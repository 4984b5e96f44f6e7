"""The planning order: longest time alone first, ties by id, and the re-ordering after a
failure."""

from __future__ import annotations

import numpy as np

from fleetplan.search.prioritized.order import priority_order, reorder


def test_priority_order_is_longest_alone_first() -> None:
    ids = ["a", "b", "c", "d", "e"]
    solo = np.array([3.0, 5.0, 3.0, 1.0, 5.0])
    order = priority_order(ids, solo)
    assert order == [1, 4, 0, 2, 3]  # 5 s (b, e by id), 3 s (a, c), then 1 s


def test_blocking_goes_before_time_alone() -> None:
    """A vehicle parked on others' way (positive score) leaves first, one whose goal is on
    others' way (negative) last, whatever their times alone."""
    ids = ["a", "b", "c"]
    solo = np.array([5.0, 1.0, 3.0])
    assert priority_order(ids, solo, np.array([0.0, 2.0, -1.0])) == [1, 0, 2]


def test_reorder_moves_a_failed_vehicle_just_before_what_blocked_it() -> None:
    order = [0, 1, 2, 3, 4]
    # Vehicle 3 met 1 (planned before it) and 4 (parked at its start, later): it goes just
    # before 1; the others keep their order.
    assert reorder(order, [3], {3: [1, 4]}) == [0, 3, 1, 2, 4]
    # Nobody planned before it in its way (or no blockers known): to the front.
    assert reorder(order, [2], {2: [4]}) == [2, 0, 1, 3, 4]
    assert reorder(order, [4], {}) == [4, 0, 1, 2, 3]
    # Two failures, each placed in turn.
    assert reorder(order, [2, 4], {2: [1], 4: [3]}) == [0, 2, 1, 4, 3]
