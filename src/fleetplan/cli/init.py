"""``fleetplan init``: write the commented template scenario (never over a file without
``--force``)."""

from __future__ import annotations

import argparse
from importlib.resources import files
from pathlib import Path

from fleetplan.cli.errors import EXIT_OK, InputError
from fleetplan.cli.inputs import check_writable
from fleetplan.io.atomic import atomic_write_text

__all__ = ["cmd_init"]


def cmd_init(args: argparse.Namespace) -> int:
    check_writable(args.file, "init")
    target = Path(args.file)
    if target.exists() and not args.force:
        raise InputError(f"{target}: already exists (use --force to replace it)")
    text = files("fleetplan").joinpath("templates/scenario.yaml").read_text(encoding="utf-8")
    atomic_write_text(target, text)
    if not args.quiet:
        print(f"wrote {target}; check it with: fleetplan validate {target}")
    return EXIT_OK
