"""Tests of fleetplan.io.ros_bag: a real plan written as a ROS 2 bag and read back with rosbags'
own reader, pose by pose and stamp by stamp; ROS names; the file and folder forms; atomicity."""

from __future__ import annotations

import math
import re
import sys
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import fleetplan
from fleetplan.io.errors import ResultError
from fleetplan.io.ros_bag import (
    FRAME_ID,
    PATH_TYPE,
    POSE_TYPE,
    heading_quaternions,
    stamps_ns,
    vehicle_topic_names,
    write_ros_bag,
)
from fleetplan.model.result import Plan
from fleetplan.model.scenario import Scenario

rosbag2 = pytest.importorskip("rosbags.rosbag2")
typesys = pytest.importorskip("rosbags.typesys")

#: Two turning vehicles, one heading west (heading pi, where the quaternion's sign flips), with
#: ids that are not ROS names.
TURNS_YAML = """\
name: turns
workspace: [0.0, 0.0, 8.0, 6.0]
limits: {v_max: 1.0, a_t_max: 1.0, a_r_max: 1.0}
vehicles:
  - {id: fork-lift 1, start: [1.0, 1.0, 0.0], goal: [5.0, 4.5, 1.5707963267948966], radius: 0.2}
  - {id: "2", start: [7.0, 2.0, 3.141592653589793], goal: [1.5, 5.0, 3.141592653589793],
     radius: 0.2}
planner: {seed: 0, particles: 6, iterations: 5}
"""
NAMES = ["fork_lift_1", "v2"]
NS = 10**9


@pytest.fixture(scope="module")
def plan() -> Plan:
    sc = Scenario.from_text(TURNS_YAML)
    result = fleetplan.plan(sc, seed=0, dt=0.05)
    report = fleetplan.verify(sc, result)
    assert result.feasible and report.ok, report
    return result


def _read(path: Path) -> tuple[Any, list[tuple[Any, int, Any]]]:
    """The reader's connections and every message, deserialised, in the order read."""
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    with rosbag2.Reader(path) as reader:
        connections = list(reader.connections)
        messages = [
            (c, t, store.deserialize_cdr(raw, c.msgtype)) for c, t, raw in reader.messages()
        ]
    return connections, messages


def _stamp(header: Any) -> int:
    return header.stamp.sec * NS + header.stamp.nanosec


def _wrapped(angle: np.ndarray) -> np.ndarray:
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _check_bag(path: Path, plan: Plan, start_ns: int) -> None:
    """Every topic, type, count, frame, stamp, log time and pose of the bag against ``plan``."""
    connections, messages = _read(path)
    expected = {f"/fleet/{n}/plan": PATH_TYPE for n in NAMES}
    expected |= {f"/fleet/{n}/pose": POSE_TYPE for n in NAMES}
    assert {c.topic: c.msgtype for c in connections} == expected
    log_times = [t for _, t, _ in messages]
    assert log_times == sorted(log_times)  # replayed in time order
    for name, vehicle in zip(NAMES, plan.vehicles):
        s = vehicle.samples
        stamps = [start_ns + round(Fraction(t) * NS) for t in s.t.tolist()]  # exact rationals
        paths = [m for c, _, m in messages if c.topic == f"/fleet/{name}/plan"]
        poses = [(t, m) for c, t, m in messages if c.topic == f"/fleet/{name}/pose"]
        assert len(paths) == 1 and len(poses) == len(s.t) == len(paths[0].poses)
        assert paths[0].header.frame_id == FRAME_ID and _stamp(paths[0].header) == start_ns
        assert [t for t, _ in poses] == stamps  # log time = stamp
        for stamped in (paths[0].poses, [m for _, m in poses]):
            assert [_stamp(m.header) for m in stamped] == stamps
            assert {m.header.frame_id for m in stamped} == {FRAME_ID}
            x = np.array([m.pose.position.x for m in stamped])
            y = np.array([m.pose.position.y for m in stamped])
            q = np.array([[getattr(m.pose.orientation, k) for k in "xyzw"] for m in stamped])
            assert np.array_equal(x, s.x) and np.array_equal(y, s.y)  # float64 both ways
            assert {m.pose.position.z for m in stamped} == {0.0}
            assert np.all(q[:, :2] == 0.0)
            assert np.allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-15)
            heading = 2.0 * np.arctan2(q[:, 2], q[:, 3])
            assert np.max(np.abs(_wrapped(heading - s.heading))) < 1e-12


def test_every_pose_and_stamp_of_an_mcap_file(plan: Plan, tmp_path: Path) -> None:
    out = write_ros_bag(plan, tmp_path / "plan.mcap")
    assert out == tmp_path / "plan.mcap" and out.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.mcap"]  # no scratch left
    _check_bag(out, plan, 0)
    # The plan's samples are not all straight ahead: the headings do turn (through pi too).
    assert np.ptp(plan.vehicles[0].samples.heading) > 1.0
    assert np.max(np.abs(plan.vehicles[1].samples.heading)) > 3.0


def test_start_time_offsets_every_stamp_to_the_nanosecond(plan: Plan, tmp_path: Path) -> None:
    start = 1_700_000_000.123456789  # an epoch time: float seconds carry only ~0.2 us here
    start_ns = 1_700_000_000 * NS + round((Fraction(start) - 1_700_000_000) * NS)
    out = write_ros_bag(plan, tmp_path / "late.mcap", start_time_s=start)
    _check_bag(out, plan, start_ns)
    with rosbag2.Reader(out) as reader:
        assert reader.start_time == start_ns
        last = start_ns + round(Fraction(plan.vehicles[0].samples.t[-1]) * NS)
        assert reader.end_time == last + 1  # "after the latest message"
        assert reader.message_count == sum(1 + len(v.samples.t) for v in plan.vehicles)


def test_stamps_add_integer_nanoseconds() -> None:
    t = np.array([0.0, 0.5, 1e-9, 2.4999999994])
    assert stamps_ns(t, 0.0) == [0, 500_000_000, 1, 2_499_999_999]
    assert stamps_ns(t, 3.25) == [3_250_000_000 + k for k in stamps_ns(t, 0.0)]


def test_a_path_without_mcap_is_a_rosbag2_folder(plan: Plan, tmp_path: Path) -> None:
    folder = tmp_path / "bag"
    for start in (0.0, 5.0):  # the second write replaces the first bag
        assert write_ros_bag(plan, folder, start_time_s=start) == folder
        assert sorted(p.name for p in folder.iterdir()) == ["bag.mcap", "metadata.yaml"]
        _check_bag(folder, plan, int(start) * NS)
    metadata = (folder / "metadata.yaml").read_text(encoding="utf-8")
    assert "fleetplan.scenario: turns" in metadata and "transient_local" in metadata
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


def test_a_failed_write_leaves_the_old_file_and_no_scratch(
    plan: Plan, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "plan.mcap"
    target.write_bytes(b"old bag")
    folder = tmp_path / "bag"
    write_ros_bag(plan, folder)
    before = (folder / "bag.mcap").read_bytes()
    written = []
    original = rosbag2.Writer.write

    def fail_on_the_tenth(self: Any, connection: Any, timestamp: int, data: Any) -> None:
        written.append(timestamp)
        if len(written) == 10:
            raise KeyboardInterrupt
        original(self, connection, timestamp, data)

    monkeypatch.setattr(rosbag2.Writer, "write", fail_on_the_tenth)
    for path in (target, folder):
        written.clear()
        with pytest.raises(KeyboardInterrupt):
            write_ros_bag(plan, path, start_time_s=1.0)
    assert target.read_bytes() == b"old bag"
    assert (folder / "bag.mcap").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "plan.mcap"]


@pytest.mark.parametrize(
    ("vehicle_id", "name"),
    [
        ("v1", "v1"),
        ("forklift-1", "forklift_1"),
        ("fork lift  (left)", "fork_lift_left"),
        ("a__b", "a_b"),
        ("_hidden_", "hidden"),  # a leading _ would hide the topic from ros2 topic list
        ("3", "v3"),
        ("7up", "v7up"),
        ("Grün", "Gr_n"),
        ("---", "v"),
        ("CamelCase_9", "CamelCase_9"),
    ],
)
def test_vehicle_ids_become_ros_names(vehicle_id: str, name: str) -> None:
    assert vehicle_topic_names([vehicle_id]) == [name]


ROS_TOKEN = re.compile(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*")


@given(st.lists(st.text(min_size=1, max_size=12), min_size=1, max_size=4, unique=True))
def test_every_name_is_a_valid_ros_token_or_a_named_collision(ids: list[str]) -> None:
    try:
        names = vehicle_topic_names(ids)
    except ResultError as err:
        assert re.match(r"vehicles\[\d+\]\.id: ", str(err)) and "rename one" in str(err)
        return
    assert len(set(names)) == len(ids)
    assert all(ROS_TOKEN.fullmatch(n) for n in names), names


def test_ids_that_collide_are_refused() -> None:
    with pytest.raises(ResultError) as info:
        vehicle_topic_names(["a", "fork-lift", "fork lift"])
    assert str(info.value) == (
        "vehicles[2].id: 'fork lift' and vehicles[1].id 'fork-lift' both become the ROS topic "
        "/fleet/fork_lift; rename one of them"
    )


def test_quaternions_rotate_the_x_axis_onto_the_heading() -> None:
    h = np.linspace(-np.pi, np.pi, 101)
    q = heading_quaternions(h)
    assert q.shape == (101, 4)
    x, y, z, w = q.T
    # The rotated x axis R e_x of the unit quaternion (x, y, z, w).
    ex = np.stack([1 - 2 * (y**2 + z**2), 2 * (x * y + z * w), 2 * (x * z - y * w)], axis=-1)
    assert np.allclose(ex, np.stack([np.cos(h), np.sin(h), 0 * h], axis=-1), atol=1e-15)
    assert np.allclose(heading_quaternions(np.array([np.pi / 2]))[0], [0, 0, 0.5**0.5, 0.5**0.5])


@pytest.mark.parametrize("start", [-1.0, math.nan, math.inf, True, "3", None, 2.0**31])
def test_bad_start_times_are_refused(plan: Plan, tmp_path: Path, start: Any) -> None:
    with pytest.raises(ValueError, match=r"^start_time_s: "):
        write_ros_bag(plan, tmp_path / "plan.mcap", start_time_s=start)
    assert list(tmp_path.iterdir()) == []


def test_targets_that_must_not_be_replaced(plan: Plan, tmp_path: Path) -> None:
    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "todo.txt").write_text("keep me", encoding="utf-8")
    with pytest.raises(FileExistsError, match="not a rosbag2 bag"):
        write_ros_bag(plan, folder)
    (tmp_path / "file").write_text("keep me too", encoding="utf-8")
    with pytest.raises(FileExistsError, match="is a file"):
        write_ros_bag(plan, tmp_path / "file")
    (tmp_path / "dir.mcap").mkdir()
    with pytest.raises(IsADirectoryError):
        write_ros_bag(plan, tmp_path / "dir.mcap")
    assert (folder / "todo.txt").read_text(encoding="utf-8") == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.mcap", "file", "notes"]


def test_non_finite_samples_are_refused(plan: Plan, tmp_path: Path) -> None:
    second = plan.vehicles[1]
    heading = second.samples.heading.copy()
    heading[3] = math.nan
    broken = replace(second, samples=replace(second.samples, heading=heading))
    with pytest.raises(ResultError, match=r"^vehicles\[1\]\.samples\.heading\[3\]: not a finite"):
        write_ros_bag(replace(plan, vehicles=(plan.vehicles[0], broken)), tmp_path / "p.mcap")
    assert list(tmp_path.iterdir()) == []


def test_without_rosbags_the_error_names_the_extra(
    plan: Plan, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("rosbags", "rosbags.interfaces", "rosbags.rosbag2", "rosbags.typesys"):
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(ImportError, match=r"pip install 'fleetplan\[ros\]'"):
        write_ros_bag(plan, tmp_path / "plan.mcap")
