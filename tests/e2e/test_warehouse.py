"""The ROS map example end to end: the warehouse PGM and its six vehicles are planned, verified,
exported to a ROS 2 bag through the CLI and read back with rosbags' own reader, every pose
against the result."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import fleetplan
from fleetplan.cli import main

ROOT = Path(__file__).resolve().parents[2]
FLEET = ROOT / "examples" / "ros-map" / "warehouse-fleet.yaml"
rosbag2 = pytest.importorskip("rosbags.rosbag2")
typesys = pytest.importorskip("rosbags.typesys")


def test_warehouse_plans_verifies_and_reads_back_from_the_bag(tmp_path: Path) -> None:
    sc = fleetplan.Scenario.from_file(FLEET)
    assert sc.site_map is not None and len(sc.vehicles) == 6
    result_path, bag = tmp_path / "w.json", tmp_path / "w.mcap"
    assert main(["plan", str(FLEET), "--out", str(result_path), "-q"]) == 0
    plan = fleetplan.load_result(result_path)
    assert plan.feasible and fleetplan.verify(sc, plan).ok
    assert main(["export-ros", str(FLEET), str(result_path), "-o", str(bag), "-q"]) == 0
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    poses: dict[str, list] = {}
    with rosbag2.Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic.endswith("/pose"):
                msg = store.deserialize_cdr(raw, conn.msgtype)
                poses.setdefault(conn.topic.split("/")[2], []).append(msg.pose)
    assert sorted(poses) == sorted(v.id for v in plan.vehicles)
    for v in plan.vehicles:
        got = poses[v.id]
        xy = np.array([[p.position.x, p.position.y] for p in got])
        heading = np.array([2.0 * math.atan2(p.orientation.z, p.orientation.w) for p in got])
        assert len(got) == len(v.samples.t)
        np.testing.assert_array_equal(xy, np.column_stack([v.samples.x, v.samples.y]))
        wrapped = np.angle(np.exp(1j * (heading - v.samples.heading)))
        assert np.max(np.abs(wrapped)) < 1e-9
