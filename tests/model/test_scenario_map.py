"""A scenario's ``map:``: the map's cells join the obstacles, its extent becomes the workspace,
starts and goals in blocked cells are refused in map terms, and a plan on a map verifies."""

from __future__ import annotations

import copy
import runpy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import yaml

import fleetplan
from fleetplan.model.scenario import Polygon, Scenario, ScenarioError

ROOT = Path(__file__).resolve().parents[2]
WAREHOUSE = ROOT / "examples" / "ros-map" / "warehouse-fleet.yaml"

RESOLUTION = 0.1
MAP_YAML = """\
image: site.pgm
resolution: 0.1
origin: [-1.0, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""


def site_image() -> np.ndarray:
    """60 x 40 cells (6 m x 4 m from (-1, -0.5)): a one-cell wall round the edge, a 0.8 m block
    in the middle (cells x 26..33, y 16..23) and an unknown patch (205) at the top right."""
    image = np.full((40, 60), 254, dtype=np.uint8)
    image[0, :] = image[-1, :] = image[:, 0] = image[:, -1] = 0
    image[40 - 24 : 40 - 16, 26:34] = 0  # image rows count from the top
    image[1:6, 50:59] = 205
    return image


@pytest.fixture
def site(tmp_path: Path) -> Path:
    folder = tmp_path / "maps"
    folder.mkdir()
    header = b"P5\n60 40\n255\n"
    (folder / "site.pgm").write_bytes(header + site_image().tobytes())
    (folder / "site.yaml").write_text(MAP_YAML)
    return folder / "site.yaml"


def scenario_doc(map_entry: Any = "maps/site.yaml", **extra: Any) -> dict[str, Any]:
    return {
        "name": "on-a-map",
        "map": map_entry,
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "min_separation": 0.5,
        "vehicles": [
            {"id": "a", "start": [0.0, 0.5, 0.0], "goal": [4.0, 0.5, 0.0], "radius": 0.1},
            {"id": "b", "start": [0.0, 2.5, 0.0], "goal": [4.0, 2.5, 0.0], "radius": 0.1},
        ],
        "planner": {"seed": 0, "particles": 4, "iterations": 3},
        **extra,
    }


def write_scenario(folder: Path, doc: dict[str, Any]) -> Path:
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_map_obstacles_join_and_extent_is_the_workspace(site: Path) -> None:
    own = {"circle": {"center": [0.0, 1.5], "radius": 0.2}}
    sc = Scenario.from_file(write_scenario(site.parents[1], scenario_doc(obstacles=[own])))
    assert sc.workspace == pytest.approx((-1.0, -0.5, 5.0, 3.5))
    assert sc.site_map is not None and sc.site_map.path == site
    assert sc.own_obstacles == sc.obstacles[:1]
    map_polygons = sc.obstacles[1:]
    assert map_polygons == sc.site_map.polygons and all(
        isinstance(p, Polygon) for p in map_polygons
    )
    union = shapely.union_all([p.shapely() for p in map_polygons])
    # The middle block (x 1.6..2.4, y 1.1..1.9), the wall and the unknown patch are covered...
    for x, y in [(2.0, 1.5), (1.61, 1.11), (2.39, 1.89), (-0.95, 1.0), (4.5, 3.2)]:
        assert union.contains(shapely.Point(x, y))
    # ... and the lanes are not.
    for x, y in [(0.0, 0.5), (2.0, 0.5), (2.0, 2.5), (1.4, 1.5)]:
        assert not union.intersects(shapely.Point(x, y).buffer(0.1))


def test_a_given_workspace_wins_and_round_trips(site: Path) -> None:
    doc = scenario_doc(workspace=[-0.5, 0.0, 4.5, 3.0])
    path = write_scenario(site.parents[1], doc)
    sc = Scenario.from_file(path)
    assert sc.workspace == (-0.5, 0.0, 4.5, 3.0)
    out = sc.to_dict()
    assert out["map"] == "maps/site.yaml" and out["obstacles"] == []
    assert Scenario.from_file(write_scenario(site.parents[1], out)) == sc
    extent = Scenario.from_file(write_scenario(site.parents[1], scenario_doc()))
    assert "workspace" not in extent.to_dict()  # the map's extent is not written out


def test_relative_map_path_from_the_scenario_file_or_the_current_directory(
    site: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    path = write_scenario(site.parents[1], scenario_doc())
    assert Scenario.from_file(path).site_map is not None  # beside the file, not the cwd
    with pytest.raises(ScenarioError, match=r"^map: .*no such file"):
        Scenario.from_dict(scenario_doc())
    monkeypatch.chdir(site.parents[1])
    assert Scenario.from_dict(scenario_doc()) == Scenario.from_file(path)


@pytest.mark.parametrize(
    ("which", "where", "message"),
    [
        (
            "start",
            [2.02, 1.52],
            r"vehicles\[1\]\.start: in an occupied map cell at \(2\.05, 1\.55\)",
        ),
        ("goal", [4.52, 3.22], r"vehicles\[1\]\.goal: in an unknown map cell at \(4\.55, 3\.25\)"),
        ("goal", [2.0, 1.0], r"vehicles\[1\]\.goal: disc of radius 0\.1 m overlaps the map's"),
    ],
)
def test_start_or_goal_in_a_blocked_cell_is_refused(
    site: Path, which: str, where: list[float], message: str
) -> None:
    doc = scenario_doc()
    doc["vehicles"][1][which] = [*where, 0.0]
    with pytest.raises(ScenarioError, match=message):
        Scenario.from_file(write_scenario(site.parents[1], doc))


def test_unknown_cells_can_be_free(site: Path) -> None:
    doc = scenario_doc({"file": "maps/site.yaml", "unknown_is_obstacle": False, "tolerance": 0})
    doc["vehicles"][1]["goal"] = [4.5, 3.2, 0.0]
    sc = Scenario.from_file(write_scenario(site.parents[1], doc))
    assert sc.site_map is not None and sc.site_map.tolerance == 0.0
    cells = int(sc.site_map.obstacle_mask.sum())
    assert cells == int((site_image() == 0).sum())
    area = sum(p.shapely().area for p in sc.site_map.polygons)
    assert area == pytest.approx(cells * RESOLUTION**2)  # tolerance 0: the cells exactly
    assert sc.to_dict()["map"] == {
        "file": "maps/site.yaml",
        "unknown_is_obstacle": False,
        "tolerance": 0.0,
    }


@pytest.mark.parametrize(
    ("entry", "field", "words"),
    [
        ({"file": "maps/site.yaml", "colour": "red"}, "map.colour", "unknown key"),
        ({"file": "maps/site.yaml", "tolerance": -1.0}, "map.tolerance", ">= 0"),
        ({"unknown_is_obstacle": True}, "map.file", "required"),
        (3, "map", "must be a mapping"),
        ("maps/missing.yaml", "map", "no such file"),
    ],
)
def test_bad_map_entries_name_their_field(site: Path, entry: Any, field: str, words: str) -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_file(write_scenario(site.parents[1], scenario_doc(entry)))
    assert info.value.field == field and words in info.value.reason


def test_bad_map_file_fields_are_named_under_map(site: Path) -> None:
    site.write_text(MAP_YAML.replace("resolution: 0.1", "resolution: fine"))
    with pytest.raises(ScenarioError, match=r"^map\.resolution: must be a number"):
        Scenario.from_file(write_scenario(site.parents[1], scenario_doc()))
    site.write_text(MAP_YAML.replace("site.pgm", "gone.pgm"))
    with pytest.raises(ScenarioError, match=r"^map\.image: no such image file"):
        Scenario.from_file(write_scenario(site.parents[1], scenario_doc()))


def test_a_plan_on_a_small_map_verifies(site: Path) -> None:
    doc = scenario_doc()
    # a goes round the block: from left of it to right of it, through the middle row.
    doc["vehicles"][0] = {"id": "a", "start": [0.0, 1.5, 0.0], "goal": [4.0, 1.5, 0.0]}
    doc["vehicles"][0]["radius"] = 0.1
    sc = Scenario.from_file(write_scenario(site.parents[1], doc))
    plan = fleetplan.plan(sc)
    report = fleetplan.verify(sc, plan)
    assert report.ok, report.summary()
    block = shapely.box(1.6, 1.1, 2.4, 1.9)
    samples = plan.vehicles[0].samples
    path = shapely.LineString(np.stack([samples.x, samples.y], axis=-1))
    assert path.distance(block) >= 0.1 - 1e-6


def test_the_warehouse_example_loads_its_map() -> None:
    sc = Scenario.from_file(WAREHOUSE)
    site = sc.site_map
    assert site is not None and site.grid.shape == (300, 400)
    assert sc.workspace == pytest.approx((0.0, 0.0, 20.0, 15.0))
    assert sc.own_obstacles == () and len(sc.obstacles) == len(site.polygons) > 5
    assert copy.deepcopy(sc) == sc


def test_the_warehouse_image_is_what_its_script_draws(tmp_path: Path) -> None:
    script = runpy.run_path(str(WAREHOUSE.with_name("make_warehouse.py")))
    script["write_pgm"](tmp_path / "w.pgm", script["warehouse"]())
    assert (tmp_path / "w.pgm").read_bytes() == WAREHOUSE.with_name("warehouse.pgm").read_bytes()
