"""Tests of fleetplan.model.scenario: the example files, the model API, and every class of bad input."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from fleetplan.io.documents import load_document
from fleetplan.model.scenario import (
    Circle,
    Limits,
    LimitsOverride,
    PlannerConfig,
    Polygon,
    Scenario,
    ScenarioError,
    Vehicle,
)

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "scenarios").glob("*.yaml"))
TEMPLATE = ROOT / "src" / "fleetplan" / "templates" / "scenario.yaml"
HALF_PI, PI = math.pi / 2, math.pi


def valid_doc() -> dict[str, Any]:
    """A document using every part of the schema, valid as written."""
    return {
        "name": "unit",
        "description": "every field used once",
        "workspace": [0, 0, 10, 10],
        "limits": {
            "v_max": 2.0,
            "a_t_max": 1.0,
            "a_r_max": 1.5,
            "friction_ellipse": True,
            "yaw_rate_max": 1.0,
            "curvature_max": 2.0,
            "allow_reverse": False,
        },
        "min_separation": 0.5,
        "vehicles": [
            {"id": "a", "start": [1, 1, 0], "goal": [9, 9, HALF_PI], "radius": 0.2},
            {
                "id": "b",
                "start": [9, 1, PI],
                "goal": [1, 9, PI],
                "radius": 0.3,
                "limits": {"v_max": 1.0, "yaw_rate_max": None, "allow_reverse": True},
            },
        ],
        "obstacles": [
            {"circle": {"center": [5, 5], "radius": 1}},
            {"polygon": [[2, 4], [3, 4], [3, 6], [2, 6]]},
        ],
        "planner": {"seed": 3, "particles": 10, "iterations": 5, "method": "joint"},
    }


def error_of(doc: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    return info.value


def assert_one_line(err: ScenarioError, field: str) -> None:
    text = str(err)
    assert "\n" not in text
    assert err.field == field, text
    assert text == f"{field}: {err.reason}"


# --------------------------------------------------------------------------------------------
# Example files and the template
# --------------------------------------------------------------------------------------------


def test_examples_present() -> None:
    names = {p.name for p in EXAMPLES}
    assert {"paper.yaml", "crossing-four.yaml", "ellipse-yard.yaml"} <= names


def test_paper_example_is_section_iv() -> None:
    sc = Scenario.from_file(ROOT / "examples" / "scenarios" / "paper.yaml")
    assert sc.name == "paper-three-vehicles"
    assert sc.limits == Limits(v_max=2, a_t_max=2, a_r_max=2)
    assert sc.limits.friction_ellipse is False
    assert sc.min_separation == 0.38
    assert sc.ids == ("v1", "v2", "v3")
    assert [v.radius for v in sc.vehicles] == [0.0, 0.0, 0.0]
    # Exact floats: the file writes pi/2 and pi to full precision.
    assert [v.start for v in sc.vehicles] == [
        (0.5, 0.0, 0.0),
        (1.2, 1.5, HALF_PI),
        (1.5, 2.0, HALF_PI),
    ]
    assert [v.goal for v in sc.vehicles] == [(2.0, 2.0, 0.0), (2.0, 0.5, PI), (0.7, 1.5, PI)]
    assert sc.obstacles == () and sc.workspace is None
    assert (sc.planner.seed, sc.planner.particles, sc.planner.iterations) == (0, 30, 50)
    assert all(v.limits is None for v in sc.vehicles)
    np.testing.assert_array_equal(sc.separation_matrix(), 0.38 * (1 - np.eye(3)))


def test_crossing_four_lines_meet_in_the_middle() -> None:
    sc = Scenario.from_file(ROOT / "examples" / "scenarios" / "crossing-four.yaml")
    assert len(sc.vehicles) == 4
    assert sc.workspace == (0.0, 0.0, 6.0, 6.0)
    assert sc.min_separation == 0.5
    assert all(v.radius == 0.2 for v in sc.vehicles)
    for v in sc.vehicles:
        start, goal = np.array(v.start[:2]), np.array(v.goal[:2])
        # The straight line passes through the centre: its midpoint is (3, 3)...
        np.testing.assert_allclose((start + goal) / 2, [3.0, 3.0], atol=1e-12)
        # ...and the start heading points along it.
        direction = (goal - start) / np.linalg.norm(goal - start)
        np.testing.assert_allclose(
            [math.cos(v.start[2]), math.sin(v.start[2])], direction, atol=1e-12
        )
    # Four distinct directions: the lines cross rather than overlap.
    headings = {round(v.start[2] % PI, 9) for v in sc.vehicles}
    assert len(headings) == 4


def test_ellipse_yard_limits_and_overrides() -> None:
    sc = Scenario.from_file(ROOT / "examples" / "scenarios" / "ellipse-yard.yaml")
    assert len(sc.vehicles) == 3
    assert sc.limits.friction_ellipse is True
    assert sc.limits.yaw_rate_max == 1.5 and sc.limits.curvature_max == 2.0
    assert all(v.radius == 0.25 for v in sc.vehicles)
    assert sc.min_separation is None
    assert sc.separation(0, 1) == 0.5
    merged = [sc.vehicle_limits(i) for i in range(3)]
    assert merged[0] == sc.limits
    assert (merged[1].v_max, merged[1].a_t_max, merged[1].a_r_max) == (2.5, 0.8, 1.2)
    assert merged[1].friction_ellipse and merged[1].yaw_rate_max == 1.5
    assert merged[2].allow_reverse is True and merged[2].curvature_max == 1.0
    assert merged[2].v_max == sc.limits.v_max
    assert any(isinstance(o, Polygon) for o in sc.obstacles)
    assert any(isinstance(o, Circle) for o in sc.obstacles)
    assert sc.planner.timing == "on"


def test_template_loads_and_mentions_every_field() -> None:
    sc = Scenario.from_file(TEMPLATE)
    assert len(sc.vehicles) == 2
    text = TEMPLATE.read_text()
    keys = set(Scenario.model_fields) | set(Limits.model_fields) | set(PlannerConfig.model_fields)
    keys |= set(Vehicle.model_fields)
    for key in keys:
        assert f"{key}:" in text, key
    # The template shows the defaults it claims to show.
    assert sc.planner == PlannerConfig()
    # Fully commented: more comment lines than there are keys.
    assert sum(1 for line in text.splitlines() if "#" in line) > len(keys)


@pytest.mark.parametrize("path", [*EXAMPLES, TEMPLATE], ids=lambda p: p.name)
def test_round_trip(path: Path) -> None:
    sc = Scenario.from_file(path)
    assert Scenario.from_dict(sc.to_dict()) == sc
    # The dict is plain data: it survives JSON and YAML text unchanged.
    assert Scenario.from_text(json.dumps(sc.to_dict())) == sc
    assert Scenario.from_text(yaml.safe_dump(sc.to_dict())) == sc


def test_round_trip_keeps_override_semantics() -> None:
    sc = Scenario.from_dict(valid_doc())
    back = Scenario.from_dict(sc.to_dict())
    assert back == sc
    assert back.to_dict()["vehicles"][1]["limits"] == {
        "v_max": 1.0,
        "yaw_rate_max": None,
        "allow_reverse": True,
    }
    assert back.to_dict()["obstacles"] == [
        {"circle": {"center": [5.0, 5.0], "radius": 1.0}},
        {"polygon": [[2.0, 4.0], [3.0, 4.0], [3.0, 6.0], [2.0, 6.0]]},
    ]


# --------------------------------------------------------------------------------------------
# Queries
# --------------------------------------------------------------------------------------------


def test_vehicle_limits_merging() -> None:
    sc = Scenario.from_dict(valid_doc())
    assert sc.vehicle_limits(0) == sc.limits
    merged = sc.vehicle_limits(1)
    assert merged.v_max == 1.0 and merged.allow_reverse is True
    assert merged.yaw_rate_max is None  # explicit null removes the default bound
    # Everything not named is inherited.
    assert (merged.a_t_max, merged.a_r_max, merged.curvature_max) == (1.0, 1.5, 2.0)
    assert merged.friction_ellipse is True
    assert isinstance(merged, Limits)


def test_override_null_on_required_limit_is_an_error() -> None:
    doc = valid_doc()
    doc["vehicles"][1]["limits"] = {"v_max": None}
    err = error_of(doc)
    assert_one_line(err, "vehicles[1].limits.v_max")
    assert LimitsOverride().applied_to(Limits(v_max=1, a_t_max=1, a_r_max=1)).v_max == 1.0


def test_separation_defaults_to_sum_of_radii() -> None:
    doc = valid_doc()
    doc["min_separation"] = None
    doc["vehicles"].append({"id": "c", "start": [5, 8, 0], "goal": [5, 2, 0], "radius": 0.5})
    sc = Scenario.from_dict(doc)
    radii = np.array([0.2, 0.3, 0.5])
    expected = radii[:, None] + radii[None, :]
    np.fill_diagonal(expected, 0.0)
    np.testing.assert_allclose(sc.separation_matrix(), expected)
    assert sc.separation(0, 2) == pytest.approx(0.7)
    assert sc.separation(2, 1) == pytest.approx(0.8)
    assert sc.separation(1, 1) == 0.0
    assert sc.separation_matrix().shape == (3, 3)


def test_min_separation_applies_to_every_pair() -> None:
    sc = Scenario.from_dict(valid_doc())
    assert sc.separation(0, 1) == sc.separation(1, 0) == 0.5
    np.testing.assert_array_equal(sc.separation_matrix(), [[0, 0.5], [0.5, 0]])


def test_defaults() -> None:
    sc = Scenario.from_dict(
        {
            "name": "n",
            "limits": {"v_max": 1, "a_t_max": 1, "a_r_max": 1},
            "vehicles": [{"id": "v", "start": [0, 0, 0], "goal": [1, 0, 0]}],
        }
    )
    assert sc.description == "" and sc.workspace is None and sc.min_separation is None
    assert sc.obstacles == () and sc.planner == PlannerConfig()
    assert sc.vehicles[0].radius == 0.0 and sc.vehicles[0].limits is None
    assert sc.limits.yaw_rate_max is None and sc.limits.allow_reverse is False
    p = sc.planner
    assert (p.seed, p.particles, p.iterations, p.method, p.cost) == (0, 30, 50, "auto", "makespan")
    assert (p.c0, p.c1, p.c2, p.velocity_clamp, p.timing) == (1.0, 2.0, 2.0, 0.2, "auto")
    assert (p.nodes_per_piece, p.dt_check, p.time_limit) == (48, 0.02, None)
    assert (p.k_t, p.k_nd_restricted, p.k_nd_safe) == (1.0, 1000.0, 10.0)


def test_with_planner() -> None:
    sc = Scenario.from_dict(valid_doc())
    other = sc.with_planner(seed=9, method="prioritized")
    assert (other.planner.seed, other.planner.method) == (9, "prioritized")
    assert other.planner.particles == sc.planner.particles
    assert sc.planner.seed == 3  # the original is untouched
    assert other.vehicles == sc.vehicles
    with pytest.raises(ScenarioError) as info:
        sc.with_planner(particles=1)
    assert str(info.value) == "planner.particles: must be >= 2"
    with pytest.raises(ScenarioError) as info:
        sc.with_planner(swarm=3)
    assert str(info.value) == "planner.swarm: unknown key"


def test_models_are_frozen() -> None:
    sc = Scenario.from_dict(valid_doc())
    with pytest.raises(ValidationError):
        sc.name = "other"  # type: ignore[misc]
    assert hash(sc.limits) == hash(Limits(**sc.limits.model_dump()))


def test_shapes() -> None:
    disc = Circle(center=(1, 2), radius=0.5).shapely()
    assert disc.area == pytest.approx(math.pi * 0.25, rel=1e-3)
    assert disc.centroid.x == pytest.approx(1) and disc.centroid.y == pytest.approx(2)
    cw = Polygon(vertices=((0, 0), (0, 1), (1, 1), (1, 0)))
    ccw = Polygon(vertices=((0, 0), (1, 0), (1, 1), (0, 1)))
    assert cw.shapely().area == ccw.shapely().area == 1.0


# --------------------------------------------------------------------------------------------
# Bad input: every class gives one ScenarioError naming the field
# --------------------------------------------------------------------------------------------


def _set(path: tuple[Any, ...], value: Any) -> Callable[[dict[str, Any]], None]:
    def apply(doc: dict[str, Any]) -> None:
        target: Any = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return apply


def _drop(path: tuple[Any, ...]) -> Callable[[dict[str, Any]], None]:
    def apply(doc: dict[str, Any]) -> None:
        target: Any = doc
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]

    return apply


BAD_INPUTS = [
    # (change, field, reason)
    (_set(("vehicles", 1, "limits", "v_max"), -1), "vehicles[1].limits.v_max", "must be > 0"),
    (_set(("limits", "v_max"), 0), "limits.v_max", "must be > 0"),
    (_set(("limits", "a_t_max"), float("nan")), "limits.a_t_max", "must be a finite number"),
    (_set(("limits", "a_r_max"), float("inf")), "limits.a_r_max", "must be a finite number"),
    (_set(("limits", "v_max"), "2"), "limits.v_max", "must be a number"),
    (_set(("limits", "v_max"), True), "limits.v_max", "must be a number"),
    (_set(("limits", "friction_ellipse"), 1), "limits.friction_ellipse", "must be true or false"),
    (_set(("limits", "yaw_rate_max"), 0), "limits.yaw_rate_max", "must be > 0"),
    (_set(("limits", "curvature_max"), -2), "limits.curvature_max", "must be > 0"),
    (_drop(("limits", "v_max")), "limits.v_max", "required"),
    (_set(("limits", "top_speed"), 3), "limits.top_speed", "unknown key"),
    (_set(("limits",), None), "limits", "must be a mapping"),
    (_drop(("name",)), "name", "required"),
    (_set(("name",), ""), "name", "must not be empty"),
    (_set(("name",), 5), "name", "must be a string"),
    (_set(("colour",), "red"), "colour", "unknown key"),
    (_set(("min_separation",), -0.1), "min_separation", "must be >= 0"),
    (
        _set(("vehicles", 0, "start"), [1, 1]),
        "vehicles[0].start",
        "must be a list of 3 numbers [x, y, heading]",
    ),
    (
        _set(("vehicles", 0, "goal"), "north"),
        "vehicles[0].goal",
        "must be a list of 3 numbers [x, y, heading]",
    ),
    (
        _set(("vehicles", 0, "start", 2), float("nan")),
        "vehicles[0].start[2]",
        "must be a finite number",
    ),
    (_set(("vehicles", 0, "radius"), -1), "vehicles[0].radius", "must be >= 0"),
    (_set(("vehicles", 0, "id"), ""), "vehicles[0].id", "must not be empty"),
    (_set(("vehicles", 0, "speed"), 1), "vehicles[0].speed", "unknown key"),
    (
        _set(("vehicles", 1, "limits", "v_maximum"), 1),
        "vehicles[1].limits.v_maximum",
        "unknown key",
    ),
    (_set(("vehicles",), []), "vehicles", "must list at least one vehicle"),
    (_set(("vehicles",), {"a": 1}), "vehicles", "must be a list"),
    (_set(("vehicles", 1), "b"), "vehicles[1]", "must be a mapping"),
    (_set(("obstacles", 0, "circle", "radius"), 0), "obstacles[0].circle.radius", "must be > 0"),
    (
        _set(("obstacles", 0, "circle", "center"), [1, 2, 3]),
        "obstacles[0].circle.center",
        "must be a list of 2 numbers [x, y]",
    ),
    (
        _set(("obstacles", 1, "polygon"), [[0, 0], [1, 1]]),
        "obstacles[1].polygon",
        "must be a list of at least 3 vertices [x, y]",
    ),
    (
        _set(("obstacles", 1, "polygon", 2), [3, "6"]),
        "obstacles[1].polygon[2][1]",
        "must be a number",
    ),
    (_set(("obstacles", 0), {"square": {}}), "obstacles[0]", "must be {circle:"),
    (
        _set(("obstacles", 0), {"circle": {"center": [5, 5], "radius": 1}, "polygon": []}),
        "obstacles[0]",
        "must be {circle:",
    ),
    (_set(("workspace",), [0, 0, 10]), "workspace", "must be a list of 4 numbers"),
    (
        _set(("workspace",), [10, 0, 0, 10]),
        "workspace",
        "must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax",
    ),
    (
        _set(("workspace",), [0, 5, 10, 5]),
        "workspace",
        "must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax",
    ),
    (
        _set(("planner", "method"), "greedy"),
        "planner.method",
        "must be one of: auto, joint, prioritized",
    ),
    (_set(("planner", "cost"), "time"), "planner.cost", "must be one of: makespan, paper"),
    (_set(("planner", "timing"), True), "planner.timing", "must be one of: auto, off, on"),
    (_set(("planner", "particles"), 30.0), "planner.particles", "must be an integer"),
    (_set(("planner", "particles"), 1), "planner.particles", "must be >= 2"),
    (_set(("planner", "iterations"), 0), "planner.iterations", "must be >= 1"),
    (_set(("planner", "seed"), -1), "planner.seed", "must be >= 0"),
    (_set(("planner", "seed"), True), "planner.seed", "must be an integer"),
    (_set(("planner", "velocity_clamp"), 1.5), "planner.velocity_clamp", "must be <= 1"),
    (_set(("planner", "velocity_clamp"), 0), "planner.velocity_clamp", "must be > 0"),
    (_set(("planner", "nodes_per_piece"), 4), "planner.nodes_per_piece", "must be >= 8"),
    (_set(("planner", "dt_check"), 0), "planner.dt_check", "must be > 0"),
    (_set(("planner", "time_limit"), -5), "planner.time_limit", "must be > 0"),
    (_set(("planner", "k_nd_safe"), -1), "planner.k_nd_safe", "must be >= 0"),
    (_set(("planner", "c0"), -1), "planner.c0", "must be >= 0"),
]


@pytest.mark.parametrize(("change", "field", "reason"), BAD_INPUTS, ids=[b[1] for b in BAD_INPUTS])
def test_bad_input_names_the_field(change: Callable[..., None], field: str, reason: str) -> None:
    doc = valid_doc()
    change(doc)
    err = error_of(doc)
    assert_one_line(err, field)
    assert err.reason.startswith(reason), err.reason
    assert isinstance(err, ValueError)


def test_odd_keys_are_quoted_in_the_path() -> None:
    for key, shown in [(" ", '" "'), ("a.b", '"a.b"'), ("x" * 100, '"' + "x" * 37 + '..."')]:
        doc = valid_doc()
        doc["vehicles"][0][key] = 1
        assert str(error_of(doc)) == f"vehicles[0][{shown}]: unknown key"
    doc = valid_doc()
    doc["limits"][7] = 1
    assert_one_line(error_of(doc), "limits[7]")


def test_polygon_must_be_simple_with_area() -> None:
    doc = valid_doc()
    doc["obstacles"][1]["polygon"] = [[2, 4], [3, 6], [3, 4], [2, 6]]  # bow tie
    err = error_of(doc)
    assert_one_line(err, "obstacles[1].polygon")
    assert err.reason.startswith("must be a simple polygon")
    doc["obstacles"][1]["polygon"] = [[2, 4], [3, 4], [4, 4]]  # collinear
    assert_one_line(error_of(doc), "obstacles[1].polygon")


def test_several_problems_are_counted() -> None:
    doc = valid_doc()
    doc["limits"]["v_max"] = -1
    doc["limits"]["a_t_max"] = "fast"
    doc["planner"]["seed"] = -1
    err = error_of(doc)
    assert str(err) == "limits.v_max: must be > 0 (and 2 more problems)"


def test_duplicate_id() -> None:
    doc = valid_doc()
    doc["vehicles"] += [
        {"id": "c", "start": [5, 8, 0], "goal": [5, 2, 0]},
        {"id": "a", "start": [8, 5, 0], "goal": [2, 2, 0]},
    ]
    assert str(error_of(doc)) == "vehicles[3].id: duplicate id 'a' (also vehicles[0])"


def test_starts_too_close() -> None:
    doc = valid_doc()
    doc["min_separation"] = 0.38
    doc["vehicles"][1]["start"] = [1.12, 1.0, 0.0]
    doc["vehicles"][1]["radius"] = 0.1
    err = error_of(doc)
    assert str(err) == (
        "vehicles[1].start: 0.12 m from vehicles[0].start, closer than min_separation 0.38 m"
    )


def test_goals_too_close_by_sum_of_radii() -> None:
    doc = valid_doc()
    doc["min_separation"] = None
    doc["vehicles"][1]["goal"] = [9, 9.4, 0]  # radii 0.2 + 0.3 = 0.5 > 0.4
    err = error_of(doc)
    assert_one_line(err, "vehicles[1].goal")
    assert "0.4 m from vehicles[0].goal" in err.reason and "0.5 m" in err.reason


def test_separation_exactly_at_the_limit_is_allowed() -> None:
    doc = valid_doc()
    doc["vehicles"][1]["start"] = [1.5, 1.0, 0.0]  # exactly min_separation 0.5
    Scenario.from_dict(doc)
    doc["vehicles"][1]["start"] = [1.4999, 1.0, 0.0]
    assert_one_line(error_of(doc), "vehicles[1].start")


def test_disc_overlapping_a_circle() -> None:
    doc = valid_doc()
    # Centre distance 1.25 vs 1 + 0.3: overlap. Radius 0.2 (vehicle a) would just clear it.
    doc["vehicles"][1]["goal"] = [6.25, 5.0, 0.0]
    assert str(error_of(doc)) == "vehicles[1].goal: disc of radius 0.3 m overlaps obstacles[0]"
    doc["vehicles"][1]["goal"] = [6.31, 5.0, 0.0]
    Scenario.from_dict(doc)


def test_disc_overlapping_a_polygon() -> None:
    doc = valid_doc()
    doc["vehicles"][0]["start"] = [1.85, 5.0, 0.0]  # 0.15 m left of the square, radius 0.2
    assert str(error_of(doc)) == "vehicles[0].start: disc of radius 0.2 m overlaps obstacles[1]"
    doc["vehicles"][0]["start"] = [1.75, 5.0, 0.0]  # 0.25 m: clear
    Scenario.from_dict(doc)
    doc["vehicles"][0]["radius"] = 0.0
    doc["vehicles"][0]["start"] = [2.5, 5.0, 0.0]  # a point inside
    assert_one_line(error_of(doc), "vehicles[0].start")


def test_disc_leaving_the_workspace() -> None:
    doc = valid_doc()
    doc["vehicles"][1]["start"] = [9.8, 1.0, 0.0]  # 9.8 + 0.3 > 10
    assert str(error_of(doc)) == "vehicles[1].start: disc leaves workspace [0, 0, 10, 10]"
    doc["vehicles"][1]["start"] = [9.7, 1.0, 0.0]  # touching the edge is inside
    Scenario.from_dict(doc)


def test_vehicle_count_bounds() -> None:
    doc = valid_doc()
    del doc["workspace"]
    vehicle = {"id": "x", "start": [0, 0, 0], "goal": [0, 1, 0]}
    doc["vehicles"] = [vehicle] * 2500
    assert str(error_of(doc)) == "vehicles: at most 1000 vehicles (got 2500)"
    # 1000 vehicles on a grid, 1 m apart: accepted, and checked in vectorised time.
    doc["obstacles"] = []
    doc["vehicles"] = [
        {"id": f"v{k}", "start": [k % 40, k // 40, 0], "goal": [k % 40, k // 40 + 100, 0]}
        for k in range(1000)
    ]
    sc = Scenario.from_dict(doc)
    assert len(sc.ids) == 1000 and sc.separation_matrix().shape == (1000, 1000)


def test_top_level_not_a_mapping() -> None:
    for value in ([1, 2], "text", None, 3):
        err = error_of(value)
        assert "top level must be a mapping" in str(err) and "\n" not in str(err)


def test_direct_construction_raises_scenario_error() -> None:
    with pytest.raises(ScenarioError) as info:
        Limits(v_max=0, a_t_max=2, a_r_max=2)
    assert str(info.value) == "v_max: must be > 0"
    with pytest.raises(ScenarioError, match=r"^radius: must be > 0$"):
        Circle(center=(0, 0), radius=0)
    with pytest.raises(ScenarioError, match=r"^vertices: must be a simple polygon"):
        Polygon(vertices=((0, 0), (1, 1), (1, 0), (0, 1)))
    with pytest.raises(ScenarioError, match=r"^velocity_clamp: must be <= 1$"):
        PlannerConfig(velocity_clamp=2.0)
    with pytest.raises(ScenarioError, match=r"^limits\.v_max: must be > 0$"):
        Vehicle(id="v", start=(0, 0, 0), goal=(1, 1, 0), limits={"v_max": -1})


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


def test_from_file_json_and_yaml(tmp_path: Path) -> None:
    sc = Scenario.from_dict(valid_doc())
    (tmp_path / "s.json").write_text(json.dumps(sc.to_dict(), indent=2))
    assert Scenario.from_file(tmp_path / "s.json") == sc
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc.to_dict()))
    assert Scenario.from_file(str(tmp_path / "s.yaml")) == sc
    assert load_document(tmp_path / "s.yaml") == sc.to_dict()


def test_exponent_floats_are_numbers() -> None:
    # JSON writers emit 1e-3 without a dot; YAML 1.1 would read it as a string.
    text = json.dumps(valid_doc()).replace('"a_t_max": 1.0', '"a_t_max": 1e0')
    text = text.replace('"radius": 0.2', '"radius": 2E-1')
    sc = Scenario.from_text(text)
    assert sc.limits.a_t_max == 1.0 and sc.vehicles[0].radius == 0.2


def test_file_problems_are_scenario_errors_naming_the_file(tmp_path: Path) -> None:
    """The reader's errors (tested in tests/io/test_documents.py) reach from_file unchanged."""
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ScenarioError) as info:
        Scenario.from_file(missing)
    assert (info.value.field, info.value.reason) == (str(missing), "no such file")
    with pytest.raises(ScenarioError, match=r"^<text>: empty document$"):
        Scenario.from_text("")
    with pytest.raises(ScenarioError, match=r"^<text>: must be a str"):
        Scenario.from_text(b"name: x")  # type: ignore[arg-type]


def test_a_document_listing_vehicles_is_a_scenario_whatever_else_it_holds() -> None:
    # agents and map make a CL-CBS instance only without vehicles; here agents is an unknown key
    # and map is the scenario's own (a ROS map file, see tests/model/test_scenario_map.py).
    err = error_of(valid_doc() | {"agents": []})
    assert err.field == "agents" and err.reason.startswith("unknown key")
    err = error_of(valid_doc() | {"agents": [], "map": {}})
    assert err.field == "map.file" and err.reason == "required (and 1 more problem)"


def test_validation_error_from_file_names_the_field(tmp_path: Path) -> None:
    doc = valid_doc()
    doc["vehicles"][1]["limits"]["v_max"] = -1
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ScenarioError) as info:
        Scenario.from_file(path)
    assert str(info.value) == "vehicles[1].limits.v_max: must be > 0"


# --------------------------------------------------------------------------------------------
# Properties: no input makes the loader raise anything but ScenarioError
# --------------------------------------------------------------------------------------------


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key/index path into a document, the root excluded."""
    out: list[tuple[Any, ...]] = []
    children = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else ()
    )
    for key, child in children:
        out.append(prefix + (key,))
        out.extend(_paths(child, prefix + (key,)))
    return out


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        doc = doc[key]
    return doc


DOC_PATHS = _paths(valid_doc())
DICT_PATHS = [()] + [p for p in DOC_PATHS if isinstance(_get(valid_doc(), p), dict)]
REPLACEMENTS = [
    float("nan"),
    float("inf"),
    -float("inf"),
    -1,
    0,
    0.0,
    1e308,
    "x",
    "",
    [],
    [1, 2],
    None,
    {},
    {"k": 1},
    True,
    10**400,
]

mutation = st.one_of(
    st.tuples(st.just("drop"), st.sampled_from(DOC_PATHS)),
    st.tuples(st.just("add"), st.sampled_from(DICT_PATHS), st.text(max_size=5)),
    st.tuples(st.just("set"), st.sampled_from(DOC_PATHS), st.sampled_from(REPLACEMENTS)),
)


def _mutate(doc: dict[str, Any], change: tuple[Any, ...]) -> None:
    kind, path = change[0], change[1]
    try:
        if kind == "add":
            _get(doc, path)[change[2] or "extra"] = 1
            return
        parent = _get(doc, path[:-1])
        if kind == "drop":
            del parent[path[-1]]
        else:
            parent[path[-1]] = copy.deepcopy(change[2])
    except (KeyError, IndexError, TypeError):
        pass  # an earlier mutation removed or replaced this path


@settings(max_examples=250, deadline=None)
@given(st.lists(mutation, min_size=1, max_size=3))
def test_mutations_load_or_raise_scenario_error(changes: list[tuple[Any, ...]]) -> None:
    doc = valid_doc()
    for change in changes:
        _mutate(doc, change)
    try:
        sc = Scenario.from_dict(doc)
    except ScenarioError as err:
        text = str(err)
        assert "\n" not in text and ": " in text
        assert "internal error" not in text, text
    else:
        assert Scenario.from_dict(sc.to_dict()) == sc


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=400) | st.text(max_size=200).map(str.encode))
def test_random_bytes_raise_scenario_error(
    tmp_path_factory: pytest.TempPathFactory, data: bytes
) -> None:
    path = tmp_path_factory.mktemp("bytes", numbered=True) / "random.yaml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_file(path)
    assert "\n" not in str(info.value)
    assert "internal error" not in str(info.value)


@settings(max_examples=100, deadline=None)
@given(st.text(alphabet="[]{}:,- \n\t#&*!|>'\"%@`abc019.", max_size=80))
def test_yaml_punctuation_raises_scenario_error(text: str) -> None:
    try:
        Scenario.from_text("name: x\n" + text)
    except ScenarioError as err:
        assert "\n" not in str(err) and "internal error" not in str(err)
