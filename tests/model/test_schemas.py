"""The JSON Schemas of fleetplan.model.schemas: the committed files are current, they are valid
draft 2020-12 schemas, every example scenario and a planned result validate against them, and
broken documents do not."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
import yaml

import fleetplan
from fleetplan.io.clcbs import is_clcbs
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario
from fleetplan.model.schemas import (
    DIALECT,
    SCHEMA_NAMES,
    result_schema,
    scenario_schema,
    schema,
    schema_text,
    write_schema_files,
)

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parents[2]
REGENERATE = (
    "regenerate from the repository root: python -c "
    "\"from fleetplan.model.schemas import write_schema_files as w; w('schemas')\""
)
EXAMPLE_FILES = sorted((ROOT / "examples").rglob("*.yaml")) + sorted(
    (ROOT / "src" / "fleetplan" / "templates").glob("*.yaml")
)


def _validator(name: str) -> Any:
    return jsonschema.Draft202012Validator(schema(name))


def _errors(name: str, document: Any) -> list[str]:
    return [e.message for e in _validator(name).iter_errors(document)]


@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_the_committed_schema_files_are_current(name: str) -> None:
    committed = ROOT / "schemas" / f"{name}.schema.json"
    assert committed.read_text(encoding="utf-8") == schema_text(name), REGENERATE


@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_the_schemas_are_draft_2020_12(name: str, tmp_path: Path) -> None:
    document = schema(name)
    assert document["$schema"] == DIALECT == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(document)
    assert jsonschema.validators.validator_for(document) is jsonschema.Draft202012Validator
    assert json.loads(schema_text(name)) == document
    written = write_schema_files(tmp_path)
    assert [p.name for p in written] == [f"{n}.schema.json" for n in SCHEMA_NAMES]
    with pytest.raises(ValueError, match="unknown name 'plan'; known: scenario, result"):
        schema("plan")


def _kind(document: Any) -> str:
    """What a YAML file under examples/ is: only fleetplan scenarios have this schema."""
    if isinstance(document, dict) and "vehicles" in document:
        return "scenario"
    if is_clcbs(document):
        return "clcbs"
    if isinstance(document, dict) and {"image", "resolution", "origin"} <= document.keys():
        return "ros-map"
    return "unknown"


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_example_scenario_validates(path: Path) -> None:
    document = yaml.safe_load(path.read_text(encoding="utf-8"))
    kind = _kind(document)
    assert kind != "unknown", f"{path}: neither a fleetplan scenario, a CL-CBS instance nor a map"
    if kind != "scenario":
        pytest.skip(f"a {kind} file, not a fleetplan scenario")
    assert _errors("scenario", document) == []
    Scenario.from_file(path)  # and the loader agrees


def test_the_examples_include_the_known_scenarios() -> None:
    names = {p.name for p in EXAMPLE_FILES}
    assert {"paper.yaml", "mixed-yard.yaml", "shelf-aisle.yaml", "scenario.yaml"} <= names


def test_broken_scenarios_do_not_validate() -> None:
    good = yaml.safe_load((ROOT / "examples" / "scenarios" / "mixed-yard.yaml").read_text())
    assert _errors("scenario", good) == []
    cases = {
        "no vehicles": lambda d: d.pop("vehicles"),
        "empty vehicles": lambda d: d.update(vehicles=[]),
        "string number": lambda d: d["vehicles"][0].update(radius="0.2"),
        "short pose": lambda d: d["vehicles"][0].update(start=[1.0, 2.0]),
        "unknown key": lambda d: d.update(speed=3),
        "model-form circle": lambda d: d["obstacles"].append({"center": [1, 1], "radius": 1}),
        "two-vertex polygon": lambda d: d["obstacles"].append({"polygon": [[0, 0], [1, 1]]}),
        "negative limit": lambda d: d["limits"].update(v_max=-1.0),
    }
    for kind, mutate in cases.items():
        broken = copy.deepcopy(good)
        mutate(broken)
        assert _errors("scenario", broken), kind


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A planned, verified result of the tiny scenario, as its JSON file reads."""
    from conftest import TINY_YAML

    sc = Scenario.from_text(TINY_YAML)
    plan = fleetplan.plan(sc, seed=0, dt=0.1)
    report = fleetplan.verify(sc, plan)
    assert plan.feasible and report.ok, report
    path = plan.to_json(tmp_path_factory.mktemp("result") / "tiny.json")
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def test_a_planned_result_validates(planned: dict[str, Any]) -> None:
    assert _errors("result", planned) == []
    # Every field the writer writes is required by the schema, and no other is allowed.
    s = result_schema()
    assert s["required"] == list(planned) and s["additionalProperties"] is False
    vehicle = s["$defs"]["vehicle"]
    assert vehicle["required"] == list(planned["vehicles"][0])
    assert vehicle["properties"]["samples"]["required"] == list(planned["vehicles"][0]["samples"])


def test_nulls_and_violations_validate(planned: dict[str, Any]) -> None:
    document = copy.deepcopy(planned)
    document.update(makespan=None, closest_approach=None, feasible=False)
    document["vehicles"][0]["finish_time"] = None
    document["violations"] = [
        {
            "kind": "separation",
            "vehicles": ["a", "b"],
            "time": 1.0,
            "position": [1.0, None],
            "amount": 0.1,
            "message": "too close",
        }
    ]
    assert _errors("result", document) == []
    assert _errors("result", Plan.from_dict(document).to_dict()) == []


def _set(path: tuple[Any, ...], value: Any) -> Any:
    def mutate(document: dict[str, Any]) -> None:
        *parents, last = path
        for key in parents:
            document = document[key]
        document[last] = value

    return mutate


def _delete(path: tuple[Any, ...]) -> Any:
    def mutate(document: dict[str, Any]) -> None:
        *parents, last = path
        for key in parents:
            document = document[key]
        del document[last]

    return mutate


SAMPLE_X = ("vehicles", 0, "samples", "x")


@pytest.mark.parametrize(
    "mutate",
    [
        _delete(("closest_approach",)),
        _delete(("vehicles", 1, "samples", "heading")),
        _delete(("vehicles", 0, "path_length")),
        _set(("vehicles", 0, "samples", "x", 3), "1.0"),  # a string in a number array
        _set(SAMPLE_X, "1.0"),
        _set(("vehicles", 0, "segments", 0, 1), [1.0]),
        _set(("vehicles", 0, "directions", 0), 0),
        _set(("format",), "fleetplan.result/1"),
        _set(("min_separation",), 2.0),  # the /1 name is not /2
        _set(("feasible",), "yes"),
        _set(("dt",), 0.0),
        _set(("violations",), [{"kind": "separation"}]),
    ],
    ids=lambda m: repr(m.__closure__[0].cell_contents),
)
def test_broken_results_do_not_validate(planned: dict[str, Any], mutate: Any) -> None:
    document = copy.deepcopy(planned)
    mutate(document)
    assert _errors("result", document)


def test_v1_files_validate_only_once_read(planned: dict[str, Any]) -> None:
    from fleetplan.model.result import load_result

    for name in ("tiny-result-1.json",):
        path = ROOT / "tests" / "fixtures" / "results" / name
        assert _errors("result", json.loads(path.read_text(encoding="utf-8")))
        assert _errors("result", json.loads(json.dumps(load_result(path).to_dict()))) == []
    assert scenario_schema()["properties"]["vehicles"]["minItems"] == 1
