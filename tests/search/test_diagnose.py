"""Infeasibility that helps (search.diagnose): the binding constraint of an infeasible plan and
the relaxations a quick re-plan finds feasible. Every plan made here goes through the
independent verifier (:func:`fleetplan.verify`)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import fleetplan
from fleetplan.model.result import Plan, Violation
from fleetplan.model.scenario import Scenario
from fleetplan.search.diagnose import (
    Diagnosis,
    binding_constraint,
    diagnose,
    relaxations,
    round_down,
    without_curvature_max,
)

LIMITS = {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0}


def _head_on(length: float, curvature_max: float, **extra: object) -> Scenario:
    """Two vehicles head-on on lanes 0.5 m apart, separation 1 m, radius 0.4 m."""
    return Scenario.from_dict(
        {
            "name": "head-on",
            "min_separation": 1.0,
            "limits": {**LIMITS, "curvature_max": curvature_max},
            "vehicles": [
                {"id": "a", "start": [0, 0, 0], "goal": [length, 0, 0], "radius": 0.4},
                {"id": "b", "start": [length, 0.5, np.pi], "goal": [0, 0.5, np.pi], "radius": 0.4},
            ],
            **extra,
        }
    )


def _checked_plan(sc: Scenario, seconds: float | None = None) -> Plan:
    """The plan of ``sc`` (untimed, so that the test does not depend on the machine's speed),
    verified: the verifier agrees with the planner's own verdict."""
    p = fleetplan.plan(sc, seed=0)
    assert fleetplan.verify(sc, p).ok == p.feasible
    return p


def _plan_stub(violations: tuple[Violation, ...], makespan: float = 3.0) -> Plan:
    return Plan(
        "s",
        not violations and math.isfinite(makespan),
        makespan,
        0.7,
        0.01,
        (),
        violations=violations,
    )


def _violation(kind: str, vehicles: tuple[str, ...], amount: float) -> Violation:
    return Violation(kind, vehicles, 1.0, (0.0, 0.0), amount, f"{kind} {amount}")


def test_round_down_to_a_tenth_or_a_hundredth() -> None:
    assert round_down(0.5000705) == 0.5
    assert round_down(0.4999) == 0.4
    assert round_down(0.96) == 0.9
    assert round_down(1.0) == 1.0
    assert round_down(0.057) == 0.05
    assert round_down(0.0) == 0.0 and round_down(math.inf) == 0.0


def test_the_worst_violation_relative_to_its_limit_binds() -> None:
    """0.15 m short of a 1 m separation (15 %) binds over 0.2 1/m above a curvature_max of
    2 1/m (10 %), though 0.2 > 0.15; a depth is measured against the radius (0.4 m)."""
    sc = _head_on(12.0, 2.0)
    sep = _violation("separation", ("a", "b"), 0.15)
    curv = _violation("curvature", ("a",), 0.2)
    assert binding_constraint(sc, _plan_stub((curv, sep))) == ("separation", "separation 0.15")
    wall = _violation("obstacle", ("b",), 0.08)  # 20 % of the radius
    assert binding_constraint(sc, _plan_stub((curv, sep, wall)))[0] == "obstacle"
    # No violation of its own: the verifier's first failed check, else an incomplete plan.
    failed = [("speed", "a: peak speed 2.1 m/s > v_max 2.0 m/s")]
    assert binding_constraint(sc, _plan_stub(()), failed) == failed[0]
    assert binding_constraint(sc, _plan_stub((), math.inf))[0] == "incomplete"


def test_relaxations_follow_the_violations() -> None:
    """A curvature limit is always worth relaxing; the separation only for a pair too close
    (down to the closest approach, rounded down); the workspace when a pair is too close or a
    vehicle leaves it."""
    sc = _head_on(12.0, 0.5, workspace=[-1, -3, 13, 3])
    sep = _violation("separation", ("a", "b"), 0.3)
    changes = [c for c, _ in relaxations(sc, _plan_stub((sep,)))]
    assert changes == ["without curvature_max", "with min_separation 0.7", "without the workspace"]
    lowered = dict(relaxations(sc, _plan_stub((sep,))))["with min_separation 0.7"]
    # The discs' radii (0.4 + 0.4) still hold them 0.8 m apart.
    assert lowered.min_separation == 0.7 and lowered.separation(0, 1) == 0.8
    curv = _violation("curvature", ("a",), 0.3)
    assert [c for c, _ in relaxations(sc, _plan_stub((curv,)))] == ["without curvature_max"]


def test_a_plan_judged_against_a_larger_separation_is_diagnosed_by_its_failed_checks() -> None:
    """A plan read back (no violations of its own) for lanes 0.5 m apart planned with a
    separation of 0.5 m, judged against 1.0 m: the verifier's failed separation check binds,
    and the separation the plan achieved (rounded down) is what a quick re-plan confirms."""
    loose = _head_on(12.0, 0.5, min_separation=0.5)
    p = _checked_plan(loose)
    assert p.feasible and 0.5 <= p.closest_approach < 1.0
    strict = _head_on(12.0, 0.5)
    report = fleetplan.verify(strict, p)
    failed = [(c.name, c.message) for c in report.violations]
    assert [name for name, _ in failed] == ["separation"]
    d = diagnose(strict, p, lambda relaxed, _: _checked_plan(relaxed), failed_checks=failed)
    assert d.binding == "separation" and d.detail == failed[0][1]
    low = round_down(p.closest_approach)
    assert f"feasible with min_separation {low:g}" in d.suggestions


def test_without_curvature_max_removes_every_bound() -> None:
    doc = {
        "name": "mixed",
        "limits": {**LIMITS, "curvature_max": 0.5},
        "vehicles": [
            {"id": "a", "start": [0, 0, 0], "goal": [5, 0, 0], "limits": {"curvature_max": 1.0}},
            {"id": "b", "start": [0, 2, 0], "goal": [5, 2, 0], "limits": {"v_max": 1.0}},
        ],
    }
    sc = without_curvature_max(Scenario.from_dict(doc))
    assert [sc.vehicle_limits(i).curvature_max for i in range(2)] == [None, None]
    assert sc.vehicle_limits(1).v_max == 1.0  # other overrides stay


def test_a_short_head_on_pass_is_freed_by_either_relaxation() -> None:
    """Lanes of 3 m: a 0.25 m swerve each is too sharp for a 2 m turning radius, so the pair
    comes too close. Without curvature_max they swerve; with the separation lowered to the
    closest approach achieved (rounded down) they pass as planned."""
    sc = _head_on(3.0, 0.5)
    p = _checked_plan(sc)
    assert not p.feasible and {v.kind for v in p.violations} == {"separation"}
    seen: list[Scenario] = []

    def replan(relaxed: Scenario, seconds: float) -> Plan:
        assert seconds == 1.5
        seen.append(relaxed)
        return _checked_plan(relaxed, seconds)

    d = diagnose(sc, p, replan, seconds=1.5)
    low = round_down(p.closest_approach)
    assert d.binding == "separation" and "need 1.000 m" in d.detail
    assert d.suggestions == (
        "feasible without curvature_max",
        f"feasible with min_separation {low:g}",
    )
    assert len(seen) == 2 and seen[1].min_separation == low < 1.0
    assert d.summary().startswith("binding constraint: separation (")
    assert d.summary().endswith("; feasible without curvature_max; " + d.suggestions[1])


def test_a_u_turn_in_a_small_yard_needs_a_smaller_turning_radius() -> None:
    """A U-turn onto a lane 1 m over, in a yard 3 m high: a 2 m turning radius cannot do it
    forwards (the planner bends the path past the limit); without the limit it can."""
    sc = Scenario.from_dict(
        {
            "name": "u-turn",
            "limits": {**LIMITS, "curvature_max": 0.5},
            "workspace": [-3, -1, 3, 2],
            "vehicles": [{"id": "a", "start": [0, 0, 0], "goal": [0, 1, np.pi], "radius": 0.2}],
        }
    )
    p = _checked_plan(sc)
    assert not p.feasible
    d = diagnose(sc, p, lambda relaxed, _: _checked_plan(relaxed))
    assert d.binding == "curvature"
    assert d.suggestions == ("feasible without curvature_max",)


def test_a_feasible_plan_has_nothing_to_diagnose() -> None:
    sc = _head_on(12.0, 0.5)
    p = _checked_plan(sc)
    assert p.feasible

    def replan(relaxed: Scenario, seconds: float) -> Plan:
        raise AssertionError("a feasible plan is not re-planned")

    assert diagnose(sc, p, replan) == Diagnosis(None, "", ())
    assert diagnose(sc, p, replan).summary() == ""


def test_no_quick_fix_is_said_so() -> None:
    """An obstacle hit with no constraint to relax: only the binding constraint is named."""
    sc = Scenario.from_dict(
        {
            "name": "plain",
            "limits": LIMITS,
            "vehicles": [{"id": "a", "start": [0, 0, 0], "goal": [5, 0, 0], "radius": 0.4}],
        }
    )
    hit = _violation("obstacle", ("a",), 0.1)
    d = diagnose(sc, _plan_stub((hit,)), lambda *_: pytest.fail("nothing to re-plan"))
    assert d == Diagnosis("obstacle", "obstacle 0.1", (), ())
    assert d.summary() == "binding constraint: obstacle (obstacle 0.1)"
    # Tried and failed: said so; a search out of time says that more time may do.
    tried = Diagnosis("separation", "x", (), ("without curvature_max",))
    assert tried.summary().endswith("no quick fix found (tried without curvature_max)")
    late = replace(_plan_stub((hit,)), planner={"stopped_early": True})
    d = diagnose(sc, late, lambda *_: pytest.fail("nothing to re-plan"))
    assert d.stopped_early and d.summary().endswith("a longer time limit may find a feasible plan")
