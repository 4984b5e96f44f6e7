"""``fleetplan convert`` (a CL-CBS benchmark instance into a fleetplan scenario) and
``fleetplan export-schedule`` (a result as a CL-CBS-style schedule), and
:func:`scenario_from_args`, which ``plan`` shares to read CL-CBS instances with the same options.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from fleetplan.cli.errors import EXIT_OK, InputError
from fleetplan.cli.inputs import load_plan, load_scenario
from fleetplan.cli.parser import clcbs_kwargs
from fleetplan.io.atomic import atomic_write_text
from fleetplan.io.clcbs import is_clcbs
from fleetplan.io.documents import load_document, source_name
from fleetplan.io.errors import ScenarioError
from fleetplan.io.loader import scenario_document
from fleetplan.io.schedule import export_schedule
from fleetplan.model.scenario import Scenario

__all__ = ["cmd_convert", "cmd_export_schedule", "scenario_from_args"]


def scenario_from_args(
    path: str, args: argparse.Namespace, planner_overrides: dict[str, Any] | None = None
) -> Scenario:
    """Load ``path`` as ``plan`` should: a CL-CBS instance converted with the options in
    ``args`` (named after the file), any other scenario as it is; then the planner overrides
    whose value is not None. CL-CBS options given for a non-CL-CBS file are bad input."""
    sc = load_scenario(path, args)
    overrides = {k: v for k, v in (planner_overrides or {}).items() if v is not None}
    return sc.with_planner(**overrides) if overrides else sc


def cmd_convert(args: argparse.Namespace) -> int:
    out = _output_file(args.out)
    data = load_document(args.instance)
    if not is_clcbs(data):
        raise InputError(f"{args.instance}: not a CL-CBS instance (needs top-level agents and map)")
    options = {"name": Path(args.instance).stem or "clcbs", **clcbs_kwargs(args)}
    try:
        converted = scenario_document(data, source_name(args.instance), **options)
        # Validate before writing: a file that would not load is never written.
        sc = Scenario.from_document(converted)
    except ScenarioError:
        raise
    except ValueError as exc:  # a bad option value
        raise InputError(str(exc)) from None
    document = dict(converted.data)
    if out.suffix.lower() == ".json":
        text = json.dumps(document, indent=2) + "\n"
    else:
        header = f"# Converted from the CL-CBS instance {args.instance} by fleetplan convert.\n"
        text = header + yaml.dump(
            document, Dumper=FlowListDumper, sort_keys=False, width=100, allow_unicode=True
        )
    atomic_write_text(out, text)
    if not args.quiet:
        adjusted = f" ({len(sc.adjustments)} adjusted, see the warning)" if sc.adjustments else ""
        print(
            f"wrote {out}: {len(document['vehicles'])} vehicles, "
            f"{len(document['obstacles'])} obstacles{adjusted}"
        )
    return EXIT_OK


class FlowListDumper(yaml.SafeDumper):
    """A YAML dumper writing lists of numbers on one line (``start: [1.0, 2.0, 0.0]``)."""


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flow = all(isinstance(v, (int, float)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


FlowListDumper.add_representer(list, _represent_list)


def cmd_export_schedule(args: argparse.Namespace) -> int:
    out = _output_file(args.out)
    sc = scenario_from_args(args.scenario, args)
    plan = load_plan(args.result)
    ids = [v.id for v in plan.vehicles]
    if sorted(ids) != sorted(sc.ids):
        raise InputError(
            f"{args.result}: vehicles {', '.join(ids)} do not match the scenario's "
            f"{', '.join(sc.ids)}"
        )
    path = export_schedule(plan, out, rate_hz=args.rate)
    if not args.quiet:
        print(f"wrote {path}")
    return EXIT_OK


def _output_file(path: str) -> Path:
    """``-o``: a file path, not a directory."""
    out = Path(path)
    if out.is_dir():
        raise InputError(f"-o {out}: is a directory, expected a file path")
    return out
