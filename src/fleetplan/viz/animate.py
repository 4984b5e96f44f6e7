"""Animate a plan: vehicle bodies (discs, or rectangles turned to the heading) moving along their
trajectories, written as GIF, MP4 or HTML.

The suffix picks the format. GIF and MP4 are rendered with matplotlib by blitting
(:mod:`fleetplan.viz.blit`): the static scene is drawn once, each frame only the moving artists
(:mod:`fleetplan.viz.artists`). The HTML page draws the plan in the browser from the
trajectory data (:mod:`fleetplan.viz.html`). All three show the same frames
(:mod:`fleetplan.viz.frames`): one every ``speed / fps`` simulated seconds, the last instant
always included; a pair too close (poses nearer than their required separation, or bodies
nearer than ``min_clearance``) flashes red.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from fleetplan.io.atomic import atomic_path
from fleetplan.model.result import Plan
from fleetplan.viz.artists import build_figure
from fleetplan.viz.blit import blitted_frames, write_gif, write_mp4
from fleetplan.viz.frames import (
    MAX_FRAMES,
    AnimationError,
    FrameState,
    fleet_states,
    frame_count,
    frame_times,
)
from fleetplan.viz.html import write_html

if TYPE_CHECKING:
    from fleetplan.model.scenario import Scenario

__all__ = ["FORMATS", "MAX_FRAMES", "AnimationError", "FrameState", "animate", "frame_count"]

FORMATS = (".gif", ".html", ".mp4")


def animate(
    scenario: Scenario,
    plan: Plan,
    path: str | os.PathLike[str],
    *,
    fps: float = 20,
    speed: float = 1.0,
    trail_s: float = 1.5,
    dpi: float = 100,
) -> Path:
    """Write an animation of ``plan`` to ``path``; the suffix picks the format.

    ``.gif`` (Pillow, always available), ``.mp4`` (needs ``ffmpeg`` on PATH) or ``.html`` (one
    self-contained page that draws the plan on a canvas, with play/pause, a time slider, a speed
    selector and a legend; works offline). ``fps`` frames per second of output, ``speed``
    simulated seconds per real second (the page's initial speed), ``trail_s`` the length of the
    fading trail in simulated seconds, ``dpi`` the pixel density of GIF and MP4.

    The file is written atomically: a temporary file in the same folder, then a rename.
    Raises :class:`AnimationError` for bad arguments, an unknown suffix, missing ffmpeg, or more
    than :data:`MAX_FRAMES` frames.
    """
    target = Path(path)
    suffix = _check_arguments(target, plan, fps=fps, speed=speed, trail_s=trail_s, dpi=dpi)
    states = fleet_states(scenario, plan, frame_times(plan, fps, speed))
    target.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".html":
        return write_html(scenario, plan, states, target, speed=speed, trail_s=trail_s)
    fig, artists = build_figure(scenario, plan, trail_s, dpi)
    frames = blitted_frames(fig, artists, [states[f] for f in range(len(states))])
    with atomic_path(target) as tmp:  # an interrupted run never leaves half an animation
        if suffix == ".gif":
            picks = sorted({0, len(states) // 2, len(states) - 1})
            samples = list(blitted_frames(fig, artists, [states[f] for f in picks]))
            write_gif(frames, tmp, fps, samples)
        else:
            width, height = fig.canvas.get_width_height()
            write_mp4(frames, tmp, fps, (width, height))
    return target


def _check_arguments(
    target: Path, plan: Plan, *, fps: float, speed: float, trail_s: float, dpi: float
) -> str:
    """Refuse what :func:`animate` cannot do before anything is drawn; returns the suffix."""
    from matplotlib import animation as mpl_animation

    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise AnimationError(
            f"path: unknown animation format {target.suffix or '(no suffix)'!r} in {str(target)!r}; "
            f"known: {', '.join(FORMATS)}"
        )
    if not (isinstance(trail_s, (int, float)) and math.isfinite(trail_s) and trail_s >= 0):
        raise AnimationError(f"trail_s: expected a finite time >= 0 s, got {trail_s!r}")
    if not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and dpi > 0):
        raise AnimationError(f"dpi: expected a finite number > 0, got {dpi!r}")
    n_frames = frame_count(plan, fps, speed)
    if n_frames > MAX_FRAMES:
        raise AnimationError(
            f"{n_frames} frames needed (makespan {plan.makespan:g} s at fps={fps:g}, "
            f"speed={speed:g}) but at most {MAX_FRAMES} are allowed; raise speed or lower fps"
        )
    if suffix == ".mp4" and not mpl_animation.writers.is_available("ffmpeg"):
        raise AnimationError(
            "writing .mp4 needs ffmpeg on PATH; install ffmpeg or write .gif/.html"
        )
    return suffix
