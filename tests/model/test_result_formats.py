"""Result files of format /1 (``min_separation``) still read, as /2 (``closest_approach``).

The fixture ``tests/fixtures/results/tiny-result-1.json`` was written by the /1 writer itself
(``fleetplan.result/1``), for ``tiny.yaml`` beside it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fleetplan
from fleetplan.model.result import (
    RESULT_FORMAT,
    RESULT_FORMATS_V1,
    SAMPLE_FIELDS,
    ResultError,
    load_result,
    upgrade_document,
)
from fleetplan.model.scenario import Scenario

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "results"
V1_FILES = ["tiny-result-1.json"]


@pytest.mark.parametrize("name", V1_FILES)
def test_a_v1_file_reads_as_v2_and_verifies(name: str, tmp_path: Path) -> None:
    path = FIXTURES / name
    raw = json.loads(path.read_text(encoding="utf-8"))
    assert raw["format"] in RESULT_FORMATS_V1 and "closest_approach" not in raw
    plan = load_result(path)
    assert plan.closest_approach == plan.min_separation == raw["min_separation"] == 2.0
    assert plan.makespan == raw["makespan"] and plan.dt == raw["dt"]
    for vehicle, data in zip(plan.vehicles, raw["vehicles"], strict=True):
        assert vehicle.id == data["id"] and vehicle.finish_time == data["finish_time"]
        for field in SAMPLE_FIELDS:
            assert np.array_equal(getattr(vehicle.samples, field), data["samples"][field])
    sc = Scenario.from_file(FIXTURES / "tiny.yaml")
    assert fleetplan.verify(sc, plan).ok
    # Written again, it is /2, and reads back to the same plan.
    data = json.loads(plan.to_json(tmp_path / "again.json").read_text(encoding="utf-8"))
    assert data["format"] == RESULT_FORMAT and data["closest_approach"] == 2.0
    assert "min_separation" not in data
    assert {k: v for k, v in data.items() if k not in ("format", "closest_approach")} == {
        k: v for k, v in raw.items() if k not in ("format", "min_separation")
    }
    assert load_result(tmp_path / "again.json").to_dict() == plan.to_dict()


def test_upgrade_renames_one_field_and_leaves_its_input_alone() -> None:
    v1 = {"format": "fleetplan.result/1", "min_separation": None, "makespan": 3.0}
    v2 = upgrade_document(v1)
    assert v2 == {"format": RESULT_FORMAT, "closest_approach": None, "makespan": 3.0}
    assert v1 == {"format": "fleetplan.result/1", "min_separation": None, "makespan": 3.0}
    assert upgrade_document(v2) is v2
    with pytest.raises(ValueError, match=r"^format: expected 'fleetplan.result/2' \(or a /1"):
        upgrade_document({"format": "fleetplan.result/3"})


@pytest.mark.parametrize(
    ("format_", "missing"),
    [("fleetplan.result/1", "min_separation"), (RESULT_FORMAT, "closest_approach")],
)
def test_a_missing_approach_is_named_as_its_format_calls_it(
    format_: str, missing: str, tmp_path: Path
) -> None:
    data = json.loads((FIXTURES / V1_FILES[0]).read_text(encoding="utf-8"))
    del data["min_separation"]
    data["format"] = format_
    path = tmp_path / "r.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ResultError, match=f"^{path}: missing field '{missing}'$"):
        load_result(path)
