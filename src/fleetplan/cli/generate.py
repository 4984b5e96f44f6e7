"""``fleetplan generate``: write (or print) a generated scenario; the generators themselves are
:mod:`fleetplan.model.generate`."""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from fleetplan.cli.errors import EXIT_OK, InputError
from fleetplan.io.atomic import atomic_write_text
from fleetplan.model.generate import generate
from fleetplan.model.scenario import Scenario

__all__ = ["cmd_generate"]


def cmd_generate(args: argparse.Namespace) -> int:
    opts: dict[str, Any] = {"vehicle_radius": args.radius}
    if args.kind == "random":
        opts.update(seed=args.seed, density=args.density, obstacles=args.obstacles)
    try:
        doc = generate(args.kind, args.vehicles, **opts)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    Scenario.from_dict(doc)  # what we write must load
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    if args.out:
        atomic_write_text(args.out, text)
        if not args.quiet:
            print(f"wrote {args.out}")
    else:
        print(text, end="")
    return EXIT_OK
