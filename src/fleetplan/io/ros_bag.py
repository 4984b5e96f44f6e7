"""ROS 2 bags out: a plan as a rosbag2 in MCAP storage, for RViz, Foxglove and ``ros2 bag play``.

Written with the pure-Python ``rosbags`` library (the ``fleetplan[ros]`` extra); no ROS
installation is needed. Per vehicle, under ``/fleet/<name>`` (``<name>`` from
:func:`vehicle_topic_names`):

- ``/fleet/<name>/plan``: one ``nav_msgs/msg/Path``, logged and stamped at the start time, with
  one pose per sample, each stamped with its planned time ``start_time_s + t``;
- ``/fleet/<name>/pose``: the same poses as a stream of ``geometry_msgs/msg/PoseStamped``, each
  logged at its own stamp, so that ``ros2 bag play`` and Foxglove replay the fleet in real time.

Every header has ``frame_id`` ``"map"`` (REP 105: the fixed world frame; the plan's x, y are map
coordinates in metres) and z is 0. The REP 103 heading ``h`` (counter-clockwise from +x) becomes
the unit quaternion about z, ``(x, y, z, w) = (0, 0, sin(h/2), cos(h/2))``. Stamps are integer
nanoseconds: the start time rounded to the nanosecond plus each ``t`` rounded to the nanosecond
(added as integers, so a start time near today's epoch loses nothing to float rounding).

Where the bag goes: a path ending in ``.mcap`` is one self-contained MCAP file (rosbag2 keeps its
metadata inside the file as well, so ``ros2 bag play -s mcap plan.mcap``, ``ros2 bag info`` and
Foxglove open it as it is); any other path is a rosbag2 folder holding ``metadata.yaml`` and
``<folder name>.mcap``, as ``ros2 bag record -s mcap -o <path>`` makes. Either is built in a
scratch folder next to the target and renamed into place: a reader never sees half a bag.
"""

from __future__ import annotations

import math
import numbers
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fleetplan.io.atomic import replace_directory, scratch_directory
from fleetplan.io.errors import ResultError

if TYPE_CHECKING:
    from fleetplan.model.result import Plan

__all__ = [
    "FRAME_ID",
    "PATH_TYPE",
    "POSE_TYPE",
    "heading_quaternions",
    "stamps_ns",
    "vehicle_topic_names",
    "write_ros_bag",
]

FRAME_ID = "map"
PATH_TYPE = "nav_msgs/msg/Path"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"
#: builtin_interfaces/msg/Time keeps whole seconds in an int32: the last stamp (s) is in 2038.
LAST_STAMP_S = 2**31 - 1
_NS = 1_000_000_000
_NOT_IN_A_NAME = re.compile(r"[^A-Za-z0-9_]+")


@dataclass(frozen=True)
class _Track:
    """One vehicle's poses, shape ``(K,)`` each, the stamp of t = 0 and of each pose (ns)."""

    name: str
    start: int
    stamps: list[int]
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray


@dataclass(frozen=True)
class _RosBags:
    """What is used of ``rosbags`` (imported on first use: an optional dependency).

    ``latched`` is the QoS offered on the plan topics: reliable and transient-local, as a map
    server offers its map, so that RViz or a planner node subscribing after the one message
    was played still receives it.
    """

    writer: Any
    mcap: Any
    store: Any
    latched: Any


def vehicle_topic_names(ids: Sequence[str]) -> list[str]:
    """The ROS name of each vehicle id, as used in ``/fleet/<name>/plan``.

    ROS 2 topic tokens may hold only ASCII letters, digits and underscores, may not start with a
    digit, and one starting with ``_`` is hidden from ``ros2 topic list``. So every run of other
    characters becomes one ``_``, underscores are collapsed and stripped at both ends, and a name
    that is then empty or starts with a digit gets a ``v`` in front (``"forklift-1"`` ->
    ``forklift_1``, ``"3"`` -> ``v3``). Two ids that end up with the same name are refused with a
    :class:`ResultError` naming both: merging their topics would mix two vehicles.
    """
    names: list[str] = []
    for i, vehicle_id in enumerate(ids):
        name = re.sub("_+", "_", _NOT_IN_A_NAME.sub("_", str(vehicle_id))).strip("_")
        if not name or name[0].isdigit():
            name = "v" + name
        if name in names:
            j = names.index(name)
            raise ResultError(
                f"vehicles[{i}].id: {vehicle_id!r} and vehicles[{j}].id {ids[j]!r} both become "
                f"the ROS topic /fleet/{name}; rename one of them"
            )
        names.append(name)
    return names


def stamps_ns(t: np.ndarray, start_time_s: float) -> list[int]:
    """The stamps ``start_time_s + t`` in integer nanoseconds; ``t`` (s) has shape ``(K,)``."""
    start = _start_ns(start_time_s)
    return [start + k for k in np.rint(np.asarray(t, dtype=float) * _NS).astype(np.int64).tolist()]


def _start_ns(start_time_s: float) -> int:
    whole = math.floor(start_time_s)
    return whole * _NS + round((start_time_s - whole) * _NS)  # the difference is exact


def heading_quaternions(heading: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)`` of rotations by ``heading`` (rad) about z: shape
    ``(K, 4)`` for ``heading`` of shape ``(K,)``."""
    half = 0.5 * np.asarray(heading, dtype=float)
    zero = np.zeros_like(half)
    return np.stack([zero, zero, np.sin(half), np.cos(half)], axis=-1)


def write_ros_bag(plan: Plan, path: str | os.PathLike[str], start_time_s: float = 0.0) -> Path:
    """Write ``plan`` as a rosbag2 in MCAP storage at ``path`` (see the module docstring for the
    topics, and for ``.mcap`` file versus rosbag2 folder); returns the path.

    ``start_time_s`` is the stamp of t = 0 in seconds since the epoch (ROS time), >= 0.
    Raises ``ValueError`` for a bad ``start_time_s``, :class:`ResultError` for vehicle ids that
    collide as topic names or samples that are not finite, ``FileExistsError`` for a folder
    target that exists and is not a bag, and ``ImportError`` naming the ``fleetplan[ros]`` extra
    when ``rosbags`` is not installed.
    """
    rosbags = _import_rosbags()
    target = Path(path)
    tracks = _tracks(plan, _checked_start(start_time_s))
    single_file = target.suffix.lower() == ".mcap"
    _check_target(target, single_file)
    with scratch_directory(target) as scratch:
        bag = scratch / (target.stem if single_file else target.name)
        _write_bag(rosbags, bag, plan.scenario, tracks)
        if single_file:
            os.replace(bag / f"{bag.name}.mcap", target)
        else:
            replace_directory(bag, target, scratch / "replaced")
    return target


def _import_rosbags() -> _RosBags:
    try:
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise ImportError(
            "writing ROS 2 bags needs the rosbags package: pip install 'fleetplan[ros]'"
        ) from exc
    default = QosTime(0, 0)  # 0 s: the middleware default, i.e. no deadline, lifespan or lease
    latched = Qos(
        QosHistory.KEEP_LAST,
        1,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL,
        default,
        default,
        QosLiveliness.AUTOMATIC,
        default,
        False,
    )
    # Jazzy: the types written here have had the same definitions and hashes since Humble.
    return _RosBags(Writer, StoragePlugin.MCAP, get_typestore(Stores.ROS2_JAZZY), latched)


def _checked_start(start_time_s: Any) -> float:
    number = isinstance(start_time_s, numbers.Real) and not isinstance(start_time_s, bool)
    if not (number and math.isfinite(start_time_s) and start_time_s >= 0):
        raise ValueError(
            f"start_time_s: must be a finite number of seconds >= 0, got {start_time_s!r}"
        )
    return float(start_time_s)


def _tracks(plan: Plan, start: float) -> list[_Track]:
    names = vehicle_topic_names([v.id for v in plan.vehicles])
    tracks = []
    for i, (name, vehicle) in enumerate(zip(names, plan.vehicles)):
        s = vehicle.samples
        for field in ("t", "x", "y", "heading"):
            bad = np.flatnonzero(~np.isfinite(np.asarray(getattr(s, field), dtype=float)))
            if bad.size:
                raise ResultError(f"vehicles[{i}].samples.{field}[{bad[0]}]: not a finite number")
        stamps = stamps_ns(s.t, start)
        if stamps and (min(stamps) < 0 or max(stamps) >= (LAST_STAMP_S + 1) * _NS):
            raise ValueError(
                f"start_time_s: {start!r} s puts the stamps of vehicles[{i}] outside the ROS "
                f"time range 0 to {LAST_STAMP_S} s"
            )
        tracks.append(_Track(name, _start_ns(start), stamps, s.x, s.y, s.heading))
    return tracks


def _check_target(target: Path, single_file: bool) -> None:
    """Refuse, before any work, a target the final rename would fail on or should not replace."""
    if single_file:
        if target.is_dir():
            raise IsADirectoryError(f"{target}: is a folder, expected an .mcap file path")
        return
    if target.exists() and not target.is_dir():
        raise FileExistsError(f"{target}: is a file; a path without .mcap is a rosbag2 folder")
    if target.is_dir() and any(target.iterdir()) and not (target / "metadata.yaml").is_file():
        raise FileExistsError(f"{target}: a folder that is not a rosbag2 bag; not replacing it")


def _write_bag(rosbags: _RosBags, bag: Path, scenario: str, tracks: list[_Track]) -> None:
    """The bag folder ``bag`` (made by the writer): each vehicle's path at the start time, then
    every pose message of every vehicle in the order of their log times (= stamps)."""
    store = rosbags.store
    with rosbags.writer(bag, version=9, storage_plugin=rosbags.mcap) as writer:
        writer.set_custom_data("fleetplan.scenario", str(scenario))
        path_topics = [
            writer.add_connection(
                f"/fleet/{tr.name}/plan",
                PATH_TYPE,
                typestore=store,
                offered_qos_profiles=[rosbags.latched],
            )
            for tr in tracks
        ]
        pose_topics = [
            writer.add_connection(f"/fleet/{tr.name}/pose", POSE_TYPE, typestore=store)
            for tr in tracks
        ]
        poses = [_pose_messages(store, tr) for tr in tracks]
        for topic, track, messages in zip(path_topics, tracks, poses):
            path_msg = store.types[PATH_TYPE](header=_header(store, track.start), poses=messages)
            writer.write(topic, track.start, store.serialize_cdr(path_msg, PATH_TYPE))
        order = sorted(
            (stamp, i, k) for i, tr in enumerate(tracks) for k, stamp in enumerate(tr.stamps)
        )
        for stamp, i, k in order:  # by stamp, then by vehicle
            writer.write(pose_topics[i], stamp, store.serialize_cdr(poses[i][k], POSE_TYPE))


def _header(store: Any, stamp_ns: int) -> Any:
    time = store.types["builtin_interfaces/msg/Time"](
        sec=int(stamp_ns // _NS), nanosec=int(stamp_ns % _NS)
    )
    return store.types["std_msgs/msg/Header"](stamp=time, frame_id=FRAME_ID)


def _pose_messages(store: Any, track: _Track) -> list[Any]:
    """One ``PoseStamped`` per sample of ``track``."""
    point = store.types["geometry_msgs/msg/Point"]
    quaternion = store.types["geometry_msgs/msg/Quaternion"]
    pose = store.types["geometry_msgs/msg/Pose"]
    stamped = store.types[POSE_TYPE]
    q = heading_quaternions(track.heading).tolist()
    return [
        stamped(
            header=_header(store, stamp),
            pose=pose(
                position=point(x=x, y=y, z=0.0),
                orientation=quaternion(x=qk[0], y=qk[1], z=qk[2], w=qk[3]),
            ),
        )
        for stamp, x, y, qk in zip(track.stamps, track.x.tolist(), track.y.tolist(), q)
    ]
