"""Tests of fleetplan.io.clcbs: CL-CBS instances in (through the one loader too), and the CLI
commands that read them."""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import fleetplan
from fleetplan.cli import main as cli_main
from fleetplan.cli.clcbs import scenario_from_args
from fleetplan.cli.parser import clcbs_kwargs, clcbs_options
from fleetplan.io.clcbs import (
    CLCBS_DEFAULTS,
    CLCBS_FOOTPRINT,
    CLCBS_RULE_SEPARATION,
    CLEARANCE_MARGIN_M,
    Adjustment,
    body_extents,
    body_gaps,
    car_corners,
    check_clcbs_options,
    clcbs_conversion,
    convert_clcbs,
    heading_from_yaw,
    in_instance_terms,
    is_clcbs,
    read_instance,
    yaw_from_heading,
)
from fleetplan.model.scenario import Circle, Footprint, Scenario, ScenarioError

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
EMPTY = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"
OBSTACLE = FIXTURES / "map_50by50_obst25_agents5_ex0.yaml"
#: Hand-made: a start body 0.5 m from an obstacle point, a car corner 1.59 mm past the map edge.
TOUCHING = FIXTURES.parent / "clcbs_handmade" / "touching.yaml"
CAR = Footprint(**CLCBS_FOOTPRINT)
ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str]) -> int:
    """``fleetplan`` in-process, as an exit code (argument errors are 2 whether main returns
    it or argparse raises SystemExit)."""
    try:
        return cli_main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


def raw(path: Path) -> dict[str, Any]:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def instance() -> dict[str, Any]:
    """A small hand-made CL-CBS instance (every yaw CL-CBS uses, and one placeholder point)."""
    return {
        "agents": [
            {"name": "a0", "start": [5, 5, 0], "goal": [20, 5, 1.57]},
            {"name": "a1", "start": [5, 15, 1.57], "goal": [20, 15, -1.57]},
            {"name": "a2", "start": [5, 25, 3.14], "goal": [20, 25, -1.57]},
        ],
        "map": {"dimensions": [30, 40], "obstacles": [[12.5, 10.0], [-1, -1]]},
    }


# -- conversion -----------------------------------------------------------------------------------
def test_fixtures_are_unchanged_clcbs_instances_with_their_licence() -> None:
    assert (FIXTURES / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    for path in sorted(FIXTURES.glob("*.yaml")):
        assert is_clcbs(raw(path)), path


@pytest.mark.parametrize("path", [EMPTY, OBSTACLE], ids=["empty", "obstacle"])
def test_fixture_conversion(path: Path) -> None:
    data = raw(path)
    doc = convert_clcbs(data, name=path.stem)
    sc = Scenario.from_dict(doc)
    W, H = data["map"]["dimensions"]
    assert sc.name == path.stem
    assert sc.workspace == (0.0, 0.0, W, H) and sc.adjustments == ()
    # CL-CBS's car, and no rule between poses: the bodies themselves must not overlap.
    assert sc.min_separation is None and sc.min_clearance == 0.0
    assert sc.footprint == CAR == Footprint(front=2.0, rear=1.0, width=2.0)
    assert sc.ids == tuple(a["name"] for a in data["agents"])
    lim = sc.limits
    assert (lim.v_max, lim.a_t_max, lim.a_r_max) == (2.0, 1.0, 1.0)
    assert lim.curvature_max == pytest.approx(1 / 3) and lim.allow_reverse
    for i, (agent, vehicle) in enumerate(zip(data["agents"], sc.vehicles)):
        assert sc.vehicle_footprint(i) == CAR and vehicle.footprint is None
        assert not vehicle.radius_given and sc.separation(i, (i + 1) % 5) == 0.0
        for key in ("start", "goal"):
            x, y, yaw = agent[key]
            vx, vy, heading = getattr(vehicle, key)
            assert (vx, vy) == (x, y)
            # CL-CBS's car moves along (cos(-yaw), sin(-yaw)): the heading points the same way.
            assert (math.cos(heading), math.sin(heading)) == pytest.approx(
                (math.cos(-yaw), math.sin(-yaw)), abs=1e-12
            )
            assert -math.pi < heading <= math.pi
            assert heading == -yaw  # the fixtures' yaws need no wrapping: exact
    inside = [
        p for p in data["map"]["obstacles"] if 0 <= p[0] <= W and 0 <= p[1] <= H
    ]  # the empty maps' placeholder (-1, -1) lies outside and is dropped
    assert len(sc.obstacles) == len(inside)
    for obstacle, point in zip(sc.obstacles, inside):
        assert isinstance(obstacle, Circle)
        assert obstacle.center == tuple(point) and obstacle.radius == 0.8


def test_conversion_details_and_options() -> None:
    doc = convert_clcbs(instance())
    assert doc["name"] == "clcbs-30x40-3agents"
    assert doc["footprint"] == {"front": 2.0, "rear": 1.0, "width": 2.0}
    assert "min_separation" not in doc and all("radius" not in v for v in doc["vehicles"])
    assert [v["start"][2] for v in doc["vehicles"]] == [0.0, -1.57, -3.14]
    assert [v["goal"][2] for v in doc["vehicles"]] == [-1.57, 1.57, 1.57]
    assert doc["obstacles"] == [{"circle": {"center": [12.5, 10.0], "radius": 0.8}}]
    assert doc["workspace"] == [0.0, 0.0, 30.0, 40.0]
    custom = convert_clcbs(
        instance(),
        radius=1.0,
        obstacle_radius=0.5,
        v_max=3.0,
        a_t_max=0.5,
        a_r_max=0.25,
        curvature_max=None,
        allow_reverse=False,
        name="mine",
    )
    sc = Scenario.from_dict(custom)
    assert sc.name == "mine" and sc.footprint is None
    assert sc.min_separation == 2.0 and sc.separation(0, 1) == 2.0  # discs: 2 x radius
    assert {v.radius for v in sc.vehicles} == {1.0}
    assert sc.obstacles[0].radius == 0.5
    lim = sc.limits
    assert (lim.v_max, lim.a_t_max, lim.a_r_max, lim.curvature_max) == (3.0, 0.5, 0.25, None)
    assert lim.allow_reverse is False


def test_input_document_is_not_modified() -> None:
    data = instance()
    before = copy.deepcopy(data)
    convert_clcbs(data)
    assert data == before


def test_heading_wrap() -> None:
    assert heading_from_yaw(0.0) == 0.0 and math.copysign(1, heading_from_yaw(0.0)) == 1
    assert heading_from_yaw(math.pi) == math.pi  # -pi is outside (-pi, pi]
    assert heading_from_yaw(-math.pi) == math.pi
    assert heading_from_yaw(4.0) == pytest.approx(2 * math.pi - 4.0)
    assert heading_from_yaw(-7.0) == pytest.approx(7.0 - 2 * math.pi)
    headings = np.linspace(-10, 10, 101)
    yaw = yaw_from_heading(headings)
    assert np.all((yaw > -math.pi) & (yaw <= math.pi))
    assert np.allclose(np.exp(1j * yaw), np.exp(-1j * headings))


def _set(doc: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    target: Any = doc
    for part in path[:-1]:
        target = target[part]
    if value is _DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return doc


_DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "field", "reason"),
    [
        (("agents", 2, "start"), [1, 2], "agents[2].start", "must be [x, y, yaw]"),
        (("agents", 2, "start"), [1, 2, "0"], "agents[2].start", "must be [x, y, yaw]"),
        (("agents", 1, "goal"), [1, 2, True], "agents[1].goal", "must be [x, y, yaw]"),
        (("agents", 1, "goal"), [1, 2, float("nan")], "agents[1].goal", "must be [x, y, yaw]"),
        (("agents", 0, "goal"), _DELETE, "agents[0].goal", "required"),
        (("agents", 0, "name"), "", "agents[0].name", "must be a non-empty string"),
        (("agents", 0, "name"), 7, "agents[0].name", "must be a non-empty string"),
        (("agents", 2, "name"), "a0", "agents[2].name", "duplicate name 'a0' (also agents[0])"),
        (("agents", 1, "speed"), 3, "agents[1].speed", "unknown key"),
        (("agents", 1), "a1", "agents[1]", "must be a mapping {name, start, goal}"),
        (("agents",), [], "agents", "must be a non-empty list of {name, start, goal}"),
        (("agents",), None, "agents", "must be a non-empty list of {name, start, goal}"),
        (("map", "dimensions"), [50], "map.dimensions", "must be [W, H] with W > 0 and H > 0"),
        (("map", "dimensions"), [50, 0], "map.dimensions", "must be [W, H] with W > 0 and H > 0"),
        (("map", "dimensions"), "50x50", "map.dimensions", "must be [W, H] with W > 0 and H > 0"),
        (("map", "dimensions"), _DELETE, "map.dimensions", "required"),
        (("map", "obstacles", 1), [1, 2, 3], "map.obstacles[1]", "must be [x, y]"),
        (("map", "obstacles"), {"a": 1}, "map.obstacles", "must be a list of [x, y]"),
        (("map", "size"), 3, "map.size", "unknown key"),
        (("map",), [50, 50], "map", "must be a mapping with dimensions and obstacles"),
        (("schedule",), {}, "schedule", "unknown key (a CL-CBS instance has agents and map)"),
    ],
)
def test_malformed_instances_name_the_field(
    path: tuple[Any, ...], value: Any, field: str, reason: str
) -> None:
    doc = _set(instance(), path, value)
    with pytest.raises(ScenarioError) as info:
        convert_clcbs(doc)
    assert (info.value.field, info.value.reason) == (field, reason)
    # The scenario loader reports the same error through its hook.
    with pytest.raises(ScenarioError) as again:
        Scenario.from_dict(doc)
    assert str(again.value) == str(info.value)


def test_obstacles_may_be_null_as_in_yaml() -> None:
    doc = _set(instance(), ("map", "obstacles"), None)
    assert convert_clcbs(doc)["obstacles"] == []
    del doc["map"]["obstacles"]
    assert convert_clcbs(doc)["obstacles"] == []


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radius": -1.0}, "radius: must be >= 0"),
        ({"v_max": 0.0}, "v_max: must be > 0"),
        ({"curvature_max": float("inf")}, "curvature_max: must be a finite number"),
        ({"a_t_max": "1"}, "a_t_max: must be a finite number"),
        ({"obstacle_radius": None}, "obstacle_radius: must be a finite number"),
        ({"name": " "}, "name: must be a non-empty string"),
        ({"radius": float("nan")}, "radius: must be a finite number"),
        ({"clcbs_rule": True, "min_separation": 3.0}, "min_separation: clcbs_rule sets it"),
    ],
)
def test_bad_options(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(")):
        convert_clcbs(instance(), **kwargs)
    with pytest.raises(TypeError, match="allow_reverse"):
        convert_clcbs(instance(), allow_reverse=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="clcbs_rule: must be True or False"):
        convert_clcbs(instance(), clcbs_rule="yes")
    with pytest.raises(TypeError, match="^footprint: unknown CL-CBS conversion option; known: "):
        check_clcbs_options(footprint={"front": 1.0})


def test_from_file_reads_instances() -> None:
    sc = Scenario.from_file(OBSTACLE)
    # Named after the file: a plan made by `fleetplan plan` must match the scenario that
    # `fleetplan verify` reads from the same file.
    assert sc.name == OBSTACLE.stem == Scenario.from_file(str(OBSTACLE), radius=1.8).name
    assert Scenario.from_file(OBSTACLE, radius=1.8).min_separation == 3.6  # the old conversion
    assert len(sc.vehicles) == 5 and len(sc.obstacles) == 25
    assert sc.vehicles[1].start == (24.0, 44.0, -1.57)
    assert Scenario.from_dict(raw(OBSTACLE)).name == "clcbs-50x50-5agents"  # no file, no stem


def test_cli_plan_then_verify_a_clcbs_instance(tmp_path: Path) -> None:
    """`fleetplan plan INSTANCE` then `fleetplan verify INSTANCE RESULT` agree on the scenario
    (they once named it differently, and verify failed every CL-CBS plan)."""
    out = tmp_path / "r.json"
    assert main(["plan", str(EMPTY), "--out", str(out), "--time-limit", "20", "-q"]) == 0
    assert main(["verify", str(EMPTY), str(out), "-q"]) == 0


def test_from_file_names_after_the_file_and_speaks_of_agents(tmp_path: Path) -> None:
    sc = Scenario.from_file(EMPTY)
    assert sc.name == EMPTY.stem and len(sc.obstacles) == 0
    assert Scenario.from_file(EMPTY, radius=1.0).vehicles[0].radius == 1.0
    # A disc of 2.5 m around agent1's start (48, 47) reaches past x = 50; the message names the
    # agent in the instance's own terms.
    with pytest.raises(ScenarioError) as info:
        Scenario.from_file(EMPTY, radius=2.5)
    assert info.value.field == "agents[1].start"
    assert info.value.reason.startswith("disc leaves workspace [0, 0, 50, 50]")
    plain = ROOT / "examples" / "scenarios" / "paper.yaml"
    assert Scenario.from_file(plain) == Scenario.from_dict(raw(plain))
    with pytest.raises(ScenarioError, match="not a CL-CBS instance, so radius cannot apply"):
        Scenario.from_file(plain, radius=1.0)


def test_every_shared_benchmark_start_fits_with_the_defaults() -> None:
    """The README's measured facts leave room for the default discs (spot check of 3 files)."""
    for path in sorted(FIXTURES.glob("*.yaml")):
        sc = Scenario.from_file(path)
        assert sc.vehicles and sc.workspace == (0.0, 0.0, 50.0, 50.0)


# -- CLI: convert, and the options plan uses ------------------------------------------------------
def test_cli_convert_writes_a_scenario_that_loads(tmp_path: Path) -> None:
    out = tmp_path / "scenario.yaml"
    assert main(["convert", str(OBSTACLE), "-o", str(out), "-q"]) == 0
    sc = Scenario.from_file(out)
    assert sc == Scenario.from_dict(convert_clcbs(raw(OBSTACLE), name=OBSTACLE.stem))
    assert "start: [21.0, 2.0, 0.0]" in out.read_text(encoding="utf-8")  # poses on one line

    out_json = tmp_path / "scenario.json"
    args = ["convert", str(EMPTY), "-o", str(out_json), "-q", "--radius", "1.5"]
    args += ["--min-separation", "3.5", "--obstacle-radius", "1", "--v-max", "3"]
    args += ["--a-t-max", "0.5", "--a-r-max", "0.75", "--turning-radius", "4", "--no-reverse"]
    assert main(args) == 0
    sc = Scenario.from_file(out_json)
    assert sc.vehicles[0].radius == 1.5 and sc.min_separation == 3.5
    assert (sc.limits.v_max, sc.limits.a_t_max, sc.limits.a_r_max) == (3.0, 0.5, 0.75)
    assert sc.limits.curvature_max == 0.25 and sc.limits.allow_reverse is False


def test_cli_convert_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s.yaml"
    assert main(["convert", str(EMPTY), "-o", str(out), "--radius", "2.5"]) == 2
    assert "agents[1].start: disc leaves workspace" in capsys.readouterr().err
    assert not out.exists()  # nothing written for an instance that would not load
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(_set(instance(), ("agents", 1, "start"), [0, 0])))
    assert main(["convert", str(bad), "-o", str(out)]) == 2
    assert "agents[1].start: must be [x, y, yaw]" in capsys.readouterr().err
    plain = ROOT / "examples" / "scenarios" / "paper.yaml"
    assert main(["convert", str(plain), "-o", str(out)]) == 2
    assert "not a CL-CBS instance" in capsys.readouterr().err
    assert main(["convert", str(EMPTY), "-o", str(tmp_path)]) == 2
    assert not out.exists()
    assert main(["convert", str(EMPTY), "-o", str(out), "--v-max", "-1"]) == 2
    assert "--v-max" in capsys.readouterr().err and not out.exists()


def test_clcbs_options_for_plan() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scenario")
    clcbs_options(parser)
    args = parser.parse_args([str(EMPTY)])
    assert clcbs_kwargs(args) == {}  # nothing given: the library's defaults apply
    sc = scenario_from_args(args.scenario, args, {"method": None, "particles": 12})
    assert sc.name == EMPTY.stem and sc.planner.particles == 12
    assert sc.limits.curvature_max == pytest.approx(CLCBS_DEFAULTS["curvature_max"])
    args = parser.parse_args([str(EMPTY), "--radius", "0", "--turning-radius", "2", "--no-reverse"])
    assert clcbs_kwargs(args) == {"radius": 0.0, "curvature_max": 0.5, "allow_reverse": False}
    assert scenario_from_args(args.scenario, args).vehicles[0].radius == 0.0


def test_a_car_boxed_in_at_its_goal_is_planned_and_verified(tmp_path: Path) -> None:
    """CL-CBS map100by100 agents50 ex1's agent27 on a small map, in the disc conversion
    (``--radius 1.8``): its goal faces a point obstacle 0.16 m clear of the 1.8 m disc, with the
    map edge 0.2 m behind (every arc from it blocked within 0.2 m). It used to be the one vehicle
    of that set with no route at all; the route now shuffles into the pocket, and the plan is
    feasible and verified."""
    instance = tmp_path / "pocket.yaml"
    instance.write_text(
        "map: {dimensions: [20, 10], obstacles: [[9.82, 5.25]]}\n"
        "agents:\n  - {name: a, start: [4, 3, 0], goal: [10, 8, 1.5708]}\n"
    )
    out = tmp_path / "r.json"
    disc = ["--radius", "1.8"]
    assert main(["plan", str(instance), "--out", str(out), "--time-limit", "30", "-q", *disc]) == 0
    assert main(["verify", str(instance), str(out), "-q", *disc]) == 0
    doc = json.loads(out.read_text())
    assert doc["feasible"]
    directions = doc["vehicles"][0]["directions"]
    assert sum(a != b for a, b in itertools.pairwise(directions)) >= 4  # the shuffles


# -- the checked instance, and errors in its own words ---------------------------------------------
def test_read_instance_keeps_the_instance_as_written() -> None:
    checked = read_instance(instance())
    assert (checked.width, checked.height) == (30.0, 40.0)
    assert checked.points == [(12.5, 10.0), (-1.0, -1.0)]  # dropping is the converter's business
    assert [a.name for a in checked.agents] == ["a0", "a1", "a2"]
    assert checked.agents[1].start == [5.0, 15.0, 1.57] and checked.agents[2].goal[2] == -1.57
    # An obstacle entry of ``obstacles:`` with nothing after it is an empty map.
    empty = _set(instance(), ("map", "obstacles"), None)
    assert read_instance(empty).points == []


def test_a_duplicate_name_is_reported_before_a_bad_pose() -> None:
    doc = _set(instance(), ("agents", 2, "name"), "a0")
    doc["agents"][2]["start"] = [1, 2]
    with pytest.raises(ScenarioError) as info:
        convert_clcbs(doc)
    assert str(info.value) == "agents[2].name: duplicate name 'a0' (also agents[0])"


def test_errors_of_the_converted_document_speak_of_agents() -> None:
    err = ScenarioError("vehicles[3].start", "0.5 m from vehicles[10].start, closer than ...")
    again = in_instance_terms(err)
    assert str(again) == "agents[3].start: 0.5 m from agents[10].start, closer than ..."
    untouched = ScenarioError("limits.v_max", "myvehicles[2] stays")  # a whole word only
    assert str(in_instance_terms(untouched)) == "limits.v_max: myvehicles[2] stays"
    # The same through the public loader: two cars 1.5 m apart side by side, 2 m wide.
    doc = instance()
    doc["agents"][1]["start"] = [5, 6.5, 0]
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert str(info.value) == "agents[1].start: body overlaps the body of agents[0].start"
    # 2 m apart the bodies touch, which is allowed; CL-CBS's own rule asks for 4.4721 m.
    doc["agents"][1]["start"] = [5, 7, 0]
    assert Scenario.from_dict(doc).min_separation is None
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc, clcbs_rule=True)
    assert str(info.value).startswith("agents[1].start: 2 m from agents[0].start, closer than")


def test_a_converted_instance_plans_and_verifies() -> None:
    """Two agents on parallel lanes 10 m apart, headings through the yaw convention."""
    doc = {
        "agents": [
            {"name": "east", "start": [5, 5, 0], "goal": [25, 5, 0]},
            {"name": "west", "start": [25, 15, 3.14159], "goal": [5, 15, 3.14159]},
        ],
        "map": {"dimensions": [30, 20], "obstacles": None},
    }
    sc = Scenario.from_dict(doc).with_planner(particles=8, iterations=5)
    assert sc.vehicles[1].start[2] == pytest.approx(-3.14159)  # heading = -yaw
    result = fleetplan.plan(sc, seed=0)
    report = fleetplan.verify(sc, result)
    assert result.feasible and report.ok, report
    # 20 m at v_max 2 m/s and a_t_max 1 m/s^2: 2 s up, 8 s cruise, 2 s down.
    assert result.makespan == pytest.approx(12.0, abs=1e-2)


# -- CL-CBS's car, its rule, the disc conversion ----------------------------------------------------
def test_the_rule_is_cl_cbs_agent_collision() -> None:
    """CL-CBS calls two cars in conflict when their rear axles are closer than
    sqrt((2 LF)^2 + W^2) (``agentCollision``): LF = 2 m, W = 2 m."""
    exact = math.hypot(2 * CLCBS_FOOTPRINT["front"], CLCBS_FOOTPRINT["width"])
    assert CLCBS_RULE_SEPARATION == 4.4721 and abs(CLCBS_RULE_SEPARATION - exact) < 1e-4
    sc = Scenario.from_dict(instance(), clcbs_rule=True)
    assert sc.min_separation == 4.4721 and sc.footprint == CAR
    assert sc.separation(0, 2) == 4.4721
    discs = Scenario.from_dict(instance(), clcbs_rule=True, radius=1.0)
    assert discs.min_separation == 4.4721 and discs.separation(0, 1) == 4.4721


def test_radius_is_the_old_disc_conversion() -> None:
    sc = Scenario.from_dict(instance(), radius=1.8)
    assert sc.footprint is None and sc.min_separation == 3.6
    assert all(v.radius == 1.8 and v.radius_given for v in sc.vehicles)
    assert [sc.vehicle_footprint(i) for i in range(3)] == [None] * 3
    assert Scenario.from_dict(instance(), radius=1.8, min_separation=5.0).min_separation == 5.0
    assert Scenario.from_dict(instance(), min_separation=5.0).separation(0, 1) == 5.0


# -- start and goal bodies that touch --------------------------------------------------------------
def test_a_touching_instance_is_adjusted_and_says_so(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="fleetplan.io.clcbs"):
        conversion = clcbs_conversion(raw(TOUCHING), name="touching")
    # Agent a's front edge at x = 7 is 0.5 m from (7.5, 5): shrunk to 0.49 m, rounded down to
    # the micrometre. Agent b (yaw 3.14, facing the edge x = 0): front left corner at
    # x = 2 + 2 cos(3.14) - sin(3.14), past the edge; the edge moves out to leave 1 cm.
    corner = 2 + 2 * math.cos(3.14) - math.sin(3.14)
    assert -1.6e-3 < corner < -1.5e-3
    edge, shrunk = conversion.adjustments
    assert edge == Adjustment(
        "workspace[0]",
        0.0,
        math.floor((corner - CLEARANCE_MARGIN_M) * 1e6) / 1e6,
        f"agents[1].start body reaches x = {corner:.6g} m",
    )
    assert shrunk.field == "obstacles[0].radius" and (shrunk.old, shrunk.reason) == (
        0.8,
        "agents[0].start body 0.5 m from map.obstacles[0]",
    )
    assert 0.49 - 1e-6 <= shrunk.new <= 0.49
    doc = conversion.document
    assert doc["workspace"] == [edge.new, 0.0, 20.0, 12.0]
    assert [o["circle"]["radius"] for o in doc["obstacles"]] == [shrunk.new, 0.8]
    assert "adjusted to fit the start and goal bodies" in doc["description"]
    (record,) = caplog.records
    assert record.getMessage().startswith("touching: adjusted to fit the start and goal bodies: ")
    assert "obstacles[0].radius 0.8 -> 0.49 m" in record.getMessage()
    assert shrunk.to_dict() == {
        "field": "obstacles[0].radius",
        "old": 0.8,
        "new": shrunk.new,
        "reason": shrunk.reason,
    }
    sc = Scenario.from_file(TOUCHING)
    assert sc.adjustments == conversion.adjustments
    # Every start and goal body keeps at least 1 cm from what was moved (up to the rounding).
    poses = np.array([[*v.start] for v in sc.vehicles] + [[*v.goal] for v in sc.vehicles])
    gaps = body_gaps(poses, np.array([sc.obstacles[0].center]))
    assert gaps.min() - sc.obstacles[0].radius >= CLEARANCE_MARGIN_M - 1e-9
    assert body_extents(poses)[:, 0].min() - sc.workspace[0] >= CLEARANCE_MARGIN_M - 1e-9


def test_shrinking_stops_at_a_tenth_of_a_metre() -> None:
    def with_point(x: float) -> dict[str, Any]:
        doc = instance()  # agent a0's car at (5, 5) heading 0: front edge at x = 7
        doc["map"]["obstacles"] = [[x, 5.0]]
        return doc

    conversion = clcbs_conversion(with_point(7.105))
    (floor,) = conversion.adjustments
    assert floor.new == 0.1  # 0.105 - 0.01 would be below the floor
    Scenario.from_dict(with_point(7.105))  # 5 mm clear: valid
    # 5 cm clear: even 0.1 m would overlap, so the obstacle is kept and the instance refused.
    assert clcbs_conversion(with_point(7.05)).adjustments == ()
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(with_point(7.05))
    assert str(info.value) == "agents[0].start: body overlaps obstacles[0]"
    # Discs: the clearance is from the disc's edge.
    (disc,) = clcbs_conversion(with_point(6.3), radius=1.0).adjustments
    assert disc.new == pytest.approx(0.29, abs=1e-6) and disc.new <= 0.29


@pytest.mark.parametrize(
    ("x", "edge"),
    [
        (1.0, -0.01),  # the rear edge exactly on the map edge: moved out by 1 cm
        (1.005, -0.005),  # 5 mm inside: moved to leave 1 cm
        (1.02, 0.0),  # 2 cm inside: left alone
        (0.995, -0.015),  # 5 mm outside: moved (CL-CBS's rounded yaws leave up to 1.6 mm)
        (0.98, None),  # 2 cm outside: left alone, and refused
    ],
)
def test_map_edges_a_body_comes_within_a_centimetre_of(x: float, edge: float | None) -> None:
    doc = instance()
    doc["agents"][0]["start"] = [x, 5, 0]  # the car reaches 1 m behind: x - 1
    converted = convert_clcbs(doc)
    if edge is None:
        assert converted["workspace"][0] == 0.0
        with pytest.raises(ScenarioError) as info:
            Scenario.from_dict(doc)
        assert str(info.value) == "agents[0].start: body leaves workspace [0, 0, 30, 40]"
        return
    assert converted["workspace"][0] == pytest.approx(edge, abs=1.1e-6)
    assert converted["workspace"][0] <= edge + 1e-9
    assert Scenario.from_dict(doc).workspace[1:] == (0.0, 30.0, 40.0)


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(-4, 4)),
    st.tuples(st.floats(-20, 20), st.floats(-20, 20)),
)
def test_body_geometry_agrees_with_shapely(pose: tuple, point: tuple) -> None:
    poses = np.array([pose])
    body = shapely.Polygon(CAR.corners_at(pose))
    assert np.allclose(car_corners(poses)[0], CAR.corners_at(pose))
    assert body_gaps(poses, np.array([point]))[0, 0] == pytest.approx(
        body.distance(shapely.Point(point)), abs=1e-9
    )
    assert np.allclose(body_extents(poses)[0], body.bounds)
    disc = shapely.Point(pose[:2]).buffer(1.5, quad_segs=256)
    assert body_gaps(poses, np.array([point]), 1.5)[0, 0] == pytest.approx(
        disc.distance(shapely.Point(point)), abs=1e-4
    )
