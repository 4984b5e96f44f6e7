"""Tests of fleetplan.io.loader: one loader, dispatching on the document's format."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from fleetplan.io import loader
from fleetplan.io.errors import ScenarioError
from fleetplan.io.loader import ScenarioDocument, read_scenario_document, scenario_document
from fleetplan.model.scenario import Scenario

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
TOUCHING = FIXTURES.parent / "clcbs_handmade" / "touching.yaml"
EMPTY = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"


def fleet_doc() -> dict[str, Any]:
    return {
        "name": "pair",
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "vehicles": [{"id": "a", "start": [0, 0, 0], "goal": [4, 0, 0]}],
    }


def instance() -> dict[str, Any]:
    return {
        "agents": [{"name": "a0", "start": [5, 5, 0], "goal": [20, 5, 1.57]}],
        "map": {"dimensions": [30, 40], "obstacles": [[12.5, 10.0]]},
    }


def test_a_fleetplan_document_is_passed_on_as_it_is() -> None:
    doc = fleet_doc()
    got = scenario_document(doc, "s.yaml")
    assert got == ScenarioDocument(doc, "s.yaml", clcbs=False) and got.data is doc
    err = ScenarioError("vehicles[0].start", "bad")
    assert got.restate(err) is err


def test_a_clcbs_instance_is_converted_and_named() -> None:
    got = scenario_document(instance(), "<document>")
    assert got.clcbs and got.data["name"] == "clcbs-30x40-1agents"
    assert got.data["vehicles"][0]["goal"] == [20.0, 5.0, -1.57]
    assert scenario_document(instance(), stem="ex0").data["name"] == "ex0"
    assert scenario_document(instance(), stem="ex0", name="mine").data["name"] == "mine"
    restated = got.restate(ScenarioError("vehicles[0].goal", "near vehicles[0].start"))
    assert str(restated) == "agents[0].goal: near agents[0].start"


def test_options_for_another_format_are_refused() -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_document(fleet_doc(), "s.yaml", radius=1.0, v_max=2.0)
    assert str(info.value) == "s.yaml: not a CL-CBS instance, so radius, v_max cannot apply"
    # A file's stem is the loader's default, not an option: a fleetplan file keeps its own name.
    assert scenario_document(fleet_doc(), stem="other").data["name"] == "pair"


@pytest.mark.parametrize("value", [[1, 2], "text", None, 3])
def test_the_top_level_must_be_a_mapping(value: Any) -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_document(value, "<document>")
    assert info.value.field == "<document>"
    assert info.value.reason.startswith("top level must be a mapping, got ")


def test_bad_option_values_are_the_callers_errors() -> None:
    with pytest.raises(ValueError, match=r"^radius: must be >= 0, got -1$") as info:
        scenario_document(instance(), radius=-1)
    assert not isinstance(info.value, ScenarioError)
    with pytest.raises(TypeError, match="allow_reverse"):
        scenario_document(instance(), allow_reverse="yes")


def test_a_converter_bug_is_still_one_scenario_error(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[Any] = []

    def broken(data: Any, **options: Any) -> Any:
        seen.append(options)
        raise KeyError("start")

    monkeypatch.setattr(loader, "clcbs_conversion", broken)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(instance())
    assert str(info.value) == "<document>: cannot convert CL-CBS instance (KeyError: 'start')"
    assert seen == [{}]


def test_files_dispatch_the_same_way(tmp_path: Path) -> None:
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(fleet_doc()), encoding="utf-8")
    assert read_scenario_document(plain) == ScenarioDocument(fleet_doc(), str(plain))
    converted = read_scenario_document(EMPTY, radius=1.0)
    assert converted.clcbs and converted.source == str(EMPTY)
    assert converted.data["name"] == EMPTY.stem
    assert {v["radius"] for v in converted.data["vehicles"]} == {1.0}
    # The model reads exactly what the loader hands it.
    assert Scenario.from_file(EMPTY, radius=1.0) == Scenario.from_document(converted)
    assert converted.adjustments == ()


def test_what_a_conversion_adjusted_reaches_the_scenario() -> None:
    """The obstacles and map edges a conversion moved travel on the document into
    ``Scenario.adjustments`` (and a copy with other planner settings keeps them)."""
    converted = read_scenario_document(TOUCHING)
    assert [a.field for a in converted.adjustments] == ["workspace[0]", "obstacles[0].radius"]
    sc = Scenario.from_document(converted)
    assert sc.adjustments == converted.adjustments
    assert sc.with_planner(particles=4).adjustments == converted.adjustments
    # Read back from the file it converts to, the scenario is the same problem; what was
    # adjusted is the conversion's record, not the file's.
    again = Scenario.from_dict(sc.to_dict())
    assert again.adjustments == () and again.obstacles == sc.obstacles
    assert again.workspace == sc.workspace


def test_a_ros_map_yaml_is_named_as_such() -> None:
    doc = {"image": "site.pgm", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0}
    with pytest.raises(ScenarioError, match="ROS map YAML .* map: <file>"):
        scenario_document(doc, "site.yaml")
