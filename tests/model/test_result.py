"""Tests of fleetplan.model.result: a real plan's JSON round trip, and every unreadable file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import fleetplan
from fleetplan.model.result import (
    RESULT_FORMAT,
    SAMPLE_FIELDS,
    Plan,
    ResultError,
    Samples,
    VehicleTrajectory,
    Violation,
    load_result,
)
from fleetplan.model.scenario import Scenario


@pytest.fixture(scope="module")
def tiny_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Scenario, Plan]:
    from conftest import TINY_YAML

    sc = Scenario.from_text(TINY_YAML)
    plan = fleetplan.plan(sc, seed=0)
    report = fleetplan.verify(sc, plan)
    assert plan.feasible and report.ok, report
    return sc, plan


def test_a_real_plan_survives_the_round_trip_bit_for_bit(
    tiny_plan: tuple[Scenario, Plan], tmp_path: Path
) -> None:
    sc, plan = tiny_plan
    path = plan.to_json(tmp_path / "deep" / "r.json")
    text = path.read_text(encoding="utf-8")
    data = json.loads(text)  # standard JSON: json.loads would accept NaN, so check the text
    assert "NaN" not in text and "Infinity" not in text
    assert data["format"] == RESULT_FORMAT == "fleetplan.result/2" and data["scenario"] == sc.name
    assert data["closest_approach"] == plan.closest_approach == plan.min_separation
    assert "min_separation" not in data  # /1's name, which in a scenario means the requirement
    back = load_result(path)
    assert back.makespan == plan.makespan and back.feasible == plan.feasible
    assert [v.id for v in back.vehicles] == list(sc.ids)
    for mine, theirs in zip(plan.vehicles, back.vehicles):
        for name in SAMPLE_FIELDS:
            assert np.array_equal(getattr(mine.samples, name), getattr(theirs.samples, name))
        assert np.array_equal(mine.segments, theirs.segments)
        assert theirs.directions == (mine.directions or (1,) * len(mine.segments))
    assert Plan.from_json(path).to_dict() == back.to_dict()
    # The plan read back is judged exactly as the plan made.
    assert fleetplan.verify(sc, back).ok


def test_samples_of_a_straight_lane_are_a_trapezoid(tiny_plan: tuple[Scenario, Plan]) -> None:
    """4 m at v_max 1 m/s, a_t 1 m/s^2: 1 s up, 3 s cruise, 1 s down, 5 s in all."""
    _, plan = tiny_plan
    for traj in plan.vehicles:
        s = traj.samples
        assert traj.finish_time == pytest.approx(5.0, abs=1e-3)
        assert s.positions.shape == (len(s.t), 2)
        assert s.x[0] == pytest.approx(1.0) and s.x[-1] == pytest.approx(5.0)
        assert np.max(s.v) == pytest.approx(1.0, abs=1e-6) and np.min(s.v) >= -1e-9
        assert np.max(np.abs(s.y - s.y[0])) < 1e-9  # a straight lane


def test_non_finite_numbers_are_written_as_null() -> None:
    samples = Samples(*(np.zeros(2) for _ in SAMPLE_FIELDS))
    traj = VehicleTrajectory(
        id="v", finish_time=math.inf, segments=np.zeros((1, 4, 2)), samples=samples
    )
    violation = Violation("separation", ("v", "w"), math.nan, (0.0, math.inf), 0.1, "close")
    plan = Plan(
        scenario="s",
        feasible=False,
        makespan=math.inf,
        min_separation=math.inf,
        dt=0.1,
        vehicles=(traj,),
        planner={"nested": [math.nan, np.float64(2.0)], "arr": np.arange(2)},
        violations=(violation,),
    )
    data = plan.to_dict()
    json.dumps(data, allow_nan=False)  # raises on NaN or Infinity
    assert data["makespan"] is None and data["vehicles"][0]["finish_time"] is None
    assert data["planner"] == {"nested": [None, 2.0], "arr": [0, 1]}
    back = Plan.from_dict(data)
    assert back.makespan == math.inf and back.vehicles[0].finish_time == math.inf
    assert math.isnan(back.violations[0].time) and back.violations[0].position[0] == 0.0


def _write(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_unreadable_result_files(tiny_plan: tuple[Scenario, Plan], tmp_path: Path) -> None:
    _, plan = tiny_plan
    good = plan.to_dict()
    cases: dict[str, tuple[Path, str]] = {
        "missing": (tmp_path / "none.json", "no such file"),
        "folder": (tmp_path, "is a directory, expected a result JSON file"),
        "list": (_write(tmp_path / "list.json", [1]), "expected a JSON object with format"),
        "format": (_write(tmp_path / "f.json", {**good, "format": "x/1"}), "format: expected"),
        "field": (
            _write(tmp_path / "k.json", {k: v for k, v in good.items() if k != "dt"}),
            "missing field 'dt'",
        ),
    }
    broken = tmp_path / "broken.json"
    broken.write_text('{"format":\n  ', encoding="utf-8")
    cases["json"] = (broken, "not valid JSON (line 2, column 3)")
    latin = tmp_path / "latin.json"
    latin.write_bytes('{"scenario": "Gr\u00fcn"}'.encode("latin-1"))
    cases["utf8"] = (latin, "not valid UTF-8 text")
    uneven = json.loads(json.dumps(good))
    uneven["vehicles"][0]["samples"]["v"].pop()
    cases["lengths"] = (_write(tmp_path / "u.json", uneven), "arrays of different lengths")
    grids = json.loads(json.dumps(good))
    for name in SAMPLE_FIELDS:
        grids["vehicles"][1]["samples"][name].pop()
    cases["grids"] = (_write(tmp_path / "g.json", grids), "vehicles do not share one time grid")
    for kind, (path, reason) in cases.items():
        with pytest.raises(ResultError) as info:
            load_result(path)
        assert str(info.value).startswith(f"{path}: "), kind
        assert reason in str(info.value), kind
        assert "\n" not in str(info.value), kind
