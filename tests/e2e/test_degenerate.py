"""Degenerate geometry is planned or refused cleanly, never NaN.

For every case: either the scenario is refused (``ScenarioError``, CLI exit 2), or ``plan``
returns a plan whose every number is finite (samples, makespan, finish times) and which the
independent :func:`fleetplan.verification.judge.verify` accepts whenever the plan says it is feasible; an
infeasible plan must say why. Cases the planner gets wrong today are ``xfail(strict=True)`` with
the input and the failure in the reason, so fixing them turns the mark into an error to remove.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES

from fleetplan.model.result import SAMPLE_FIELDS, Plan
from fleetplan.model.scenario import Scenario, ScenarioError
from fleetplan.planner import plan
from fleetplan.verification.judge import verify

PI = math.pi
LIMITS = {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0}
FAST = {"seed": 0, "particles": 10, "iterations": 10}


def scenario(vehicles: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    return {"name": "degenerate", "limits": LIMITS, "planner": FAST, "vehicles": vehicles, **extra}


def vehicle(vid: str, start: list[float], goal: list[float], **extra: Any) -> dict[str, Any]:
    return {"id": vid, "start": start, "goal": goal, **extra}


def finite_numbers(result: Plan) -> list[str]:
    """Names of every non-finite number of a plan (empty when all are finite)."""
    bad = []
    for name in ("makespan", "dt"):
        if not math.isfinite(getattr(result, name)):
            bad.append(f"{name}={getattr(result, name)}")
    for traj in result.vehicles:
        for name in ("finish_time", "departure", "speed_scale", "path_length"):
            if not math.isfinite(getattr(traj, name)):
                bad.append(f"{traj.id}.{name}={getattr(traj, name)}")
        if not np.all(np.isfinite(traj.segments)):
            bad.append(f"{traj.id}.segments")
        for name in SAMPLE_FIELDS:
            values = np.asarray(getattr(traj.samples, name))
            if values.size == 0 or not np.all(np.isfinite(values)):
                bad.append(f"{traj.id}.samples.{name}")
    return bad


def plan_or_refuse(doc: dict[str, Any]) -> tuple[Scenario, Plan] | None:
    """``None`` when the scenario is refused; otherwise the checked plan."""
    try:
        sc = Scenario.from_dict(doc)
    except ScenarioError as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
    result = plan(sc)
    assert finite_numbers(result) == []
    assert 0.0 <= result.makespan
    assert all(tr.finish_time <= result.makespan + 1e-9 for tr in result.vehicles)
    if result.feasible:
        report = verify(sc, result)
        assert report.ok, report.summary()
    else:
        assert result.violations, "an infeasible plan must say what is broken"
    return sc, result


CASES = {
    "start equals goal (same pose)": (
        scenario([vehicle("a", [1.0, 1.0, 0.0], [1.0, 1.0, 0.0])]),
        None,
    ),
    "same position, heading turned by pi/2": (
        scenario([vehicle("a", [1.0, 1.0, 0.0], [1.0, 1.0, PI / 2])]),
        None,
    ),
    "goal straight behind the start heading": (
        scenario([vehicle("a", [0.0, 0.0, 0.0], [-2.0, 0.0, 0.0])]),
        None,
    ),
    "goal behind, facing back": (
        scenario([vehicle("a", [0.0, 0.0, 0.0], [-2.0, 0.0, PI])]),
        None,
    ),
    "one follows the other on the same line": (
        scenario(
            [
                vehicle("lead", [1.0, 0.0, 0.0], [4.0, 0.0, 0.0]),
                vehicle("follower", [0.0, 0.0, 0.0], [3.0, 0.0, 0.0]),
            ],
            min_separation=0.5,
        ),
        None,
    ),
    "head-on on the same line": (
        scenario(
            [
                vehicle("a", [0.0, 0.0, 0.0], [4.0, 0.0, 0.0]),
                vehicle("b", [4.0, 0.0, PI], [0.0, 0.0, PI]),
            ],
            min_separation=0.5,
        ),
        None,
    ),
    "limits of 1e-3 on a 1 m path": (
        {
            **scenario([vehicle("a", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])]),
            "limits": {"v_max": 1e-3, "a_t_max": 1e-3, "a_r_max": 1e-3},
        },
        None,
    ),
}


@pytest.mark.parametrize(
    "doc",
    [
        pytest.param(
            doc, id=name, marks=[pytest.mark.xfail(strict=True, reason=why)] if why else []
        )
        for name, (doc, why) in CASES.items()
    ],
)
def test_planned_finite_and_verified_or_refused(doc: dict[str, Any]) -> None:
    plan_or_refuse(doc)


TRAPEZOID_S = 1.0 / 1e-3 + 1e-3 / 1e-3  # 1 m at v = a = 1e-3: L / v + v / a


def test_tiny_limits_give_a_long_finite_plan() -> None:
    """v_max = a_t_max = a_r_max = 1e-3 on a straight 1 m: the trapezoid closed form, ~1001 s."""
    doc, _ = CASES["limits of 1e-3 on a 1 m path"]
    planned = plan_or_refuse(doc)
    assert planned is not None
    _, result = planned
    assert result.feasible
    # Straight line: accelerate for v/a = 1 s over 0.5 mm, cruise 0.999 m, brake 1 s: 1001 s.
    # No plan can be faster; within 2 % here, see the next test for the exact value.
    assert TRAPEZOID_S * (1 - 1e-9) <= result.makespan <= TRAPEZOID_S * 1.02
    traj = result.vehicles[0]
    assert np.max(np.abs(traj.samples.v)) <= 1e-3 * (1 + 1e-6)
    assert traj.samples.x[-1] == pytest.approx(1.0, abs=1e-9)


def test_tiny_limits_makespan_matches_the_trapezoid() -> None:
    doc, _ = CASES["limits of 1e-3 on a 1 m path"]
    result = plan(Scenario.from_dict(doc))
    assert result.makespan == pytest.approx(TRAPEZOID_S, rel=1e-3)


def test_follower_keeps_its_distance() -> None:
    doc, _ = CASES["one follows the other on the same line"]
    planned = plan_or_refuse(doc)
    assert planned is not None
    _, result = planned
    assert result.feasible
    assert result.min_separation >= 0.5 - 1e-9


def test_head_on_in_open_space_is_feasible() -> None:
    doc, _ = CASES["head-on on the same line"]
    sc = Scenario.from_dict({**doc, "planner": {"seed": 0}})
    result = plan(sc)
    assert result.feasible, [v.message for v in result.violations]
    report = verify(sc, result)
    assert report.ok, report.summary()


def shifted(doc: dict[str, Any], d: float) -> dict[str, Any]:
    """``doc`` translated by (d, d): poses, workspace and obstacles."""
    out = json.loads(json.dumps(doc))
    for v in out["vehicles"]:
        for pose in ("start", "goal"):
            v[pose] = [v[pose][0] + d, v[pose][1] + d, v[pose][2]]
    if out.get("workspace") is not None:
        x0, y0, x1, y1 = out["workspace"]
        out["workspace"] = [x0 + d, y0 + d, x1 + d, y1 + d]
    for obstacle in out.get("obstacles") or []:
        if "circle" in obstacle:
            c = obstacle["circle"]["center"]
            obstacle["circle"]["center"] = [c[0] + d, c[1] + d]
        else:
            obstacle["polygon"] = [[x + d, y + d] for x, y in obstacle["polygon"]]
    return out


@pytest.mark.parametrize(
    ("example", "rel"),
    [
        ("paper.yaml", 1e-9),
        # Workspace and obstacle clearances at 1e6 m round differently (ulp 1e-10 m), and the
        # swarm amplifies any difference: the same quality of plan, not the same digits.
        ("crossing-four.yaml", 1e-3),
    ],
)
def test_far_from_the_origin_plans_like_the_original(example: str, rel: float) -> None:
    doc = yaml.safe_load((EXAMPLES / example).read_text(encoding="utf-8"))
    near = plan_or_refuse(doc)
    far = plan_or_refuse(shifted(doc, 1e6))
    assert near is not None and far is not None
    (_, a), (_, b) = near, far
    assert b.feasible == a.feasible
    assert b.makespan == pytest.approx(a.makespan, rel=rel)
    # Vehicles that do not decide the makespan may finish a little differently (the re-planning
    # of the latest vehicle's neighbours follows the swarm's amplified rounding): their sum is
    # compared, each one only where the plan is the same to the digit.
    total = sum(t.finish_time for t in a.vehicles)
    assert sum(t.finish_time for t in b.vehicles) == pytest.approx(
        total, rel=rel if rel < 1e-6 else 2e-2
    )
    for ta, tb in zip(a.vehicles, b.vehicles, strict=True):
        if rel < 1e-6:  # the same plan, translated
            assert tb.finish_time == pytest.approx(ta.finish_time, rel=rel)
            assert tb.samples.x - 1e6 == pytest.approx(ta.samples.x, abs=1e-6)
            assert tb.samples.y - 1e6 == pytest.approx(ta.samples.y, abs=1e-6)


@pytest.mark.parametrize(
    "name", ["start equals goal (same pose)", "goal straight behind the start heading"]
)
def test_cli_on_degenerate_input_writes_finite_json(
    name: str, tmp_path: Path, run_cli: Any
) -> None:
    """Whatever the planner makes of it, the CLI exits 0, 1 or 2 and writes only finite numbers."""
    doc, _ = CASES[name]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = tmp_path / "r.json"
    res = run_cli("plan", path, "--out", out, "--quiet")
    assert res.code in (0, 1, 2), res.err
    assert "Traceback" not in res.err
    if res.code == 2:
        assert not out.exists()
        return

    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["feasible"] is (res.code == 0)
    # The plan's own numbers; the closest approach of a lone vehicle has no value (see
    # test_cli.py::test_single_vehicle_result_json_is_standard).
    numbers = [data["makespan"], data["dt"]]
    for v in data["vehicles"]:
        numbers += [v["finish_time"], v["departure"], v["speed_scale"], v["path_length"]]
        numbers += [x for column in v["samples"].values() for x in column]
        numbers += [x for seg in v["segments"] for point in seg for x in point]
    assert all(math.isfinite(x) for x in numbers)
