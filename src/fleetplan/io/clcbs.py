"""CL-CBS benchmark instances as fleetplan scenarios, and plans as CL-CBS schedules.

CL-CBS (Wen et al., APRIL-ZJU/CL-CBS) publishes multi-vehicle instances of the form::

    agents:
      - {name: agent0, start: [x, y, yaw], goal: [x, y, yaw]}   # m, m, rad
    map:
      dimensions: [W, H]            # workspace [0, W] x [0, H], m
      obstacles: [[x, y], ...]      # point obstacles, discs of 0.8 m in CL-CBS

Conventions translated here:

* **Yaw.** CL-CBS measures yaw clockwise: its car moves along ``(cos(-yaw), sin(-yaw))``. A
  fleetplan heading is counter-clockwise from the x-axis, so ``heading = -yaw``, normalised to
  ``(-pi, pi]``; exporting a schedule applies the inverse, ``yaw = -heading``.
* **Body.** CL-CBS plans a 2 m x 3 m rectangle; fleetplan plans discs centred on the pose. The
  default radius 1.8 m is the circumradius of the rectangle about its centre, and
  ``min_separation`` 3.6 m lets two such discs touch but not overlap.
* **Obstacles.** Each point is a disc of 0.8 m, as in CL-CBS. Discs wholly outside the map are
  dropped: the empty maps carry one placeholder point at ``(-1, -1)``.
* **Motion.** CL-CBS has no speed or acceleration limits (its costs are path lengths); the limits
  added here (``v_max`` 2 m/s, accelerations 1 m/s^2) are fleetplan's choice. The minimum turning
  radius of 3 m becomes ``curvature_max = 1/3`` 1/m, and reverse driving stays allowed.

:func:`convert_clcbs` checks the shape of the CL-CBS document itself (a bad field raises one
:class:`~fleetplan.model.scenario.ScenarioError` naming it, e.g. ``agents[2].start: must be [x, y,
yaw]``); the scenario it returns is then validated as any other by
:meth:`~fleetplan.model.scenario.Scenario.from_dict`, which may still refuse an instance whose discs
leave the workspace or touch an obstacle.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fleetplan.model.result import Plan, atomic_write_text
from fleetplan.model.scenario import Scenario, ScenarioError, load_document

__all__ = [
    "CLCBS_DEFAULTS",
    "convert_clcbs",
    "export_schedule",
    "is_clcbs",
    "load_scenario",
    "schedule_dict",
]

#: Keyword defaults of :func:`convert_clcbs` (SI units); the CLI shows these in its help.
CLCBS_DEFAULTS: dict[str, Any] = {
    "radius": 1.8,  # m: circumradius of CL-CBS's 2 m x 3 m car about its centre
    "min_separation": 3.6,  # m: two 1.8 m discs may touch
    "obstacle_radius": 0.8,  # m: CL-CBS's own obstacle radius
    "v_max": 2.0,  # m/s
    "a_t_max": 1.0,  # m/s^2
    "a_r_max": 1.0,  # m/s^2
    "curvature_max": 1.0 / 3.0,  # 1/m: CL-CBS's minimum turning radius of 3 m
    "allow_reverse": True,  # CL-CBS has reverse motion primitives
}

#: Most samples per second kept by :func:`export_schedule`.
SCHEDULE_RATE_HZ = 10.0


# --------------------------------------------------------------------------------------------
# Instance -> scenario
# --------------------------------------------------------------------------------------------


def is_clcbs(data: Any) -> bool:
    """Whether a parsed document is a CL-CBS instance (top-level ``agents`` and ``map``, no
    ``vehicles``): the same rule :meth:`Scenario.from_dict` applies."""
    return (
        isinstance(data, Mapping) and "agents" in data and "map" in data and "vehicles" not in data
    )


def convert_clcbs(
    data: Mapping[str, Any],
    *,
    radius: float = CLCBS_DEFAULTS["radius"],
    min_separation: float | None = CLCBS_DEFAULTS["min_separation"],
    obstacle_radius: float = CLCBS_DEFAULTS["obstacle_radius"],
    v_max: float = CLCBS_DEFAULTS["v_max"],
    a_t_max: float = CLCBS_DEFAULTS["a_t_max"],
    a_r_max: float = CLCBS_DEFAULTS["a_r_max"],
    curvature_max: float | None = CLCBS_DEFAULTS["curvature_max"],
    allow_reverse: bool = CLCBS_DEFAULTS["allow_reverse"],
    name: str | None = None,
) -> dict[str, Any]:
    """A fleetplan scenario document (the schema of :mod:`fleetplan.model.scenario`) from a CL-CBS one.

    Vehicles are named by the agents' ``name``; poses ``[x, y, yaw]`` become ``[x, y, heading]``
    with ``heading = -yaw`` in ``(-pi, pi]``; every vehicle is a disc of ``radius`` (m) centred on
    its pose; point obstacles become circles of ``obstacle_radius`` (m), leaving out those wholly
    outside the map (CL-CBS's empty maps hold one at ``(-1, -1)``); the workspace is
    ``[0, 0, W, H]``. ``min_separation`` (m, centre to centre) ``None`` means the sum of radii;
    ``curvature_max`` (1/m) ``None`` means no curvature bound. ``name`` is the scenario's name
    (callers pass the file stem); without it a name is made from the map size and agent count.

    Raises :class:`ScenarioError` naming the CL-CBS field that is malformed, and ``ValueError``
    (``TypeError`` for ``allow_reverse``) for a bad keyword argument. The returned document is
    not yet validated as a scenario.
    """
    _check_options(
        radius=radius,
        min_separation=min_separation,
        obstacle_radius=obstacle_radius,
        v_max=v_max,
        a_t_max=a_t_max,
        a_r_max=a_r_max,
        curvature_max=curvature_max,
    )
    if not isinstance(allow_reverse, bool):
        raise TypeError(f"allow_reverse: must be True or False, got {allow_reverse!r}")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise ValueError(f"name: must be a non-empty string, got {name!r}")

    agents, width, height, points = _read_instance(data)
    if name is None:
        name = f"clcbs-{_fmt(width)}x{_fmt(height)}-{len(agents)}agents"
    # The empty maps list one placeholder point at (-1, -1); a disc wholly outside the
    # workspace can never be touched, so it is left out rather than carried as an obstacle.
    obstacles = [
        {"circle": {"center": [x, y], "radius": float(obstacle_radius)}}
        for x, y in points
        if _disc_meets_box(x, y, float(obstacle_radius), width, height)
    ]
    limits: dict[str, Any] = {
        "v_max": float(v_max),
        "a_t_max": float(a_t_max),
        "a_r_max": float(a_r_max),
    }
    if curvature_max is not None:
        limits["curvature_max"] = float(curvature_max)
    limits["allow_reverse"] = allow_reverse
    document: dict[str, Any] = {
        "name": name,
        "description": (
            f"CL-CBS instance: {_fmt(width)} m x {_fmt(height)} m map, {len(agents)} agents, "
            f"{len(obstacles)} obstacles (heading = -yaw)"
        ),
        "workspace": [0.0, 0.0, width, height],
        "limits": limits,
    }
    if min_separation is not None:
        document["min_separation"] = float(min_separation)
    document["vehicles"] = [
        {
            "id": agent_name,
            "start": [start[0], start[1], heading_from_yaw(start[2])],
            "goal": [goal[0], goal[1], heading_from_yaw(goal[2])],
            "radius": float(radius),
        }
        for agent_name, start, goal in agents
    ]
    document["obstacles"] = obstacles
    return document


def _disc_meets_box(x: float, y: float, r: float, width: float, height: float) -> bool:
    """Whether the disc of radius ``r`` at ``(x, y)`` reaches into ``[0, W] x [0, H]``."""
    dx = max(0.0 - x, 0.0, x - width)
    dy = max(0.0 - y, 0.0, y - height)
    return math.hypot(dx, dy) < r


def load_scenario(path: str | os.PathLike[str], **options: Any) -> Scenario:
    """Read a scenario file; a CL-CBS instance is converted with ``options`` and named after the
    file's stem.

    ``options`` are :func:`convert_clcbs`'s keywords; giving any for a file that is not a CL-CBS
    instance raises :class:`ScenarioError` (they would silently do nothing). A converted
    instance that fails the scenario checks names the agent, e.g. ``agents[3].start: disc
    leaves workspace [0, 0, 50, 50]``.
    """
    data = load_document(path)
    source = os.fsdecode(path)
    if not is_clcbs(data):
        if options:
            given = ", ".join(sorted(options))
            raise ScenarioError(source, f"not a CL-CBS instance, so {given} cannot apply")
        return Scenario.from_file(path)
    options.setdefault("name", Path(path).stem or "clcbs")
    return scenario_from_clcbs(data, **options)


def scenario_from_clcbs(data: Mapping[str, Any], **options: Any) -> Scenario:
    """:func:`convert_clcbs` then :meth:`Scenario.from_dict`, errors phrased in CL-CBS terms."""
    document = convert_clcbs(data, **options)
    try:
        return Scenario.from_dict(document)
    except ScenarioError as exc:
        # Vehicle i is agent i; say so in the file's own words.
        raise ScenarioError(_agents_terms(exc.field), _agents_terms(exc.reason)) from None


def heading_from_yaw(yaw: float) -> float:
    """fleetplan heading (rad, counter-clockwise, in ``(-pi, pi]``) of a CL-CBS yaw (clockwise)."""
    return _wrap(-float(yaw))


def yaw_from_heading(heading: np.ndarray | float) -> np.ndarray:
    """CL-CBS yaw (rad, clockwise, in ``(-pi, pi]``) of fleetplan headings; any shape."""
    return _wrap(-np.asarray(heading, dtype=float))


def _wrap(angle: Any) -> Any:
    """Angles to ``(-pi, pi]``, scalar or array; angles already there are kept bit for bit."""
    a = np.asarray(angle, dtype=float)
    inside = (a > -np.pi) & (a <= np.pi)
    # Wrapping an angle that needs none would turn -1.57 into -1.5700000000000003; + 0.0 turns
    # the -0.0 of a negated zero yaw into 0.0.
    wrapped = np.where(inside, a, np.pi - np.mod(np.pi - a, 2.0 * np.pi)) + 0.0
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def _agents_terms(text: str) -> str:
    return re.sub(r"\bvehicles\[(\d+)\]", r"agents[\1]", text)


def _check_options(**values: float | None) -> None:
    """Keyword arguments are the caller's input: check them once, with their own names."""
    may_be_none = {"min_separation", "curvature_max"}
    may_be_zero = {"radius", "min_separation"}
    for key, value in values.items():
        if value is None and key in may_be_none:
            continue
        if not _is_number(value) or not math.isfinite(value):
            raise ValueError(f"{key}: must be a finite number, got {value!r}")
        if value < 0 or (value == 0 and key not in may_be_zero):
            raise ValueError(
                f"{key}: must be {'>= 0' if key in may_be_zero else '> 0'}, got {value!r}"
            )


def _is_number(value: Any) -> bool:
    # bool is an int in Python, but ``true`` is not a coordinate.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number_list(value: Any, n: int) -> list[float] | None:
    """``value`` as ``n`` finite floats, or None if it is not such a list."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        return None
    if not all(_is_number(v) and math.isfinite(v) for v in value):
        return None
    return [float(v) for v in value]


def _read_instance(
    data: Any,
) -> tuple[list[tuple[str, list[float], list[float]]], float, float, list[tuple[float, float]]]:
    """Check the CL-CBS document; returns (agents as (name, start, goal)), W, H, obstacle points."""
    if not isinstance(data, Mapping):
        raise ScenarioError("<document>", "a CL-CBS instance must be a mapping")
    unknown = sorted(str(k) for k in data if k not in ("agents", "map"))
    if unknown:
        raise ScenarioError(unknown[0], "unknown key (a CL-CBS instance has agents and map)")

    cmap = data["map"]
    if not isinstance(cmap, Mapping):
        raise ScenarioError("map", "must be a mapping with dimensions and obstacles")
    unknown = sorted(str(k) for k in cmap if k not in ("dimensions", "obstacles"))
    if unknown:
        raise ScenarioError(f"map.{unknown[0]}", "unknown key")
    if "dimensions" not in cmap:
        raise ScenarioError("map.dimensions", "required")
    dims = _number_list(cmap["dimensions"], 2)
    if dims is None or not (dims[0] > 0 and dims[1] > 0):
        raise ScenarioError("map.dimensions", "must be [W, H] with W > 0 and H > 0")
    width, height = dims

    raw_obstacles = cmap.get("obstacles")
    if raw_obstacles is None:  # ``obstacles:`` with nothing after it in the empty maps
        raw_obstacles = []
    if not isinstance(raw_obstacles, (list, tuple)):
        raise ScenarioError("map.obstacles", "must be a list of [x, y]")
    points: list[tuple[float, float]] = []
    for k, item in enumerate(raw_obstacles):
        xy = _number_list(item, 2)
        if xy is None:
            raise ScenarioError(f"map.obstacles[{k}]", "must be [x, y]")
        points.append((xy[0], xy[1]))

    raw_agents = data["agents"]
    if not isinstance(raw_agents, (list, tuple)) or not raw_agents:
        raise ScenarioError("agents", "must be a non-empty list of {name, start, goal}")
    agents: list[tuple[str, list[float], list[float]]] = []
    seen: dict[str, int] = {}
    for i, agent in enumerate(raw_agents):
        where = f"agents[{i}]"
        if not isinstance(agent, Mapping):
            raise ScenarioError(where, "must be a mapping {name, start, goal}")
        for key in ("name", "start", "goal"):
            if key not in agent:
                raise ScenarioError(f"{where}.{key}", "required")
        unknown = sorted(str(k) for k in agent if k not in ("name", "start", "goal"))
        if unknown:
            raise ScenarioError(f"{where}.{unknown[0]}", "unknown key")
        agent_name = agent["name"]
        if not isinstance(agent_name, str) or not agent_name.strip():
            raise ScenarioError(f"{where}.name", "must be a non-empty string")
        if agent_name in seen:
            raise ScenarioError(
                f"{where}.name", f"duplicate name {agent_name!r} (also agents[{seen[agent_name]}])"
            )
        seen[agent_name] = i
        poses = []
        for key in ("start", "goal"):
            pose = _number_list(agent[key], 3)
            if pose is None:
                raise ScenarioError(f"{where}.{key}", "must be [x, y, yaw]")
            poses.append(pose)
        agents.append((agent_name, poses[0], poses[1]))
    return agents, width, height, points


# --------------------------------------------------------------------------------------------
# Plan -> CL-CBS schedule
# --------------------------------------------------------------------------------------------


def schedule_dict(plan: Plan, *, rate_hz: float = SCHEDULE_RATE_HZ) -> dict[str, Any]:
    """A plan in CL-CBS's output layout.

    ``statistics``: ``cost`` is the sum of the vehicles' finish times (s), ``makespan`` the
    plan's makespan (s), ``runtime`` the planner's wall time (s). ``schedule`` maps every vehicle
    id to its poses ``{x, y, yaw, t}`` with ``yaw = -heading`` (CL-CBS's clockwise yaw, in
    ``(-pi, pi]``), subsampled from the plan's time grid to at most ``rate_hz`` samples per
    second; the first and the last sample are always kept.
    """
    if not (_is_number(rate_hz) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz: must be a positive number, got {rate_hz!r}")
    schedule: dict[str, list[dict[str, float]]] = {}
    for vehicle in plan.vehicles:
        smp = vehicle.samples
        t = np.asarray(smp.t, dtype=float)
        index = _subsample(t, 1.0 / rate_hz)
        yaw = yaw_from_heading(np.asarray(smp.heading, dtype=float)[index])
        schedule[vehicle.id] = [
            {"x": float(x), "y": float(y), "yaw": float(w), "t": float(tk)}
            for x, y, w, tk in zip(
                np.asarray(smp.x, dtype=float)[index],
                np.asarray(smp.y, dtype=float)[index],
                np.atleast_1d(yaw),
                t[index],
            )
        ]
    runtime = plan.planner.get("wall_time_s", float("nan"))
    return {
        "statistics": {
            "cost": float(sum(v.finish_time for v in plan.vehicles)),
            "makespan": float(plan.makespan),
            "runtime": float(runtime) if _is_number(runtime) else float("nan"),
        },
        "schedule": schedule,
    }


def export_schedule(
    plan: Plan, path: str | os.PathLike[str], *, rate_hz: float = SCHEDULE_RATE_HZ
) -> Path:
    """Write :func:`schedule_dict` of ``plan`` as YAML to ``path``, atomically; returns the path."""
    text = yaml.dump(
        schedule_dict(plan, rate_hz=rate_hz),
        Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
        sort_keys=False,
        default_flow_style=None,  # one {x, y, yaw, t} mapping per line, as CL-CBS writes them
        width=1000,
    )
    return atomic_write_text(path, text)


def _subsample(t: np.ndarray, period_s: float) -> np.ndarray:
    """Indices of ``t`` (shape ``(K,)``, increasing) at least ``period_s`` apart, plus the last."""
    if t.size == 0:
        return np.zeros(0, dtype=int)
    if t.size == 1:
        return np.zeros(1, dtype=int)
    dt = float(np.median(np.diff(t)))
    step = max(1, math.ceil(period_s / dt - 1e-9)) if dt > 0 else 1
    index = np.arange(0, t.size, step)
    if index[-1] != t.size - 1:
        index = np.append(index, t.size - 1)
    return index


def _fmt(x: float) -> str:
    return f"{x:.6g}"
