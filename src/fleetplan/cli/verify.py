"""``fleetplan verify`` (judge a result from its samples alone) and ``fleetplan validate`` (check a
scenario file without planning).

With ``--json`` each prints one JSON document on stdout instead of its text (the same
information; the exit code is the same): ``verify`` the report of
:meth:`~fleetplan.verification.report.VerifyReport.to_dict` (``ok``, every check, the failed
ones, the metrics), ``validate`` the file, the scenario's name and its counts. Bad input is still
one ``error:`` line on stderr, with nothing on stdout.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from fleetplan.cli.errors import EXIT_INFEASIBLE, EXIT_OK
from fleetplan.cli.inputs import load_plan, load_scenario
from fleetplan.verification.judge import verify

__all__ = ["cmd_validate", "cmd_verify", "print_json"]


def print_json(document: Any) -> None:
    """``document`` as standard JSON (no NaN or Infinity), one line, on stdout."""
    print(json.dumps(document, allow_nan=False, ensure_ascii=False))


def cmd_verify(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario, args)
    plan = load_plan(args.result)
    report = verify(sc, plan)
    if args.json:
        print_json(report.to_dict())
    elif not args.quiet:
        print(report.summary())
    return EXIT_OK if report.ok else EXIT_INFEASIBLE


def cmd_validate(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario, args)
    if args.json:
        print_json(
            {
                "file": args.scenario,
                "valid": True,
                "scenario": sc.name,
                "vehicles": len(sc.vehicles),
                "obstacles": len(sc.obstacles),
                "ids": list(sc.ids),
            }
        )
    elif not args.quiet:
        print(
            f"{args.scenario}: valid scenario {sc.name!r}: {len(sc.vehicles)} vehicles, "
            f"{len(sc.obstacles)} obstacles"
        )
    return EXIT_OK
