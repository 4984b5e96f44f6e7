"""The ``fleetplan`` command line: one module per command, errors and exit codes."""

from fleetplan.cli.app import main

__all__ = ["main"]
