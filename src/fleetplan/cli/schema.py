"""``fleetplan schema scenario|result``: print the JSON Schema (draft 2020-12) of a scenario or
result file, exactly the text the repository keeps under ``schemas/``."""

from __future__ import annotations

import argparse
import sys

from fleetplan.cli.errors import EXIT_OK
from fleetplan.model.schemas import schema_text

__all__ = ["cmd_schema"]


def cmd_schema(args: argparse.Namespace) -> int:
    sys.stdout.write(schema_text(args.name))
    return EXIT_OK
