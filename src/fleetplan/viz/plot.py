"""Figures of a plan: paths, speed, accelerations and pair separation (the paper's Figs. 5-8).

Every ``plot_*`` function draws on the axes it is given (``ax=``/``axes=``) or on new ones, and
returns them, so callers can compose figures. Only :mod:`fleetplan.viz` imports matplotlib (the
numeric core never does), and only inside the functions that draw, so importing this module is
cheap and works without matplotlib; the helpers shared with :mod:`fleetplan.viz.animate` are in
:mod:`fleetplan.viz.draw`.

:func:`save_figures` renders with matplotlib's Agg canvas attached to a bare
:class:`~matplotlib.figure.Figure`, so it needs no display, changes no global backend and leaves
no figures open in ``pyplot``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fleetplan.io.atomic import atomic_path
from fleetplan.model.result import Plan, VehicleTrajectory
from fleetplan.viz.draw import (
    Color,
    arrow_length,
    body_outline,
    draw_environment,
    match_fleet,
    plan_title,
    pose_arrow,
    scene_extent,
    separation_matrix,
    vehicle_colors,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from fleetplan.model.scenario import Scenario, Vehicle
    from fleetplan.model.vehicle import Footprint

__all__ = [
    "plan_title",
    "plot_accelerations",
    "plot_paths",
    "plot_separation",
    "plot_speed",
    "save_figures",
    "vehicle_colors",
]

FIGURE_DPI = 120
MAX_LEGEND_ENTRIES = 12  # beyond this a legend covers the data; vehicle ids label the paths
MAX_PAIR_LINES = 45  # every pair of ten vehicles; a larger fleet shows only its closest pairs


def _limit_lines(
    ax: Axes, values: Sequence[float], colors: Sequence[Color], name: str, *, both_signs: bool
) -> None:
    """Draw a limit once if every vehicle shares it, else once per vehicle in its colour."""
    finite = [float(v) for v in values if v is not None and np.isfinite(v)]
    if not finite:
        return
    signs = (1.0, -1.0) if both_signs else (1.0,)
    if np.allclose(finite, finite[0]):
        for s in signs:
            ax.axhline(
                s * finite[0],
                color="k",
                linestyle="--",
                linewidth=1.0,
                label=f"\u00b1{name}" if both_signs and s > 0 else (name if s > 0 else None),
            )
        return
    for value, color in zip(values, colors, strict=True):
        if value is None or not np.isfinite(value):
            continue
        for s in signs:
            ax.axhline(s * float(value), color=color, linestyle="--", linewidth=0.9)


def _new_axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt  # only when the caller wants a new interactive figure

    _, new_ax = plt.subplots()
    return new_ax


# --------------------------------------------------------------------------------------------
# the four figures


def plot_paths(scenario: Scenario, plan: Plan, ax: Axes | None = None) -> Axes:
    """Vehicle paths over the workspace (Fig. 5 of the paper).

    Draws per vehicle the sampled path (one line, labelled with the id), the Bezier control
    polygons of its ``segments`` faintly (one line), start pose as a filled arrow and goal pose as
    a hollow arrow, the vehicle's body at both ends (its disc, or its rectangle turned to the
    pose's heading), and an id label at the start. Obstacles are
    filled with their inflated outline dashed, the workspace is a rectangle, violations are red
    crosses, and the aspect is equal.
    """
    ax = _new_axes(ax)
    fleet = match_fleet(scenario, plan)
    draw_environment(ax, scenario)
    length = arrow_length(scenario, plan)
    for traj, idx, color, radius, footprint in zip(
        fleet.trajectories, fleet.index, fleet.colors, fleet.radii, fleet.footprints, strict=True
    ):
        body = radius if footprint is None else footprint
        _draw_vehicle_path(ax, traj, scenario.vehicles[idx], color, body, length)
    if plan.violations:
        where = np.array([v.position for v in plan.violations], dtype=float)
        ax.scatter(
            where[:, 0], where[:, 1], marker="x", color="red", s=40, zorder=7, label="violation"
        )
    xmin, ymin, xmax, ymax = scene_extent(scenario, plan)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan_title(scenario, plan))
    _legend(ax, len(plan.vehicles))
    return ax


def _draw_vehicle_path(
    ax: Axes,
    traj: VehicleTrajectory,
    vehicle: Vehicle,
    color: Color,
    body: float | Footprint,
    length: float,
) -> None:
    """One vehicle of :func:`plot_paths`: path, control polygons, end poses, bodies (``body``: a
    disc radius or a footprint), id."""

    ax.plot(traj.samples.x, traj.samples.y, color=color, linewidth=1.8, label=traj.id, zorder=4)
    polygons = _control_polygons(traj.segments)
    if polygons.size:
        ax.plot(
            polygons[:, 0],
            polygons[:, 1],
            color=color,
            alpha=0.35,
            linewidth=0.7,
            linestyle=":",
            marker=".",
            markersize=3,
            zorder=3,
        )
    pose_arrow(ax, vehicle.start, length, color, hollow=False)
    pose_arrow(ax, vehicle.goal, length, color, hollow=True)
    for pose, style in ((vehicle.start, "-"), (vehicle.goal, ":")):
        _end_body(ax, body, pose, color, style)
    ax.annotate(
        traj.id,
        (float(vehicle.start[0]), float(vehicle.start[1])),
        xytext=(4, 4),
        textcoords="offset points",
        color=color,
        fontsize=9,
        fontweight="bold",
        zorder=6,
    )


def _end_body(
    ax: Axes, body: float | Footprint, pose: Sequence[float], color: Color, style: str
) -> None:
    """The outline of a body at an end ``pose``: its rectangle, or its disc (none for radius 0)."""
    from matplotlib import patches as mpatches

    outline = {"fill": False, "edgecolor": color, "linestyle": style, "linewidth": 0.9, "zorder": 4}
    if not isinstance(body, (int, float)):
        body_outline(ax, body, pose, **outline)
    elif body > 0.0:
        ax.add_patch(mpatches.Circle((float(pose[0]), float(pose[1])), float(body), **outline))


def _control_polygons(segments: np.ndarray) -> np.ndarray:
    """All control polygons of a path in one ``(n_pieces * 5, 2)`` array, NaN rows separating the
    pieces, so a single line draws them."""
    seg = np.asarray(segments, dtype=float).reshape(-1, 4, 2)
    if seg.size == 0:
        return np.empty((0, 2))
    gap = np.full((seg.shape[0], 1, 2), np.nan)
    return np.concatenate([seg, gap], axis=1).reshape(-1, 2)


def plot_speed(scenario: Scenario, plan: Plan, ax: Axes | None = None) -> Axes:
    """Speed ``|v|`` (m/s) over time, one line per vehicle, and ``v_max`` dashed (Fig. 6)."""
    ax = _new_axes(ax)
    fleet = match_fleet(scenario, plan)
    for traj, color in zip(fleet.trajectories, fleet.colors, strict=True):
        ax.plot(traj.samples.t, np.abs(traj.samples.v), color=color, label=traj.id)
    _limit_lines(
        ax,
        [scenario.vehicle_limits(i).v_max for i in fleet.index],
        fleet.colors,
        "v_max",
        both_signs=False,
    )
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|v| (m/s)")
    ax.set_title("Speed")
    ax.set_xlim(0.0, max(plan.makespan, 1e-9))
    _legend(ax, len(plan.vehicles))
    ax.grid(True, alpha=0.3)
    return ax


def plot_accelerations(
    scenario: Scenario, plan: Plan, axes: Sequence[Axes] | None = None
) -> tuple[Axes, Axes]:
    """Tangential ``a_t`` and radial ``a_r`` acceleration (m/s^2) over time on two axes, with
    their ``+-`` limits dashed (Fig. 7). Returns ``(ax_tangential, ax_radial)``."""
    if axes is None:
        import matplotlib.pyplot as plt

        _, new_axes = plt.subplots(2, 1, sharex=True)
        ax_t, ax_r = new_axes
    else:
        if len(axes) != 2:
            raise ValueError(f"axes: expected 2 axes (tangential, radial), got {len(axes)}")
        ax_t, ax_r = axes
    fleet = match_fleet(scenario, plan)
    limits = [scenario.vehicle_limits(i) for i in fleet.index]
    for traj, color in zip(fleet.trajectories, fleet.colors, strict=True):
        ax_t.plot(traj.samples.t, traj.samples.a_t, color=color, label=traj.id)
        ax_r.plot(traj.samples.t, traj.samples.a_r, color=color, label=traj.id)
    _limit_lines(ax_t, [lim.a_t_max for lim in limits], fleet.colors, "a_t_max", both_signs=True)
    _limit_lines(ax_r, [lim.a_r_max for lim in limits], fleet.colors, "a_r_max", both_signs=True)
    ellipse = any(bool(lim.friction_ellipse) for lim in limits)
    # With the friction ellipse the two limits couple: the +-lines alone do not bound a point.
    note = " (friction ellipse on)" if ellipse else ""
    ax_t.set_title("Tangential acceleration" + note)
    ax_r.set_title("Radial acceleration")
    ax_t.set_ylabel("a_t (m/s\u00b2)")
    ax_r.set_ylabel("a_r (m/s\u00b2)")
    ax_r.set_xlabel("t (s)")
    for ax in (ax_t, ax_r):
        ax.set_xlim(0.0, max(plan.makespan, 1e-9))
        ax.grid(True, alpha=0.3)
    _legend(ax_t, len(plan.vehicles))
    return ax_t, ax_r


def _positions_on_grid(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """``(t, positions)``: the plan's time grid ``(K,)`` and every vehicle on it ``(V, K, 2)``.

    The result format promises one shared grid; interpolating anyway keeps a hand-made plan
    with differing grids correct.
    """
    t = max((np.asarray(v.samples.t, dtype=float) for v in plan.vehicles), key=len)
    positions = np.stack(
        [
            np.stack(
                [np.interp(t, v.samples.t, v.samples.x), np.interp(t, v.samples.t, v.samples.y)], -1
            )
            for v in plan.vehicles
        ]
    )
    return t, positions


def _closest_pairs(
    positions: np.ndarray, required: np.ndarray, n_keep: int, *, max_elements: int = 2_000_000
) -> tuple[list[tuple[int, int]], np.ndarray]:
    """The ``n_keep`` pairs ``(k, l)``, ``k < l``, that come closest to their required
    separation (smallest ``min_t distance - required``), and the distance of the closest pair at
    every instant, shape ``(K,)``.

    ``positions`` ``(V, K, 2)``, ``required`` ``(V, V)``. Works through time in chunks of about
    ``max_elements`` distances, so a large fleet needs ``O(V^2)`` memory, not ``O(V^2 K)``.
    """
    n_v, n_t = positions.shape[:2]
    margin = np.full((n_v, n_v), np.inf)
    envelope = np.empty(n_t)
    self_pair = np.where(np.eye(n_v, dtype=bool), np.inf, 0.0)[:, :, None]
    chunk = max(1, max_elements // (n_v * n_v))
    for start in range(0, n_t, chunk):
        p = positions[:, start : start + chunk]  # (V, c, 2)
        d = np.linalg.norm(p[:, None] - p[None, :], axis=-1) + self_pair  # (V, V, c)
        margin = np.minimum(margin, (d - required[:, :, None]).min(axis=-1))
        envelope[start : start + chunk] = d.min(axis=(0, 1))
    k_idx, l_idx = np.triu_indices(n_v, k=1)
    order = np.argsort(margin[k_idx, l_idx], kind="stable")[:n_keep]
    keep = sorted(zip(k_idx[order].tolist(), l_idx[order].tolist(), strict=True))
    return keep, envelope


def plot_separation(scenario: Scenario, plan: Plan, ax: Axes | None = None) -> Axes:
    """Centre distance (m) of vehicle pairs over time and the required separation dashed: once
    if the drawn pairs share it, else once per pair in its colour (Fig. 8).

    Up to :data:`MAX_PAIR_LINES` pairs every pair gets a line. A larger fleet shows the
    ``MAX_PAIR_LINES`` pairs that come closest to their limit, plus one black line: the
    distance of the closest of all pairs at each instant.
    """
    ax = _new_axes(ax)
    fleet = match_fleet(scenario, plan)
    n_v = len(plan.vehicles)
    n_pairs = n_v * (n_v - 1) // 2
    required = separation_matrix(scenario, fleet)
    pairs: list[tuple[int, int]] = []
    if n_pairs:
        t, positions = _positions_on_grid(plan)
        if n_pairs <= MAX_PAIR_LINES:
            k_idx, l_idx = np.triu_indices(n_v, k=1)
            pairs = list(zip(k_idx.tolist(), l_idx.tolist(), strict=True))
        else:
            pairs, envelope = _closest_pairs(positions, required, MAX_PAIR_LINES)
            ax.plot(t, envelope, color="k", linewidth=1.6, label=f"closest of {n_pairs} pairs")
        pair_colors = vehicle_colors(len(pairs))
        for (k, l), color in zip(pairs, pair_colors, strict=True):
            distance = np.linalg.norm(positions[k] - positions[l], axis=-1)
            ax.plot(
                t, distance, color=color, label=f"{plan.vehicles[k].id}\u2013{plan.vehicles[l].id}"
            )
        limits = [float(required[k, l]) for k, l in pairs]
        if np.allclose(limits, limits[0]):
            ax.axhline(
                limits[0], color="red", linestyle="--", linewidth=1.0, label="min separation"
            )
        else:
            for value, color in zip(limits, pair_colors, strict=True):
                ax.axhline(value, color=color, linestyle="--", linewidth=0.9)
    shown = "" if n_pairs <= MAX_PAIR_LINES else f"; {len(pairs)} closest of {n_pairs} pairs shown"
    ax.set_xlabel("t (s)")
    ax.set_ylabel("centre distance (m)")
    ax.set_title(f"Pair separation (closest {plan.min_separation:.3g} m{shown})")
    ax.set_xlim(0.0, max(plan.makespan, 1e-9))
    ax.set_ylim(bottom=0.0)
    _legend(ax, len(pairs))
    ax.grid(True, alpha=0.3)
    return ax


def _legend(ax: Axes, n_entries: int) -> None:
    """A legend, unless there are so many entries that it would hide the plot."""
    if 0 < n_entries <= MAX_LEGEND_ENTRIES:
        ax.legend(loc="best", fontsize=8)


# --------------------------------------------------------------------------------------------
# files


def _agg_figure(figsize: tuple[float, float]) -> Figure:
    """A figure with its own Agg canvas: renders headless, not tracked by pyplot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save_atomic(fig: Figure, target: Path, dpi: int) -> Path:
    """Save a PNG so readers see the old file or the complete new one, never half of it."""
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return target


def save_figures(
    scenario: Scenario, plan: Plan, out_dir: str | os.PathLike[str], *, dpi: int = FIGURE_DPI
) -> list[Path]:
    """Write ``paths.png``, ``speed.png``, ``accelerations.png``, ``separation.png`` and
    ``overview.png`` (all four in one figure) into ``out_dir``, atomically; returns their paths
    in that order."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    title = plan_title(scenario, plan)
    written: list[Path] = []
    for name, draw, figsize in FIGURES:
        fig = _agg_figure(figsize)
        draw(fig, scenario, plan, title)
        written.append(_save_atomic(fig, out / name, dpi))
    return written


def _paths_figure(fig: Figure, scenario: Scenario, plan: Plan, title: str) -> None:
    plot_paths(scenario, plan, ax=fig.add_subplot())  # the axes title is the plan title


def _speed_figure(fig: Figure, scenario: Scenario, plan: Plan, title: str) -> None:
    plot_speed(scenario, plan, ax=fig.add_subplot())
    fig.suptitle(title)


def _accelerations_figure(fig: Figure, scenario: Scenario, plan: Plan, title: str) -> None:
    plot_accelerations(scenario, plan, axes=fig.subplots(2, 1, sharex=True))
    fig.suptitle(title)


def _separation_figure(fig: Figure, scenario: Scenario, plan: Plan, title: str) -> None:
    plot_separation(scenario, plan, ax=fig.add_subplot())
    fig.suptitle(title)


def _overview_figure(fig: Figure, scenario: Scenario, plan: Plan, title: str) -> None:
    """Paths on the left, speed, accelerations and separation stacked on the right."""
    grid = fig.add_gridspec(4, 2, width_ratios=(1.15, 1.0))
    ax_paths = fig.add_subplot(grid[:, 0])
    ax_speed = fig.add_subplot(grid[0, 1])
    ax_t = fig.add_subplot(grid[1, 1], sharex=ax_speed)
    ax_r = fig.add_subplot(grid[2, 1], sharex=ax_speed)
    ax_sep = fig.add_subplot(grid[3, 1], sharex=ax_speed)
    plot_paths(scenario, plan, ax=ax_paths)
    ax_paths.set_title("Paths")
    plot_speed(scenario, plan, ax=ax_speed)
    plot_accelerations(scenario, plan, axes=(ax_t, ax_r))
    plot_separation(scenario, plan, ax=ax_sep)
    for ax in (ax_speed, ax_t, ax_r):
        ax.set_xlabel("")
    fig.suptitle(title)


#: ``(file name, drawing, figure size in inches)`` of every file :func:`save_figures` writes.
FIGURES: tuple[
    tuple[str, Callable[[Figure, Scenario, Plan, str], None], tuple[float, float]], ...
] = (
    ("paths.png", _paths_figure, (7.0, 7.0)),
    ("speed.png", _speed_figure, (7.0, 4.0)),
    ("accelerations.png", _accelerations_figure, (7.0, 6.0)),
    ("separation.png", _separation_figure, (7.0, 4.0)),
    ("overview.png", _overview_figure, (14.0, 9.0)),
)
