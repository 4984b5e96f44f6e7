"""Animate a plan: vehicles as discs moving along their trajectories, written as GIF, MP4 or HTML.

Simulated time advances ``speed / fps`` seconds per frame over ``[0, makespan]``, the last instant
always included. Positions and headings between samples are interpolated linearly in time. A pair
closer than its required separation ``scenario.separation(i, j)`` flashes red (both discs and a
red line between them).

Rendering uses a bare :class:`~matplotlib.figure.Figure` with its own Agg canvas, so it needs no
display and never touches the global matplotlib backend. Artists are created once and updated per
frame (``set_center``/``set_data``/``set_segments``) instead of redrawing the axes.
"""

from __future__ import annotations

import html
import math
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fleetplan.io.atomic import atomic_path
from fleetplan.model.result import Plan
from fleetplan.viz.draw import (
    Fleet,
    arrow_length,
    draw_environment,
    match_fleet,
    plan_title,
    pose_arrow,
    scene_extent,
    separation_matrix,
)

if TYPE_CHECKING:
    from matplotlib.animation import AbstractMovieWriter
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, FancyArrow
    from matplotlib.text import Text

    from fleetplan.model.scenario import Scenario

__all__ = ["FORMATS", "MAX_FRAMES", "AnimationError", "FrameState", "animate", "frame_count"]

FORMATS = (".gif", ".html", ".mp4")
MAX_FRAMES = 2000
FLASH = (0.85, 0.0, 0.0, 1.0)  # RGBA of a too-close vehicle and of the line joining the pair
FLASH_FACE = (0.85, 0.0, 0.0, 0.6)
POINT_MARKER_SIZE = 8.0  # points; used for vehicles of radius 0
TRAIL_ALPHA = 0.8  # opacity of the newest trail piece; older pieces fade linearly to 0
# HTML embeds every frame as base64; matplotlib drops frames beyond this size (MB) with only a
# warning, which would silently shorten the animation, so allow the size MAX_FRAMES can reach.
HTML_EMBED_LIMIT_MB = 4096.0


class AnimationError(ValueError):
    """An animation cannot be made with these arguments (bad fps, speed, suffix, missing ffmpeg,
    too many frames)."""


# --------------------------------------------------------------------------------------------
# time grid and fleet state (no drawing)


def _check_rate(fps: float, speed: float) -> float:
    """Validate ``fps`` and ``speed``; return the simulated seconds per frame."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise AnimationError(f"fps: expected a finite number > 0 (frames per second), got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise AnimationError(
            f"speed: expected a finite number > 0 (simulated seconds per real second), got {speed!r}"
        )
    return float(speed) / float(fps)


def _makespan(plan: Plan) -> float:
    makespan = float(plan.makespan)
    if not (math.isfinite(makespan) and makespan >= 0.0):
        raise AnimationError(f"plan.makespan: expected a finite time >= 0 s, got {plan.makespan!r}")
    return makespan


def frame_count(plan: Plan, fps: float, speed: float = 1.0) -> int:
    """Number of frames :func:`animate` draws: one every ``speed / fps`` simulated seconds from
    0 through ``plan.makespan``, plus the makespan itself when the step does not land on it."""
    step = _check_rate(fps, speed)
    makespan = _makespan(plan)
    # The relative tolerance keeps e.g. makespan 2.0, step 0.1 at 21 frames despite rounding.
    n_steps = math.floor(makespan / step + 1e-9)
    remainder = makespan - n_steps * step
    return n_steps + 1 + (1 if remainder > 1e-9 * max(1.0, makespan) else 0)


def _frame_times(plan: Plan, fps: float, speed: float) -> np.ndarray:
    """Frame instants (s), shape ``(F,)``, with ``F == frame_count(plan, fps, speed)``."""
    n = frame_count(plan, fps, speed)
    times = np.arange(n, dtype=float) * _check_rate(fps, speed)
    times[-1] = _makespan(plan)  # exactly the last instant, whether or not the step hit it
    return times


@dataclass(frozen=True)
class FrameState:
    """The fleet at one instant. Vehicle axis ``V`` follows ``plan.vehicles``.

    ``positions`` shape ``(V, 2)`` (m), ``headings`` shape ``(V,)`` (rad), ``too_close`` the pairs
    ``(k, l)``, ``k < l``, whose centre distance is below their required separation.
    """

    t: float
    positions: np.ndarray
    headings: np.ndarray
    too_close: frozenset[tuple[int, int]]


def _fleet_states(
    scenario: Scenario, plan: Plan, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, list[frozenset[tuple[int, int]]]]:
    """Interpolated fleet state at ``times`` (shape ``(F,)``).

    Returns ``positions`` ``(F, V, 2)``, ``headings`` ``(F, V)`` and per frame the too-close
    pairs ``(k, l)``, ``k < l``. Before the first and after the last sample a vehicle holds its
    pose.
    """
    times = np.asarray(times, dtype=float)
    n_v = len(plan.vehicles)
    positions = np.empty((times.size, n_v, 2))
    headings = np.empty((times.size, n_v))
    for k, traj in enumerate(plan.vehicles):
        s = traj.samples
        positions[:, k, 0] = np.interp(times, s.t, s.x)
        positions[:, k, 1] = np.interp(times, s.t, s.y)
        # Unwrap first so that interpolating across +-pi does not spin the vehicle round.
        headings[:, k] = np.interp(times, s.t, np.unwrap(np.asarray(s.heading, dtype=float)))
    required = separation_matrix(scenario, match_fleet(scenario, plan))
    return positions, headings, _too_close_pairs(positions, required)


def _too_close_pairs(
    positions: np.ndarray, required: np.ndarray, *, max_elements: int = 4_000_000
) -> list[frozenset[tuple[int, int]]]:
    """Per frame, the pairs closer than ``required`` ``(V, V)``; ``positions`` ``(F, V, 2)``.

    Frames are taken in chunks of about ``max_elements`` distances, so memory stays bounded for
    large fleets.
    """
    n_f, n_v = positions.shape[:2]
    # A tiny tolerance so a pair planned to touch exactly the separation does not flash on
    # interpolation round-off.
    limit = np.triu(required - 1e-9, k=1)  # lower triangle and diagonal: never too close
    pairs: list[set[tuple[int, int]]] = [set() for _ in range(n_f)]
    chunk = max(1, max_elements // max(1, n_v * n_v))
    for start in range(0, n_f, chunk):
        p = positions[start : start + chunk]
        distance = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)  # (c, V, V)
        for f, k, l in zip(*np.nonzero(distance < limit[None]), strict=True):
            pairs[start + int(f)].add((int(k), int(l)))
    return [frozenset(p) for p in pairs]


def _frame_state(scenario: Scenario, plan: Plan, t: float) -> FrameState:
    """The fleet state at time ``t`` (s), as one animation frame shows it."""
    positions, headings, too_close = _fleet_states(scenario, plan, np.array([float(t)]))
    return FrameState(float(t), positions[0], headings[0], too_close[0])


# --------------------------------------------------------------------------------------------
# artists


class _FleetArtists:
    """Everything that moves, created once on ``ax`` and updated in place by :meth:`update`.

    ``discs``, ``headings`` and ``trails`` follow ``plan.vehicles``; a vehicle of radius 0 is a
    marker (:class:`~matplotlib.lines.Line2D`) instead of a disc.
    """

    def __init__(self, ax: Axes, scenario: Scenario, plan: Plan, trail_s: float) -> None:
        from matplotlib.collections import LineCollection

        fleet = match_fleet(scenario, plan)
        self.plan = plan
        self.colors = fleet.colors
        self.radii = fleet.radii
        self.trail_s = float(trail_s)
        scene_arrow = arrow_length(scenario, plan)
        self.arrow_lengths = tuple(max(1.6 * r, 0.6 * scene_arrow) for r in fleet.radii)
        _draw_goals(ax, scenario, fleet, 0.6 * scene_arrow)
        self.trails: list[LineCollection] = []
        self.discs: list[Circle | Line2D] = []
        self.headings: list[FancyArrow] = []
        for traj, radius, length in zip(
            plan.vehicles, fleet.radii, self.arrow_lengths, strict=True
        ):
            trail = LineCollection([], linewidths=2.0, zorder=4)
            ax.add_collection(trail)
            self.trails.append(trail)
            x0, y0 = float(traj.samples.x[0]), float(traj.samples.y[0])
            self.discs.append(_vehicle_marker(ax, x0, y0, radius))
            self.headings.append(_heading_arrow(ax, x0, y0, length))
        self.pair_lines = LineCollection([], colors=[FLASH], linewidths=2.0, zorder=8)
        ax.add_collection(self.pair_lines)
        self.clock = _clock(ax)

    def update(self, state: FrameState) -> list[Artist]:
        """Move every artist to ``state``; returns the changed artists."""
        flashing = {k for pair in state.too_close for k in pair}
        for k, (disc, arrow, color) in enumerate(
            zip(self.discs, self.headings, self.colors, strict=True)
        ):
            x, y = (float(c) for c in state.positions[k])
            edge, face = (FLASH, FLASH_FACE) if k in flashing else (color, (*color[:3], 0.45))
            if self.radii[k] > 0.0:  # a Circle (see _vehicle_marker)
                disc.set_center((x, y))
                disc.set_edgecolor(edge)
                disc.set_facecolor(face)
            else:  # a Line2D marker
                disc.set_data([x], [y])
                disc.set_markeredgecolor(edge)
                disc.set_markerfacecolor(face)
            length = self.arrow_lengths[k]
            heading = float(state.headings[k])
            arrow.set_data(x=x, y=y, dx=length * math.cos(heading), dy=length * math.sin(heading))
            self._update_trail(k, state)
        self.pair_lines.set_segments([state.positions[[k, l]] for k, l in sorted(state.too_close)])
        self.clock.set_text(f"t = {state.t:.2f} s")
        return [*self.discs, *self.headings, *self.trails, self.pair_lines, self.clock]

    def _update_trail(self, k: int, state: FrameState) -> None:
        """The path of the last ``trail_s`` seconds, fading with age."""
        trail = self.trails[k]
        s = self.plan.vehicles[k].samples
        t_start = max(state.t - self.trail_s, float(s.t[0]))
        if self.trail_s <= 0.0 or state.t <= t_start:
            trail.set_segments([])
            return
        lo = int(np.searchsorted(s.t, t_start, side="right"))
        hi = int(np.searchsorted(s.t, state.t, side="left"))
        t_pts = np.concatenate([[t_start], s.t[lo:hi], [state.t]])
        pts = np.stack([np.interp(t_pts, s.t, s.x), np.interp(t_pts, s.t, s.y)], axis=-1)
        segments = np.stack([pts[:-1], pts[1:]], axis=1)  # (n, 2, 2)
        age = state.t - t_pts[1:]
        alpha = TRAIL_ALPHA * np.clip(1.0 - age / self.trail_s, 0.0, 1.0)
        colors = np.tile(np.asarray(self.colors[k], dtype=float), (len(segments), 1))
        colors[:, 3] = alpha
        trail.set_segments(list(segments))
        trail.set_color(colors)


def _draw_goals(ax: Axes, scenario: Scenario, fleet: Fleet, length: float) -> None:
    """The goal of every vehicle: a hollow arrow of ``length`` (m) and a dotted footprint (a
    hollow marker for radius 0); static, drawn once."""
    from matplotlib import patches as mpatches

    for idx, color, radius in zip(fleet.index, fleet.colors, fleet.radii, strict=True):
        goal = scenario.vehicles[idx].goal
        pose_arrow(ax, goal, length, color, hollow=True)
        if radius > 0.0:
            ax.add_patch(
                mpatches.Circle(
                    (float(goal[0]), float(goal[1])),
                    radius,
                    fill=False,
                    edgecolor=color,
                    linestyle=":",
                    linewidth=1.0,
                    zorder=3,
                )
            )
        else:
            ax.plot(
                [float(goal[0])],
                [float(goal[1])],
                marker="o",
                markersize=POINT_MARKER_SIZE,
                markerfacecolor="none",
                markeredgecolor=color,
                linestyle="none",
                zorder=3,
            )


def _vehicle_marker(ax: Axes, x: float, y: float, radius: float) -> Circle | Line2D:
    """A disc of ``radius`` (m) at ``(x, y)``; for radius 0 a marker of fixed screen size, which
    keeps a point vehicle visible."""
    from matplotlib import patches as mpatches

    if radius > 0.0:
        disc = mpatches.Circle((x, y), radius, linewidth=1.5, zorder=6)
        ax.add_patch(disc)
        return disc
    (marker,) = ax.plot(
        [x], [y], marker="o", markersize=POINT_MARKER_SIZE, linestyle="none", zorder=6
    )
    return marker


def _heading_arrow(ax: Axes, x: float, y: float, length: float) -> FancyArrow:
    """A black arrow of ``length`` (m) from ``(x, y)``, pointing east until the first update."""
    from matplotlib import patches as mpatches

    arrow = mpatches.FancyArrow(
        x,
        y,
        length,
        0.0,
        width=0.08 * length,
        head_width=0.35 * length,
        head_length=0.3 * length,
        length_includes_head=True,
        color="k",
        zorder=7,
    )
    ax.add_patch(arrow)
    return arrow


def _clock(ax: Axes) -> Text:
    """The simulated time, top left in axes coordinates."""
    return ax.text(
        0.02,
        0.97,
        "",
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=11,
        family="monospace",
        zorder=9,
        bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"},
    )


def _build_figure(
    scenario: Scenario, plan: Plan, trail_s: float, dpi: float
) -> tuple[Figure, _FleetArtists]:
    """Static scene (workspace, obstacles, goals) plus the moving artists, on an Agg figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    xmin, ymin, xmax, ymax = scene_extent(scenario, plan)
    width = 6.0
    height = float(np.clip(width * (ymax - ymin) / max(xmax - xmin, 1e-9), 3.0, 9.0))
    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_environment(ax, scenario)
    artists = _FleetArtists(ax, scenario, plan, trail_s)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan_title(scenario, plan), fontsize=10)
    # Lay out once, then freeze: constrained layout would otherwise be solved again on every
    # frame although nothing that affects it (titles, ticks, limits) changes.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig, artists


# --------------------------------------------------------------------------------------------
# public entry point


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
    self-contained page, frames embedded as base64, play/pause and a slider; works offline).
    ``fps`` frames per second of output, ``speed`` simulated seconds per real second, ``trail_s``
    the length of the fading trail in simulated seconds, ``dpi`` the pixel density.

    The file is written atomically: a temporary file in the same folder, then a rename.
    Raises :class:`AnimationError` for bad arguments, an unknown suffix, missing ffmpeg, or more
    than :data:`MAX_FRAMES` frames.
    """
    target = Path(path)
    suffix = _check_arguments(target, plan, fps=fps, speed=speed, trail_s=trail_s, dpi=dpi)
    times = _frame_times(plan, fps, speed)
    positions, headings, too_close = _fleet_states(scenario, plan, times)
    states = [
        FrameState(float(t), positions[i], headings[i], too_close[i]) for i, t in enumerate(times)
    ]
    fig, artists = _build_figure(scenario, plan, trail_s, dpi)
    target.parent.mkdir(parents=True, exist_ok=True)
    writer = _writer(suffix, fps)
    with atomic_path(target) as tmp:  # an interrupted run never leaves half an animation
        if suffix == ".html":
            with tempfile.TemporaryDirectory() as work:
                player = Path(work, "player.html")
                _render(writer, fig, artists, states, player, dpi)
                page = _html_page(scenario.name, player.read_text(encoding="utf-8"))
            tmp.write_text(page, encoding="utf-8")
        else:
            _render(writer, fig, artists, states, tmp, dpi)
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


def _writer(suffix: str, fps: float) -> AbstractMovieWriter:
    """The matplotlib movie writer of a format in :data:`FORMATS`."""
    from matplotlib import animation as mpl_animation

    if suffix == ".gif":
        return mpl_animation.PillowWriter(fps=fps)
    if suffix == ".mp4":
        return mpl_animation.FFMpegWriter(fps=fps)
    # What Animation.to_jshtml() uses, made directly so the embed limit can be raised:
    # beyond it matplotlib drops frames with only a warning.
    writer = mpl_animation.HTMLWriter(
        fps=fps, embed_frames=True, default_mode="once", embed_limit=HTML_EMBED_LIMIT_MB
    )
    writer.frame_format = "png"
    return writer


def _render(
    writer: AbstractMovieWriter,
    fig: Figure,
    artists: _FleetArtists,
    states: Sequence[FrameState],
    outfile: Path,
    dpi: float,
) -> None:
    """Draw every frame once and hand it to ``writer``.

    Driving the writer directly (rather than ``FuncAnimation.save``) costs one canvas draw per
    frame instead of two.
    """
    with writer.saving(fig, str(outfile), dpi):
        for state in states:
            artists.update(state)
            writer.grab_frame()


# matplotlib's player draws its button icons with Font Awesome from a CDN, which leaves blank
# buttons offline. The page drops that stylesheet and draws the same icons as text glyphs
# (U+FE0E asks for the text, not the emoji, form).
_PLAYER_ICONS_CSS = r"""
.fa { font-style: normal; font-family: sans-serif; display: inline-block; min-width: 1.4em; }
.fa-minus::before { content: "\2212"; }
.fa-plus::before { content: "+"; }
.fa-play::before { content: "\25B6\FE0E"; }
.fa-pause::before { content: "\275A\275A"; }
.fa-flip-horizontal { transform: scaleX(-1); }
.fa-step-forward::before { content: "\25B6\FE0E|"; }
.fa-step-backward::before { content: "|\25C0\FE0E"; }
.fa-fast-forward::before { content: "\25B6\FE0E\25B6\FE0E"; }
.fa-fast-backward::before { content: "\25C0\FE0E\25C0\FE0E"; }
"""
_REMOTE_STYLESHEET = re.compile(r"<link\b[^>]*\bhref=[\"']https?://[^>]*>", re.IGNORECASE)


def _html_page(title: str, player: str) -> str:
    """A minimal standalone HTML document around matplotlib's jshtml player, with nothing
    fetched from the network."""
    name = html.escape(title)
    body = _REMOTE_STYLESHEET.sub("", player)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{name}</title>\n<style>{_PLAYER_ICONS_CSS}</style>\n</head>\n"
        f"<body>\n<h1>{name}</h1>\n{body}\n</body>\n</html>\n"
    )
