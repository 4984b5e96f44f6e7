"""``fleetplan verify`` (judge a result from its samples alone) and ``fleetplan validate`` (check a
scenario file without planning)."""

from __future__ import annotations

import argparse

from fleetplan.cli.errors import EXIT_INFEASIBLE, EXIT_OK
from fleetplan.cli.inputs import load_plan, load_scenario
from fleetplan.verification.judge import verify

__all__ = ["cmd_validate", "cmd_verify"]


def cmd_verify(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    plan = load_plan(args.result)
    report = verify(sc, plan)
    if not args.quiet:
        print(report.summary())
    return EXIT_OK if report.ok else EXIT_INFEASIBLE


def cmd_validate(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario)
    if not args.quiet:
        print(
            f"{args.scenario}: valid scenario {sc.name!r}: {len(sc.vehicles)} vehicles, "
            f"{len(sc.obstacles)} obstacles"
        )
    return EXIT_OK
