"""``fleetplan plot`` (the figures of a result, as PNG) and ``fleetplan animate`` (.gif, .mp4,
.html). Both need the optional matplotlib and a result of the scenario they are given."""

from __future__ import annotations

import argparse

from fleetplan.cli.errors import EXIT_OK, InputError
from fleetplan.cli.inputs import (
    check_matching,
    check_writable,
    load_plan,
    load_scenario,
    need_matplotlib,
)
from fleetplan.viz.animate import AnimationError, animate
from fleetplan.viz.plot import save_figures

__all__ = ["cmd_animate", "cmd_plot"]


def cmd_plot(args: argparse.Namespace) -> int:
    check_writable(args.out, "-o", directory=True)
    need_matplotlib()
    sc = load_scenario(args.scenario, args)
    plan = load_plan(args.result)
    check_matching(sc, plan, args.result)
    for path in save_figures(sc, plan, args.out):
        if not args.quiet:
            print(f"wrote {path}")
    return EXIT_OK


def cmd_animate(args: argparse.Namespace) -> int:
    check_writable(args.out, "-o")
    need_matplotlib()
    sc = load_scenario(args.scenario, args)
    plan = load_plan(args.result)
    check_matching(sc, plan, args.result)
    try:
        path = animate(sc, plan, args.out, fps=args.fps, speed=args.speed)
    except AnimationError as exc:
        raise InputError(str(exc)) from None
    if not args.quiet:
        print(f"wrote {path}")
    return EXIT_OK
