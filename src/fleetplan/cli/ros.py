"""``fleetplan export-ros``: a result as a ROS 2 bag in MCAP storage (the topics and stamps are
those of :func:`fleetplan.io.ros_bag.write_ros_bag`), checked against its scenario first.

Bad input (a result of another scenario, ids that collide as topic names, samples that are not
finite, a start time out of range, a target folder that is not a bag) is exit 2 with one
``error:`` line; without the ``fleetplan[ros]`` extra the line says how to install it.
"""

from __future__ import annotations

import argparse
import importlib.util

from fleetplan.cli.errors import EXIT_OK, InputError
from fleetplan.cli.inputs import check_matching, check_writable, load_plan, load_scenario
from fleetplan.io.ros_bag import write_ros_bag

__all__ = ["cmd_export_ros", "need_rosbags"]


def need_rosbags() -> None:
    """ROS bags are an optional extra: say how to install it before reading anything."""
    if importlib.util.find_spec("rosbags") is None:
        raise InputError("export-ros needs the rosbags package: pip install 'fleetplan[ros]'")


def cmd_export_ros(args: argparse.Namespace) -> int:
    # An .mcap path is one file; any other is a rosbag2 folder.
    check_writable(args.out, "-o", directory=not args.out.lower().endswith(".mcap"))
    need_rosbags()
    sc = load_scenario(args.scenario, args)
    plan = load_plan(args.result)
    check_matching(sc, plan, args.result)
    try:
        path = write_ros_bag(plan, args.out, start_time_s=args.start_time)
    except ValueError as exc:  # stamps beyond the ROS time range
        raise InputError(f"--start-time {args.start_time:g}: {exc}") from None
    if not args.quiet:
        print(f"wrote {path}: {len(plan.vehicles)} vehicles, topics /fleet/<id>/plan and /pose")
    return EXIT_OK
