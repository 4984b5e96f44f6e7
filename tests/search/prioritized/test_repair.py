"""The repair policies of prioritised planning: re-planning the vehicles of a small miss with a
larger margin, a swap that lets two vehicles parked on each other's way pass, and the record of
failed swaps.

Every plan made here goes through the independent verifier (:func:`fleetplan.verification.judge.verify`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from search.prioritized.fleet_setup import Setup, timed_setup

from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario
from fleetplan.search.build import build_plan
from fleetplan.search.prioritized import repair
from fleetplan.search.prioritized.draft import Draft
from fleetplan.search.prioritized.repair import replan_failed, replan_involved
from fleetplan.search.prioritized.rounds import prioritized_search
from fleetplan.search.prioritized.traffic import traffic_for
from fleetplan.verification.judge import verify


def test_replan_involved_replans_only_the_named_vehicles_with_the_larger_margin() -> None:
    """After a final check's small miss the planner asks for more room and re-plans only the
    vehicles involved (:func:`replan_involved`); the others keep their decision vectors, and the
    re-planned fleet is feasible in the search with the larger margin and verified."""
    s = timed_setup(Scenario.from_dict(generate("random", 6, seed=4)))
    found = prioritized_search(s.ctx, s.start, s.solo_time).candidate
    ctx = replace(s.ctx, cost=replace(s.ctx.cost, margin=4.0 * s.ctx.cost.margin))
    repaired = replan_involved(ctx, found, [1, 3])
    assert repaired is not None and repaired.still == []
    new = repaired.draft.candidate(6)
    for i in (0, 2, 4, 5):
        assert np.array_equal(new.xs[i], found.xs[i])
    fc = ctx.fleet_cost(new.encodings, range(6))
    assert bool(fc.evaluate(np.concatenate(new.xs)[None]).feasible[0])
    assert ctx.counters.mended == 2
    assert verify(s.scenario, build_plan(ctx, new, 0.01).plan).ok
    assert replan_involved(ctx, found, []) is None


def _a_blocked(s: Setup) -> Draft:
    """The corridor with b planned first at its solo plan and a, planned against b parked at
    its goal, failed."""
    ctx, start = s.ctx, s.start
    fixed = {1: start.xs[1].copy()}
    horizon = ctx.finish(1, start.encodings[1], fixed[1])
    traffic = traffic_for(ctx, start.encodings, [0], fixed, [], horizon)
    fc = ctx.fleet_cost(start.encodings, [0], traffic)
    run = ctx.run_swarm(fc, "a", start.xs[0][None], ctx.swarm)
    assert not run.feasible
    return Draft.of(start, fixed).with_plan(0, run.x)


def test_swap_lets_two_vehicles_parked_on_each_others_way_pass(corridor: Setup) -> None:
    """Two vehicles in a corridor too narrow to pass a parked disc (centres keep within 2.5 m
    of its axis, separation 3 m) but wide enough to pass each other moving, each goal on the
    other's way: whichever is planned first parks where the second must pass, so no priority
    order works. The repair's swap (:func:`repair.swap_with_blocker`) lets the failed one pass
    first and re-plans the other to arrive after it; the pair is then feasible and verified,
    and b departs late or drives slower to let a by."""
    ctx = corridor.ctx
    repaired = replan_failed(ctx, _a_blocked(corridor), [0], ctx.swarm, rescue=False)
    assert repaired.still == []
    assert ctx.counters.swapped == 1
    cand = repaired.draft.candidate(2)
    fc = ctx.fleet_cost(cand.encodings, [0, 1])
    assert bool(fc.evaluate(np.concatenate(cand.xs)[None]).feasible[0])
    assert cand.xs[1][-2] > 0.0 or cand.xs[1][-1] < 1.0
    report = verify(corridor.scenario, build_plan(ctx, cand, 0.01).plan)
    assert report.ok, report.summary()


def test_a_swap_that_failed_is_not_tried_again_for_the_same_pair(
    corridor: Setup, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The repair keeps the pairs whose swap failed: the next round's repair of the same
    vehicle skips them (the swap is forced to fail here; the corridor gives a vehicle with one
    vehicle in its way)."""
    ctx = corridor.ctx
    tried: list[tuple[int, int]] = []

    def failing_swap(ctx, draft, i, b, settings):  # type: ignore[no-untyped-def]
        tried.append((i, b))

    monkeypatch.setattr(repair, "swap_with_blocker", failing_swap)
    draft = _a_blocked(corridor)
    first = replan_failed(ctx, draft, [0], ctx.swarm, rescue=False)
    assert first.still == [0]
    assert tried == [(0, 1)] and first.failed_swaps == {(0, 1)}
    again = replan_failed(
        ctx, first.draft, [0], ctx.swarm, rescue=False, failed_swaps=first.failed_swaps
    )
    assert again.still == [0]
    assert tried == [(0, 1)]  # not again
    # Without the record (the default), every repair tries it.
    assert replan_failed(ctx, again.draft, [0], ctx.swarm, rescue=False).still == [0]
    assert tried == [(0, 1), (0, 1)]
