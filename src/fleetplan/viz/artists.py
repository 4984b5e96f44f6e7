"""What a GIF or MP4 frame shows, as matplotlib artists: the static scene (map, workspace,
obstacles, start and goal markers, legend) drawn once, and the moving fleet (bodies: discs, or
rectangles turned to the sample heading; headings, id labels, fading trails, red too-close
lines, the clock) created once and updated in place.

The moving artists are marked *animated*: a full canvas draw leaves them out, so that draw is
the background a blitted frame restores before drawing only them (:mod:`fleetplan.viz.blit`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from fleetplan.model.result import Plan
from fleetplan.viz.draw import (
    Color,
    Fleet,
    arrow_length,
    body_arrow_length,
    body_corners,
    body_outline,
    draw_environment,
    match_fleet,
    plan_title,
    pose_arrow,
    scene_extent,
)
from fleetplan.viz.frames import FrameState

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, FancyArrow
    from matplotlib.patches import Polygon as PolygonPatch
    from matplotlib.text import Text

    from fleetplan.model.scenario import Scenario
    from fleetplan.model.vehicle import Footprint

__all__ = [
    "FLASH",
    "FLASH_FACE",
    "MAX_LEGEND_VEHICLES",
    "POINT_MARKER_SIZE",
    "TRAIL_ALPHA",
    "TRAIL_PIECES",
    "FleetArtists",
    "build_figure",
]

FLASH = (0.85, 0.0, 0.0, 1.0)  # RGBA of a too-close vehicle and of the line joining the pair
FLASH_FACE = (0.85, 0.0, 0.0, 0.6)
POINT_MARKER_SIZE = 8.0  # points; used for vehicles of radius 0
TRAIL_ALPHA = 0.8  # opacity of the newest trail piece; older pieces fade linearly to 0
TRAIL_PIECES = 30  # line pieces per trail
MAX_LEGEND_VEHICLES = 12  # beyond this the legend would be taller than the figure


class FleetArtists:
    """Everything that moves, created once on ``ax`` and updated in place by :meth:`update`.

    ``discs`` (the bodies), ``headings``, ``labels`` and ``trails`` follow ``plan.vehicles``; a
    rectangle vehicle's body is a polygon (:class:`~matplotlib.patches.Polygon`) at its pose and
    heading, a disc vehicle's a circle, one of radius 0 a marker
    (:class:`~matplotlib.lines.Line2D`). :attr:`moving` lists every one of them (all marked
    animated), in drawing order.
    """

    def __init__(self, ax: Axes, scenario: Scenario, plan: Plan, trail_s: float) -> None:
        from matplotlib.collections import LineCollection

        fleet = match_fleet(scenario, plan)
        self.plan = plan
        self.colors = fleet.colors
        self.radii = fleet.radii
        self.footprints = fleet.footprints
        self.trail_s = float(trail_s)
        scene_arrow = arrow_length(scenario, plan)
        self.arrow_lengths = tuple(
            body_arrow_length(fp, r, 0.6 * scene_arrow)
            for fp, r in zip(fleet.footprints, fleet.radii, strict=True)
        )
        _draw_ends(ax, scenario, fleet, 0.6 * scene_arrow)
        self.trails: list[LineCollection] = []
        self.discs: list[Circle | Line2D | PolygonPatch] = []
        self.headings: list[FancyArrow] = []
        self.labels: list[Text] = []
        for k, (traj, length, color) in enumerate(
            zip(plan.vehicles, self.arrow_lengths, fleet.colors, strict=True)
        ):
            trail = LineCollection([], linewidths=2.0, zorder=4)
            ax.add_collection(trail)
            self.trails.append(trail)
            s = traj.samples
            x0, y0 = float(s.x[0]), float(s.y[0])
            pose = (x0, y0, float(s.heading[0]))
            self.discs.append(_vehicle_marker(ax, pose, fleet.radii[k], fleet.footprints[k]))
            self.headings.append(_heading_arrow(ax, x0, y0, length))
            self.labels.append(_id_label(ax, traj.id, x0, y0, color))
        self.pair_lines = LineCollection([], colors=[FLASH], linewidths=2.0, zorder=8)
        ax.add_collection(self.pair_lines)
        self.clock = _clock(ax)
        self.moving: list[Artist] = sorted(
            [*self.trails, *self.discs, *self.headings, self.pair_lines, *self.labels, self.clock],
            key=lambda a: a.get_zorder(),
        )
        for artist in self.moving:
            artist.set_animated(True)

    def update(self, state: FrameState) -> list[Artist]:
        """Move every artist to ``state``; returns :attr:`moving`."""
        flashing = {k for pair in state.too_close for k in pair}
        for k, (disc, arrow, color) in enumerate(
            zip(self.discs, self.headings, self.colors, strict=True)
        ):
            x, y = (float(c) for c in state.positions[k])
            edge, face = (FLASH, FLASH_FACE) if k in flashing else (color, (*color[:3], 0.45))
            heading = float(state.headings[k])
            footprint = self.footprints[k]
            if footprint is not None:  # a Polygon (see _vehicle_marker)
                disc.set_xy(body_corners(footprint, (x, y, heading)))
            elif self.radii[k] > 0.0:  # a Circle
                disc.set_center((x, y))
            else:  # a Line2D marker
                disc.set_data([x], [y])
                disc.set_markeredgecolor(edge)
                disc.set_markerfacecolor(face)
            if footprint is not None or self.radii[k] > 0.0:
                disc.set_edgecolor(edge)
                disc.set_facecolor(face)
            length = self.arrow_lengths[k]
            arrow.set_data(x=x, y=y, dx=length * math.cos(heading), dy=length * math.sin(heading))
            self.labels[k].set_position((x, y))
            self._update_trail(k, state)
        self.pair_lines.set_segments([state.positions[[k, l]] for k, l in sorted(state.too_close)])
        self.clock.set_text(f"t = {state.t:.2f} s")
        return self.moving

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
        # At most TRAIL_PIECES pieces: a finer trail looks the same and costs a path each.
        stride = max(1, -(-(hi - lo) // TRAIL_PIECES))
        t_pts = np.concatenate([[t_start], s.t[lo:hi:stride], [state.t]])
        pts = np.stack([np.interp(t_pts, s.t, s.x), np.interp(t_pts, s.t, s.y)], axis=-1)
        segments = np.stack([pts[:-1], pts[1:]], axis=1)  # (n, 2, 2)
        age = state.t - t_pts[1:]
        alpha = TRAIL_ALPHA * np.clip(1.0 - age / self.trail_s, 0.0, 1.0)
        colors = np.tile(np.asarray(self.colors[k], dtype=float), (len(segments), 1))
        colors[:, 3] = alpha
        trail.set_segments(list(segments))
        trail.set_color(colors)


def _draw_ends(ax: Axes, scenario: Scenario, fleet: Fleet, length: float) -> None:
    """Every vehicle's start (a small filled square) and goal (a hollow arrow of ``length`` (m)
    and a dotted body outline, or a hollow marker for radius 0); static, drawn once."""
    from matplotlib import patches as mpatches

    for idx, color, radius, footprint in zip(
        fleet.index, fleet.colors, fleet.radii, fleet.footprints, strict=True
    ):
        start, goal = scenario.vehicles[idx].start, scenario.vehicles[idx].goal
        ax.plot(
            [float(start[0])], [float(start[1])], marker="s", markersize=5, color=color, zorder=3
        )
        pose_arrow(ax, goal, length, color, hollow=True)
        if footprint is not None:
            body_outline(
                ax,
                footprint,
                goal,
                fill=False,
                edgecolor=color,
                linestyle=":",
                linewidth=1.0,
                zorder=3,
            )
        elif radius > 0.0:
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


def _vehicle_marker(
    ax: Axes, pose: tuple[float, float, float], radius: float, footprint: Footprint | None
) -> Circle | Line2D | PolygonPatch:
    """The body at ``pose`` ``(x, y, heading)``: the rectangle ``footprint`` turned to the
    heading, else a disc of ``radius`` (m); for radius 0 a marker of fixed screen size, which
    keeps a point vehicle visible."""
    from matplotlib import patches as mpatches

    x, y = pose[0], pose[1]
    if footprint is not None:
        return body_outline(ax, footprint, pose, linewidth=1.5, zorder=6)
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


def _id_label(ax: Axes, vehicle_id: str, x: float, y: float, color: Color) -> Text:
    """The vehicle's id beside it, 7 points up and right of its centre, so it never covers the
    disc. A plain text with an offset transform, not an annotation: an annotation checks on
    every draw whether its point lies in the axes, which costs more than drawing the text."""
    from matplotlib.transforms import ScaledTranslation

    offset = ScaledTranslation(7 / 72, 7 / 72, ax.figure.dpi_scale_trans)
    return ax.text(
        x,
        y,
        vehicle_id,
        transform=ax.transData + offset,
        color=color,
        fontsize=8,
        fontweight="bold",
        zorder=9,
    )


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


def _legend(ax: Axes, fleet: Fleet, ids: list[str]) -> None:
    """Vehicle colours by id (the first :data:`MAX_LEGEND_VEHICLES`), the start and goal
    markers and the environment, outside the axes on the right so it never hides the fleet."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], marker="o", linestyle="none", color=c, label=i)
        for i, c in zip(ids[:MAX_LEGEND_VEHICLES], fleet.colors, strict=False)
    ]
    if len(ids) > MAX_LEGEND_VEHICLES:
        handles.append(Line2D([], [], linestyle="none", label=f"+{len(ids) - MAX_LEGEND_VEHICLES}"))
    handles += [
        Line2D([], [], marker="s", markersize=5, linestyle="none", color="0.3", label="start"),
        Line2D([], [], marker=">", linestyle="none", mfc="none", color="0.3", label="goal"),
        Line2D([], [], color=FLASH, linewidth=2.0, label="too close"),
    ]
    static, labels = ax.get_legend_handles_labels()
    ax.legend(
        handles=handles + static,
        labels=[h.get_label() for h in handles] + labels,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        fontsize=8,
        borderaxespad=0.0,
    )


def build_figure(
    scenario: Scenario, plan: Plan, trail_s: float, dpi: float
) -> tuple[Figure, FleetArtists]:
    """Static scene (map, workspace, obstacles, ends, legend) plus the moving artists, on an
    Agg figure laid out once."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    xmin, ymin, xmax, ymax = scene_extent(scenario, plan)
    width = 7.5  # 6 in of scene and the legend beside it
    height = float(np.clip(6.0 * (ymax - ymin) / max(xmax - xmin, 1e-9), 3.0, 9.0))
    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_environment(ax, scenario)
    artists = FleetArtists(ax, scenario, plan, trail_s)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan_title(scenario, plan), fontsize=10)
    _legend(ax, match_fleet(scenario, plan), [t.id for t in plan.vehicles])
    # Lay out once, then freeze: constrained layout would otherwise be solved again on every
    # frame although nothing that affects it (titles, ticks, limits) changes.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig, artists
