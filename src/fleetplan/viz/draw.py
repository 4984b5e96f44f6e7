"""Drawing helpers that :mod:`fleetplan.viz.plot` and :mod:`fleetplan.viz.animate` share: the
plan's vehicles matched to the scenario's (colours, bodies: disc radii or rectangular
footprints), the scene extent, the environment (workspace, obstacles, inflated outlines), pose
arrows, body outlines and the required pair separation.

matplotlib is imported inside the functions that draw, so importing :mod:`fleetplan.viz` (as
``fleetplan plan`` does) costs nothing until a figure is made, and works without matplotlib.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fleetplan.model.result import Plan, VehicleTrajectory
from fleetplan.viz.mapimage import draw_map

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.patches import FancyArrow
    from matplotlib.patches import Polygon as PolygonPatch

    from fleetplan.model.scenario import Scenario
    from fleetplan.model.vehicle import Footprint

__all__ = [
    "INFLATED_EDGE",
    "MAP_OUTLINE",
    "OBSTACLE_FACE",
    "Color",
    "Fleet",
    "arrow_length",
    "body_arrow_length",
    "body_corners",
    "body_outline",
    "draw_environment",
    "match_fleet",
    "max_radius",
    "max_reach",
    "plan_title",
    "pose_arrow",
    "scene_extent",
    "separation_matrix",
    "vehicle_colors",
]

OBSTACLE_FACE = "0.55"
INFLATED_EDGE = "0.35"
MAP_OUTLINE = (0.75, 0.3, 0.0, 0.9)  # RGBA: the planner's map polygons over the map picture
#: RGBA, each in [0, 1].
Color = tuple[float, float, float, float]


@dataclass(frozen=True)
class Fleet:
    """The plan's vehicles matched to the scenario's: ``index[k]`` is the scenario index of
    ``plan.vehicles[k]``; colours and bodies follow the scenario index so they stay the same in
    every figure, whatever order the plan lists its vehicles in. ``footprints[k]`` is the
    rectangle of a rectangle vehicle (its ``radii[k]`` is 0), None for a disc."""

    trajectories: tuple[VehicleTrajectory, ...]
    index: tuple[int, ...]
    colors: tuple[Color, ...]
    radii: tuple[float, ...]
    footprints: tuple[Footprint | None, ...]


def vehicle_colors(n: int) -> list[Color]:
    """``n`` RGBA colours, one per vehicle: tab10 for up to 10 vehicles, tab20 beyond, cycling."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    k = cmap.N
    return [tuple(float(c) for c in cmap(i % k)) for i in range(n)]  # type: ignore[misc]


def match_fleet(scenario: Scenario, plan: Plan) -> Fleet:
    """Match plan trajectories to scenario vehicles by id; an unknown id is a ValueError."""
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
    footprints = tuple(scenario.vehicle_footprint(i) for i in index)
    return Fleet(
        trajectories=tuple(plan.vehicles),
        index=tuple(index),
        colors=tuple(colors[i] for i in index),
        radii=tuple(
            0.0 if fp is not None else float(scenario.vehicles[i].radius)
            for i, fp in zip(index, footprints, strict=True)
        ),
        footprints=footprints,
    )


def plan_title(scenario: Scenario, plan: Plan) -> str:
    """``"<name> - makespan 2.41 s - feasible"`` (or ``INFEASIBLE``)."""
    status = "feasible" if plan.feasible else "INFEASIBLE"
    return f"{scenario.name} \u2014 makespan {plan.makespan:.2f} s \u2014 {status}"


def max_radius(scenario: Scenario) -> float:
    """The largest disc radius (m) of the fleet, 0 for a fleet of points or rectangles."""
    return max(
        (
            float(v.radius)
            for i, v in enumerate(scenario.vehicles)
            if scenario.vehicle_footprint(i) is None
        ),
        default=0.0,
    )


def max_reach(scenario: Scenario) -> float:
    """The farthest any vehicle's body reaches from its pose (m): a disc's radius, a
    rectangle's farthest corner."""
    reach = [
        float(v.radius) if fp is None else float(fp.reach)
        for v, fp in ((v, scenario.vehicle_footprint(i)) for i, v in enumerate(scenario.vehicles))
    ]
    return max(reach, default=0.0)


def body_corners(footprint: Footprint, pose: Sequence[float]) -> np.ndarray:
    """The rectangle's corners at ``pose`` ``(x, y, heading)``: ``(4, 2)``, counter-clockwise."""
    return footprint.corners_at(np.asarray(pose[:3], dtype=float))


def body_arrow_length(footprint: Footprint | None, radius: float, scene_arrow: float) -> float:
    """A heading arrow (m) that pokes out of the body: past a disc, or past the front."""
    own = 1.6 * radius if footprint is None else 1.25 * float(footprint.front)
    return max(own, scene_arrow)


def body_outline(
    ax: Axes, footprint: Footprint, pose: Sequence[float], **style: Any
) -> PolygonPatch:
    """The rectangle at ``pose`` as a polygon patch added to ``ax`` (``style``: patch keywords)."""
    from matplotlib import patches as mpatches

    patch = mpatches.Polygon(body_corners(footprint, pose), closed=True, **style)
    ax.add_patch(patch)
    return patch


def scene_extent(scenario: Scenario, plan: Plan) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` (m) to show: the workspace if there is one, else everything
    drawn; plus a margin so bodies and arrows at the border stay visible."""
    if scenario.workspace is not None:
        xmin, ymin, xmax, ymax = (float(c) for c in scenario.workspace)
    else:
        xmin, ymin, xmax, ymax = _drawn_bounds(scenario, plan)
    pad = max(0.05 * max(xmax - xmin, ymax - ymin), 2.0 * max_reach(scenario), 0.5)
    return xmin - pad, ymin - pad, xmax + pad, ymax + pad


def _drawn_bounds(scenario: Scenario, plan: Plan) -> tuple[float, float, float, float]:
    """Bounding box of the sampled paths, the start and goal poses and the obstacles."""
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
    return float(np.nanmin(x)), float(np.nanmin(y)), float(np.nanmax(x)), float(np.nanmax(y))


def arrow_length(scenario: Scenario, plan: Plan) -> float:
    """Heading arrows (m) scale with the scene so they read at any size."""
    xmin, ymin, xmax, ymax = scene_extent(scenario, plan)
    return 0.06 * max(xmax - xmin, ymax - ymin)


def draw_environment(ax: Axes, scenario: Scenario) -> None:
    """Workspace rectangle, obstacles filled, and their outlines inflated by the largest disc
    radius (the region a disc's centre must avoid) dashed.

    With a ``map:`` the map picture lies beneath everything, and the obstacles made of it are
    outlined (not filled, which would hide the cells; not inflated, which would cost a buffer
    of every polygon of a large map)."""
    from matplotlib import patches as mpatches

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
    site = getattr(scenario, "site_map", None)
    if site is not None:
        draw_map(ax, site.grid)
        _draw_map_outlines(ax, [p.shapely() for p in site.polygons])
    inflate = max_radius(scenario)
    own = scenario.own_obstacles if site is not None else scenario.obstacles
    for k, obstacle in enumerate(own):
        _draw_obstacle(ax, obstacle, "obstacle" if k == 0 else None)
        if inflate > 0.0:
            for n, exterior in enumerate(_exteriors(obstacle.shapely().buffer(inflate))):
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


def _draw_map_outlines(ax: Axes, shapes: Sequence[Any]) -> None:
    """The polygons the planner made of the map's cells, as one collection of thin outlines."""
    from matplotlib.collections import PolyCollection

    rings = [ring for shape in shapes for ring in _exteriors(shape)]
    if rings:
        ax.add_collection(
            PolyCollection(
                rings,
                facecolors="none",
                edgecolors=MAP_OUTLINE,
                linewidths=0.7,
                zorder=2,
                label="map obstacle",
            )
        )


def _draw_obstacle(ax: Axes, obstacle: Any, label: str | None) -> None:
    """One obstacle, filled: a circle exactly, anything else as its shapely exterior rings."""
    from matplotlib import patches as mpatches

    style = {"facecolor": OBSTACLE_FACE, "edgecolor": "0.3", "zorder": 2}
    if hasattr(obstacle, "center") and hasattr(obstacle, "radius"):
        # Draw circles exactly rather than as shapely's polygon approximation.
        center = tuple(float(c) for c in obstacle.center)
        ax.add_patch(mpatches.Circle(center, float(obstacle.radius), label=label, **style))
        return
    for exterior in _exteriors(obstacle.shapely()):
        ax.add_patch(mpatches.Polygon(exterior, closed=True, label=label, **style))
        label = None


def _exteriors(geometry: Any) -> list[np.ndarray]:
    """Exterior rings of a shapely (Multi)Polygon, each of shape ``(n, 2)``."""
    parts = getattr(geometry, "geoms", [geometry])
    return [np.asarray(p.exterior.coords, dtype=float) for p in parts if not p.is_empty]


def pose_arrow(
    ax: Axes, pose: Sequence[float], length: float, color: Color, *, hollow: bool
) -> FancyArrow:
    """An arrow of ``length`` (m) at ``pose`` ``(x, y, heading)`` pointing along the heading,
    filled or ``hollow``; added to ``ax`` and returned."""
    from matplotlib import patches as mpatches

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


def separation_matrix(scenario: Scenario, fleet: Fleet) -> np.ndarray:
    """Required centre distance (m) of every pair of the plan's vehicles, ``(V, V)``, zero
    diagonal; ``V`` follows ``fleet.index``."""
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
