"""The HTML animation: one self-contained page that draws the plan in the browser.

The page (:mod:`fleetplan.viz.player`) carries the fleet as data, not pictures: per vehicle its
body (``radius``, or ``footprint`` ``[front, rear, width]`` in m for a rectangle, drawn turned to
the heading), its position and heading at every frame of :func:`fleetplan.viz.frames.frame_times` (the GIF's
frames), as integers in units of 1/:data:`SCALE` (1 mm, 1 mrad), plus the scene (workspace,
obstacles, map picture inlined as a ``data:`` URI) and the too-close pairs of each frame. Nothing
is fetched from the network. A 12 s plan of 4 vehicles at 20 fps is about 20 kB of data.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fleetplan.io.atomic import atomic_write_text
from fleetplan.model.result import Plan
from fleetplan.viz.draw import (
    Color,
    Fleet,
    arrow_length,
    match_fleet,
    max_radius,
    scene_extent,
)
from fleetplan.viz.frames import FleetStates
from fleetplan.viz.mapimage import map_picture
from fleetplan.viz.player import PAGE, PLAYER_CSS, PLAYER_JS, SPEEDS

if TYPE_CHECKING:
    from fleetplan.model.scenario import Scenario

__all__ = ["LEGEND_MAX", "SCALE", "html_page", "player_data", "write_html"]

#: Data integers per metre and per radian: positions to 1 mm, headings to 1 mrad, far finer
#: than a pixel of any figure and well inside the verifier's tolerances.
SCALE = 1000
LEGEND_MAX = 40  # vehicles listed by id in the legend; more are counted


def _hex(color: Color) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in color[:3])


def _fixed(values: np.ndarray) -> list[int]:
    """``values`` (m or rad) as integers of 1/:data:`SCALE`."""
    return np.rint(np.asarray(values, dtype=float) * SCALE).astype(np.int64).tolist()


def _rings(geometry: Any) -> list[list[list[float]]]:
    """Exterior rings of a shapely (Multi)Polygon, vertices rounded to 1 mm."""
    parts = getattr(geometry, "geoms", [geometry])
    return [
        np.round(np.asarray(p.exterior.coords, dtype=float), 3).tolist()
        for p in parts
        if not p.is_empty
    ]


def _environment(scenario: Scenario) -> dict[str, Any]:
    """Workspace, obstacles (circles exact, the rest as rings), their outlines inflated by the
    largest disc radius, and the map (picture and its polygons' outlines)."""
    import shapely

    site = getattr(scenario, "site_map", None)
    own = scenario.own_obstacles if site is not None else scenario.obstacles
    circles, polygons = [], []
    for obstacle in own:
        if hasattr(obstacle, "center") and hasattr(obstacle, "radius"):
            circles.append([*(float(c) for c in obstacle.center), float(obstacle.radius)])
        else:
            polygons.extend(_rings(obstacle.shapely()))
    inflate = max_radius(scenario)
    inflated = []
    if inflate > 0.0 and own:
        inflated = _rings(shapely.union_all([o.shapely() for o in own]).buffer(inflate))
    out: dict[str, Any] = {
        "workspace": None if scenario.workspace is None else [float(c) for c in scenario.workspace],
        "circles": circles,
        "polygons": polygons,
        "inflated": inflated,
        "inflate": round(inflate, 6),
        "map": None,
        "map_outlines": [],
    }
    if site is not None:
        uri, extent = map_picture(site.grid)
        out["map"] = {"image": uri, "extent": [float(c) for c in extent]}
        out["map_outlines"] = [r for p in site.polygons for r in _rings(p.shapely())]
    return out


def _footprint(fleet: Fleet, k: int) -> list[float] | None:
    """``[front, rear, width]`` (m) of a rectangle vehicle, None for a disc."""
    fp = fleet.footprints[k]
    return None if fp is None else [float(fp.front), float(fp.rear), float(fp.width)]


def player_data(
    scenario: Scenario, plan: Plan, states: FleetStates, *, speed: float, trail_s: float
) -> dict[str, Any]:
    """Everything the page's script draws, as JSON-ready values (see the module docstring)."""
    fleet = match_fleet(scenario, plan)
    vehicles = []
    for k, (traj, idx) in enumerate(zip(fleet.trajectories, fleet.index, strict=True)):
        vehicle = scenario.vehicles[idx]
        vehicles.append(
            {
                "id": traj.id,
                "color": _hex(fleet.colors[k]),
                "radius": fleet.radii[k],
                "footprint": _footprint(fleet, k),
                "start": [float(c) for c in vehicle.start],
                "goal": [float(c) for c in vehicle.goal],
                "x": _fixed(states.positions[:, k, 0]),
                "y": _fixed(states.positions[:, k, 1]),
                "heading": _fixed(states.headings[:, k]),
            }
        )
    close = [[f, k, l] for f, pairs in enumerate(states.too_close) for k, l in sorted(pairs)]
    return {
        "scale": SCALE,
        "t": np.round(states.times, 6).tolist(),
        "speed": float(speed),
        "trail": float(trail_s),
        "extent": [float(c) for c in scene_extent(scenario, plan)],
        "arrow": 0.6 * arrow_length(scenario, plan),
        "legend_max": LEGEND_MAX,
        "vehicles": vehicles,
        "close": close,
        **_environment(scenario),
    }


def _speed_options(speed: float) -> str:
    choices = sorted({*SPEEDS, float(speed)})
    return "".join(
        f'<option value="{s:g}"{" selected" if s == speed else ""}>{s:g}&times;</option>'
        for s in choices
    )


def _subtitle(plan: Plan) -> str:
    """``"3 vehicles - makespan 2.25 s - feasible"`` (the name is the page's heading)."""
    status = "feasible" if plan.feasible else "INFEASIBLE"
    count = len(plan.vehicles)
    noun = "vehicle" if count == 1 else "vehicles"
    return f"{count} {noun} \u2014 makespan {plan.makespan:.2f} s \u2014 {status}"


def html_page(scenario: Scenario, plan: Plan, data: dict[str, Any]) -> str:
    """The page: :data:`~fleetplan.viz.player.PAGE` filled in. ``</`` in the JSON is written
    ``<\\/`` so no string in it can close the script element."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return PAGE.format(
        title=html.escape(scenario.name),
        subtitle=html.escape(_subtitle(plan)),
        css=PLAYER_CSS,
        last_frame=len(data["t"]) - 1,
        speed_options=_speed_options(float(data["speed"])),
        data=text,
        script=PLAYER_JS,
    )


def write_html(
    scenario: Scenario, plan: Plan, states: FleetStates, path: Path, *, speed: float, trail_s: float
) -> Path:
    """Write the page for ``states`` (the animation's frames) to ``path``, atomically."""
    data = player_data(scenario, plan, states, speed=speed, trail_s=trail_s)
    return atomic_write_text(path, html_page(scenario, plan, data))
