"""Figures of a plan: paths, speed, accelerations and pair separation (the paper's Figs. 5-8).

Every ``plot_*`` function draws on the axes it is given (``ax=``/``axes=``) or on new ones, and
returns them, so callers can compose figures. This module and :mod:`fleetplan.viz.animate` are the only
places that import matplotlib; the numeric core never does.

:func:`save_figures` renders with matplotlib's Agg canvas attached to a bare
:class:`~matplotlib.figure.Figure`, so it needs no display, changes no global backend and leaves
no figures open in ``pyplot``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib import colormaps
from matplotlib import patches as mpatches
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fleetplan.model.result import Plan, VehicleTrajectory

if TYPE_CHECKING:
    from fleetplan.model.scenario import Scenario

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
OBSTACLE_FACE = "0.55"
INFLATED_EDGE = "0.35"
Color = tuple[float, float, float, float]


# --------------------------------------------------------------------------------------------
# shared helpers (also used by fleetplan.viz.animate)


@dataclass(frozen=True)
class _Fleet:
    """The plan's vehicles matched to the scenario's: ``index[k]`` is the scenario index of
    ``plan.vehicles[k]``; colours and limits follow the scenario index so they stay the same in
    every figure, whatever order the plan lists its vehicles in."""

    trajectories: tuple[VehicleTrajectory, ...]
    index: tuple[int, ...]
    colors: tuple[Color, ...]
    radii: tuple[float, ...]


def vehicle_colors(n: int) -> list[Color]:
    """``n`` RGBA colours, one per vehicle: tab10 for up to 10 vehicles, tab20 beyond, cycling."""
    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    k = cmap.N
    return [tuple(float(c) for c in cmap(i % k)) for i in range(n)]  # type: ignore[misc]


def _fleet(scenario: Scenario, plan: Plan) -> _Fleet:
    """Match plan trajectories to scenario vehicles by id; an unknown id is an error."""
    ids = [v.id for v in scenario.vehicles]
    colors = vehicle_colors(len(ids))
    index: list[int] = []
    for traj in plan.vehicles:
        if traj.id not in ids:
            raise ValueError(
                f"plan vehicle {traj.id!r} is not in scenario {scenario.name!r} "
                f"(vehicles: {', '.join(ids)})"
            )
        index.append(ids.index(traj.id))
    return _Fleet(
        trajectories=tuple(plan.vehicles),
        index=tuple(index),
        colors=tuple(colors[i] for i in index),
        radii=tuple(float(scenario.vehicles[i].radius) for i in index),
    )


def plan_title(scenario: Scenario, plan: Plan) -> str:
    """``"<name> - makespan 2.41 s - feasible"`` (or ``INFEASIBLE``)."""
    status = "feasible" if plan.feasible else "INFEASIBLE"
    return f"{scenario.name} \u2014 makespan {plan.makespan:.2f} s \u2014 {status}"


def _max_radius(scenario: Scenario) -> float:
    return max((float(v.radius) for v in scenario.vehicles), default=0.0)


def _scene_extent(scenario: Scenario, plan: Plan) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` to show: the workspace if there is one, else everything drawn."""
    if scenario.workspace is not None:
        xmin, ymin, xmax, ymax = (float(c) for c in scenario.workspace)
    else:
        xs: list[np.ndarray] = []
        ys: list[np.ndarray] = []
        for traj in plan.vehicles:
            xs.append(np.asarray(traj.samples.x, dtype=float))
            ys.append(np.asarray(traj.samples.y, dtype=float))
        for vehicle in scenario.vehicles:
            xs.append(np.array([vehicle.start[0], vehicle.goal[0]], dtype=float))
            ys.append(np.array([vehicle.start[1], vehicle.goal[1]], dtype=float))
        for obstacle in scenario.obstacles:
            bx0, by0, bx1, by1 = obstacle.shapely().bounds
            xs.append(np.array([bx0, bx1]))
            ys.append(np.array([by0, by1]))
        x = np.concatenate(xs) if xs else np.zeros(1)
        y = np.concatenate(ys) if ys else np.zeros(1)
        xmin, xmax = float(np.nanmin(x)), float(np.nanmax(x))
        ymin, ymax = float(np.nanmin(y)), float(np.nanmax(y))
    # Margin so discs and arrows at the border stay visible.
    pad = max(0.05 * max(xmax - xmin, ymax - ymin), 2.0 * _max_radius(scenario), 0.5)
    return xmin - pad, ymin - pad, xmax + pad, ymax + pad


def _arrow_length(scenario: Scenario, plan: Plan) -> float:
    """Heading arrows scale with the scene so they read at any size."""
    xmin, ymin, xmax, ymax = _scene_extent(scenario, plan)
    return 0.06 * max(xmax - xmin, ymax - ymin)


def _draw_environment(ax: Axes, scenario: Scenario) -> None:
    """Workspace rectangle, obstacles filled, and their outlines inflated by the largest vehicle
    radius (the region a vehicle centre must avoid) dashed."""
    if scenario.workspace is not None:
        xmin, ymin, xmax, ymax = (float(c) for c in scenario.workspace)
        ax.add_patch(
            mpatches.Rectangle(
                (xmin, ymin),
                xmax - xmin,
                ymax - ymin,
                fill=False,
                edgecolor="0.2",
                linewidth=1.2,
                label="workspace",
                zorder=1,
            )
        )
    inflate = _max_radius(scenario)
    for k, obstacle in enumerate(scenario.obstacles):
        label = "obstacle" if k == 0 else None
        geometry = obstacle.shapely()
        if hasattr(obstacle, "center") and hasattr(obstacle, "radius"):
            # Draw circles exactly rather than as shapely's polygon approximation.
            ax.add_patch(
                mpatches.Circle(
                    tuple(float(c) for c in obstacle.center),
                    float(obstacle.radius),
                    facecolor=OBSTACLE_FACE,
                    edgecolor="0.3",
                    label=label,
                    zorder=2,
                )
            )
        else:
            for exterior in _exteriors(geometry):
                ax.add_patch(
                    mpatches.Polygon(
                        exterior,
                        closed=True,
                        facecolor=OBSTACLE_FACE,
                        edgecolor="0.3",
                        label=label,
                        zorder=2,
                    )
                )
                label = None
        if inflate > 0.0:
            for n, exterior in enumerate(_exteriors(geometry.buffer(inflate))):
                ax.add_patch(
                    mpatches.Polygon(
                        exterior,
                        closed=True,
                        fill=False,
                        edgecolor=INFLATED_EDGE,
                        linestyle="--",
                        linewidth=0.9,
                        zorder=2,
                        label=f"inflated by {inflate:g} m" if k == 0 and n == 0 else None,
                    )
                )


def _exteriors(geometry: Any) -> list[np.ndarray]:
    """Exterior rings of a shapely (Multi)Polygon, each of shape ``(n, 2)``."""
    parts = getattr(geometry, "geoms", [geometry])
    return [np.asarray(p.exterior.coords, dtype=float) for p in parts if not p.is_empty]


def _pose_arrow(
    ax: Axes, pose: Sequence[float], length: float, color: Color, *, hollow: bool
) -> mpatches.FancyArrow:
    x, y, heading = (float(c) for c in pose[:3])
    arrow = mpatches.FancyArrow(
        x,
        y,
        length * np.cos(heading),
        length * np.sin(heading),
        width=0.12 * length,
        head_width=0.4 * length,
        head_length=0.35 * length,
        length_includes_head=True,
        facecolor="none" if hollow else color,
        edgecolor=color,
        linewidth=1.2,
        zorder=5,
    )
    ax.add_patch(arrow)
    return arrow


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
    a hollow arrow, the vehicle footprint at both ends, and an id label at the start. Obstacles are
    filled with their inflated outline dashed, the workspace is a rectangle, violations are red
    crosses, and the aspect is equal.
    """
    ax = _new_axes(ax)
    fleet = _fleet(scenario, plan)
    _draw_environment(ax, scenario)
    length = _arrow_length(scenario, plan)
    for traj, idx, color, radius in zip(
        fleet.trajectories, fleet.index, fleet.colors, fleet.radii, strict=True
    ):
        vehicle = scenario.vehicles[idx]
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
        _pose_arrow(ax, vehicle.start, length, color, hollow=False)
        _pose_arrow(ax, vehicle.goal, length, color, hollow=True)
        if radius > 0.0:
            for pose, style in ((vehicle.start, "-"), (vehicle.goal, ":")):
                ax.add_patch(
                    mpatches.Circle(
                        (float(pose[0]), float(pose[1])),
                        radius,
                        fill=False,
                        edgecolor=color,
                        linestyle=style,
                        linewidth=0.9,
                        zorder=4,
                    )
                )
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
    if plan.violations:
        where = np.array([v.position for v in plan.violations], dtype=float)
        ax.scatter(
            where[:, 0], where[:, 1], marker="x", color="red", s=40, zorder=7, label="violation"
        )
    xmin, ymin, xmax, ymax = _scene_extent(scenario, plan)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan_title(scenario, plan))
    _legend(ax, len(plan.vehicles))
    return ax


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
    fleet = _fleet(scenario, plan)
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
    fleet = _fleet(scenario, plan)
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
    fleet = _fleet(scenario, plan)
    n_v = len(plan.vehicles)
    n_pairs = n_v * (n_v - 1) // 2
    required = _separation_matrix(scenario, fleet)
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


def _separation_matrix(scenario: Scenario, fleet: _Fleet) -> np.ndarray:
    """Required centre distance (m) of every pair of the plan's vehicles, ``(V, V)``, zero
    diagonal."""
    index = np.asarray(fleet.index, dtype=int)
    matrix = getattr(scenario, "separation_matrix", None)
    if matrix is not None:  # vectorised when the scenario offers it
        return np.asarray(matrix(), dtype=float)[np.ix_(index, index)]
    n = len(index)
    required = np.zeros((n, n))
    for k in range(n):
        for l in range(k + 1, n):
            required[k, l] = required[l, k] = float(scenario.separation(index[k], index[l]))
    return required


def _legend(ax: Axes, n_entries: int) -> None:
    """A legend, unless there are so many entries that it would hide the plot."""
    if 0 < n_entries <= MAX_LEGEND_ENTRIES:
        ax.legend(loc="best", fontsize=8)


# --------------------------------------------------------------------------------------------
# files


def _agg_figure(figsize: tuple[float, float]) -> Figure:
    """A figure with its own Agg canvas: renders headless, not tracked by pyplot."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save_atomic(fig: Figure, target: Path, dpi: int) -> Path:
    """Save a PNG so readers see the old file or the complete new one, never half of it."""
    from fleetplan.model.result import atomic_path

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

    def single(draw: Callable[[Figure], None], figsize: tuple[float, float]) -> Figure:
        fig = _agg_figure(figsize)
        draw(fig)
        return fig

    def paths(fig: Figure) -> None:
        plot_paths(scenario, plan, ax=fig.add_subplot())

    def speed(fig: Figure) -> None:
        plot_speed(scenario, plan, ax=fig.add_subplot())
        fig.suptitle(title)

    def accelerations(fig: Figure) -> None:
        plot_accelerations(scenario, plan, axes=fig.subplots(2, 1, sharex=True))
        fig.suptitle(title)

    def separation(fig: Figure) -> None:
        plot_separation(scenario, plan, ax=fig.add_subplot())
        fig.suptitle(title)

    def overview(fig: Figure) -> None:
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

    jobs: list[tuple[str, Callable[[Figure], None], tuple[float, float]]] = [
        ("paths.png", paths, (7.0, 7.0)),
        ("speed.png", speed, (7.0, 4.0)),
        ("accelerations.png", accelerations, (7.0, 6.0)),
        ("separation.png", separation, (7.0, 4.0)),
        ("overview.png", overview, (14.0, 9.0)),
    ]
    written: list[Path] = []
    for name, draw, figsize in jobs:
        fig = single(draw, figsize)
        written.append(_save_atomic(fig, out / name, dpi))
    return written
