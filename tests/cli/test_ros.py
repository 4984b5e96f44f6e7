"""``fleetplan export-ros`` (a result as a ROS 2 bag, read back with rosbags), ``fleetplan
schema``, and scenarios on a ROS occupancy-grid map refused by the CLI with exit 2 naming the
field."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from cli.cli_checks import one_error_line
from conftest import PAPER, ROOT, TINY_YAML

from fleetplan.model.result import load_result
from fleetplan.model.schemas import SCHEMA_NAMES, schema_text

rosbag2 = pytest.importorskip("rosbags.rosbag2")
typesys = pytest.importorskip("rosbags.typesys")
NS = 10**9


@pytest.fixture(scope="module")
def tiny_result(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    from fleetplan.cli.app import main

    folder = tmp_path_factory.mktemp("ros")
    scenario = folder / "tiny.yaml"
    scenario.write_text(TINY_YAML, encoding="utf-8")
    result = folder / "r.json"
    assert main(["plan", str(scenario), "--out", str(result), "-q"]) == 0
    return scenario, result


def read_poses(bag: Path) -> dict[str, list[tuple[int, Any]]]:
    """Per topic, (log time, message) in the order read."""
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    topics: dict[str, list[tuple[int, Any]]] = {}
    with rosbag2.Reader(bag) as reader:
        for c, t, raw in reader.messages():
            topics.setdefault(c.topic, []).append((t, store.deserialize_cdr(raw, c.msgtype)))
    return topics


def test_export_ros_round_trip(
    tiny_result: tuple[Path, Path], run_cli: Any, tmp_path: Path
) -> None:
    scenario, result = tiny_result
    bag = tmp_path / "plan.mcap"
    res = run_cli("export-ros", scenario, result, "-o", bag, "--start-time", "1700000000.5")
    assert res.code == 0, res.err
    assert f"wrote {bag}" in res.out
    plan = load_result(result)
    topics = read_poses(bag)
    assert set(topics) == {f"/fleet/{v}/{kind}" for v in ("a", "b") for kind in ("plan", "pose")}
    start = 1700000000 * NS + NS // 2
    for v in plan.vehicles:
        s = v.samples
        poses = topics[f"/fleet/{v.id}/pose"]
        assert len(poses) == len(s.t)
        for (logged, msg), t, x, y, h in zip(poses, s.t, s.x, s.y, s.heading, strict=True):
            stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
            assert stamp == logged == start + round(t * NS)
            assert msg.header.frame_id == "map"
            assert (msg.pose.position.x, msg.pose.position.y) == (x, y)
            q = msg.pose.orientation
            assert math.isclose(
                2 * math.atan2(q.z, q.w) % (2 * math.pi), h % (2 * math.pi), abs_tol=1e-9
            )
        [(_, path_msg)] = topics[f"/fleet/{v.id}/plan"]
        assert [p.pose.position.x for p in path_msg.poses] == list(s.x)


def test_export_ros_bad_input_is_exit_2(
    tiny_result: tuple[Path, Path], run_cli: Any, tmp_path: Path
) -> None:
    scenario, result = tiny_result
    res = run_cli("export-ros", PAPER, result, "-o", tmp_path / "p.mcap")  # another scenario
    assert res.code == 2 and "do not match" in one_error_line(res.err)
    res = run_cli("export-ros", scenario, result, "-o", tmp_path / "p.mcap", "--start-time", "1e12")
    assert res.code == 2 and "--start-time" in one_error_line(res.err)
    res = run_cli("export-ros", scenario, result, "-o", tmp_path / "p.mcap", "--start-time", "-1")
    assert res.code == 2 and "--start-time" in one_error_line(res.err)
    res = run_cli("export-ros", scenario, tmp_path / "none.json", "-o", tmp_path / "p.mcap")
    assert res.code == 2 and "none.json" in one_error_line(res.err)
    keep = tmp_path / "notabag"
    keep.mkdir()
    (keep / "precious.txt").write_text("keep", encoding="utf-8")
    res = run_cli("export-ros", scenario, result, "-o", keep)
    assert res.code == 2 and "not a rosbag2" in one_error_line(res.err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notabag"]
    assert [p.name for p in keep.iterdir()] == ["precious.txt"]


def test_export_ros_without_the_extra_says_how_to_install_it(
    tiny_result: tuple[Path, Path], run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util

    from fleetplan.cli import ros

    real = importlib.util.find_spec
    monkeypatch.setattr(
        ros.importlib.util,
        "find_spec",
        lambda name, *a: None if name == "rosbags" else real(name, *a),
    )
    scenario, result = tiny_result
    res = run_cli("export-ros", scenario, result, "-o", tmp_path / "p.mcap")
    assert res.code == 2
    assert "pip install 'fleetplan[ros]'" in one_error_line(res.err)
    assert list(tmp_path.iterdir()) == []


# -- schema --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_schema_prints_the_schema(name: str, run_cli: Any) -> None:
    res = run_cli("schema", name)
    assert res.code == 0 and res.err == ""
    assert res.out == schema_text(name)
    doc = json.loads(res.out)
    assert doc["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    kept = ROOT / "schemas" / f"{name}.schema.json"
    if kept.exists():  # the repository's copy is the same text
        assert kept.read_text(encoding="utf-8") == res.out


def test_schema_validates_a_planned_result(tiny_result: tuple[Path, Path], run_cli: Any) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(run_cli("schema", "result").out)
    jsonschema.validate(json.loads(tiny_result[1].read_text(encoding="utf-8")), schema)
    res = run_cli("schema", "plan")
    assert res.code == 2 and "invalid choice" in one_error_line(res.err)


# -- scenarios on a ROS map: bad maps are exit 2 naming the field ---------------------------------
MAP_YAML = {
    "image": "site.pgm",
    "resolution": 0.1,
    "origin": [0.0, 0.0, 0.0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
}


def map_scenario(folder: Path, map_doc: dict[str, Any], *, image: bytes | None = None) -> Path:
    """A 4 m x 3 m map (40 x 30 cells, free but for a 0.5 m wall at the top) and two vehicles."""
    pixels = np.full((30, 40), 254, dtype=np.uint8)
    pixels[0:5, :] = 0
    (folder / "site.pgm").write_bytes(
        image if image is not None else b"P5\n40 30\n255\n" + pixels.tobytes()
    )
    (folder / "site.yaml").write_text(yaml.safe_dump(map_doc), encoding="utf-8")
    doc = {
        "name": "mapped",
        "map": "site.yaml",
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "min_separation": 0.5,
        "vehicles": [
            {"id": "a", "start": [0.5, 0.5, 0.0], "goal": [3.5, 0.5, 0.0], "radius": 0.1},
            {"id": "b", "start": [0.5, 1.5, 0.0], "goal": [3.5, 1.5, 0.0], "radius": 0.1},
        ],
        "planner": {"seed": 0, "particles": 4, "iterations": 3},
    }
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def test_a_good_map_validates(run_cli: Any, tmp_path: Path) -> None:
    res = run_cli("validate", map_scenario(tmp_path, MAP_YAML), "--json")
    assert res.code == 0, res.err
    assert json.loads(res.out)["obstacles"] >= 1


@pytest.mark.parametrize(
    ("change", "image", "field"),
    [
        ({"image": "gone.pgm"}, None, "map.image"),
        ({"mode": "colourful"}, None, "map.mode"),
        ({"resolution": "fine"}, None, "map.resolution"),
        ({"occupied_thresh": "high"}, None, "map.occupied_thresh"),
        ({}, b"P5\n40 30\n255\n" + bytes(10), "map.image"),  # fewer pixels than the size says
    ],
)
@pytest.mark.parametrize("command", ["validate", "plan"])
def test_a_bad_map_is_exit_2_naming_the_field(
    run_cli: Any,
    tmp_path: Path,
    change: dict[str, Any],
    image: bytes | None,
    field: str,
    command: str,
) -> None:
    scenario = map_scenario(tmp_path, {**MAP_YAML, **change}, image=image)
    argv = [command, scenario] + (["--out", tmp_path / "r.json"] if command == "plan" else [])
    res = run_cli(*argv)
    assert res.code == 2, res.err
    assert field in one_error_line(res.err)
    assert not (tmp_path / "r.json").exists()


def test_a_start_in_an_occupied_cell_is_exit_2(run_cli: Any, tmp_path: Path) -> None:
    scenario = map_scenario(tmp_path, MAP_YAML)
    doc = yaml.safe_load(scenario.read_text(encoding="utf-8"))
    doc["vehicles"][1]["start"] = [2.0, 2.75, 0.0]  # in the wall along the top
    scenario.write_text(yaml.safe_dump(doc), encoding="utf-8")
    res = run_cli("plan", scenario, "--out", tmp_path / "r.json")
    assert res.code == 2
    line = one_error_line(res.err)
    assert "vehicles[1].start" in line and "occupied" in line
