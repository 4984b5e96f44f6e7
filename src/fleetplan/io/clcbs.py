"""CL-CBS benchmark instances as fleetplan scenario documents (plain mappings).

CL-CBS (Wen et al., APRIL-ZJU/CL-CBS) publishes multi-vehicle instances of the form::

    agents:
      - {name: agent0, start: [x, y, yaw], goal: [x, y, yaw]}   # m, m, rad
    map:
      dimensions: [W, H]            # workspace [0, W] x [0, H], m
      obstacles: [[x, y], ...]      # point obstacles, discs of 0.8 m in CL-CBS

Conventions translated here:

* **Yaw.** CL-CBS measures yaw clockwise: its car moves along ``(cos(-yaw), sin(-yaw))``. A
  fleetplan heading is counter-clockwise from the x-axis, so ``heading = -yaw``, normalised to
  ``(-pi, pi]``; exporting a schedule (:mod:`fleetplan.io.schedule`) applies the inverse,
  ``yaw = -heading``.
* **Body.** CL-CBS plans a 2 m x 3 m rectangle; fleetplan plans discs centred on the pose. The
  default radius 1.8 m is the circumradius of the rectangle about its centre, and
  ``min_separation`` 3.6 m lets two such discs touch but not overlap.
* **Obstacles.** Each point is a disc of 0.8 m, as in CL-CBS. Discs wholly outside the map are
  dropped: the empty maps carry one placeholder point at ``(-1, -1)``.
* **Motion.** CL-CBS has no speed or acceleration limits (its costs are path lengths); the limits
  added here (``v_max`` 2 m/s, accelerations 1 m/s^2) are fleetplan's choice. The minimum turning
  radius of 3 m becomes ``curvature_max = 1/3`` 1/m, and reverse driving stays allowed.

:func:`convert_clcbs` checks the shape of the CL-CBS document itself (a bad field raises one
:class:`~fleetplan.io.errors.ScenarioError` naming it, e.g. ``agents[2].start: must be [x, y,
yaw]``); the document it returns is then validated as any other by the model
(:meth:`fleetplan.model.scenario.Scenario.from_dict`), which may still refuse an instance whose
discs leave the workspace or touch an obstacle; :func:`in_instance_terms` says so in the
instance's words.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleetplan.io.errors import ScenarioError

__all__ = [
    "CLCBS_DEFAULTS",
    "convert_clcbs",
    "heading_from_yaw",
    "in_instance_terms",
    "is_clcbs",
    "yaw_from_heading",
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

_AGENT_KEYS = ("name", "start", "goal")


@dataclass(frozen=True)
class Agent:
    """One CL-CBS agent: ``start`` and ``goal`` are ``[x m, y m, yaw rad]`` (yaw clockwise)."""

    name: str
    start: list[float]
    goal: list[float]


@dataclass(frozen=True)
class Instance:
    """A checked CL-CBS instance: the map ``[0, width] x [0, height]`` (m) and its points."""

    agents: list[Agent]
    width: float
    height: float
    points: list[tuple[float, float]]


def is_clcbs(data: Any) -> bool:
    """Whether a parsed document is a CL-CBS instance (top-level ``agents`` and ``map``, no
    ``vehicles``); the rule :func:`fleetplan.io.loader.scenario_document` dispatches on."""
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
    """A fleetplan scenario document (the schema of :mod:`fleetplan.model.scenario`) from a
    CL-CBS one.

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
    options = {
        "radius": radius,
        "min_separation": min_separation,
        "obstacle_radius": obstacle_radius,
        "v_max": v_max,
        "a_t_max": a_t_max,
        "a_r_max": a_r_max,
        "curvature_max": curvature_max,
    }
    _check_options(options, allow_reverse=allow_reverse, name=name)
    return _document(read_instance(data), options, allow_reverse, name)


def _check_options(
    values: Mapping[str, float | None], *, allow_reverse: Any = True, name: Any = None
) -> None:
    """Keyword arguments are the caller's input: check them once, with their own names.

    Raises ``ValueError`` for a bad number or name, ``TypeError`` for a non-bool
    ``allow_reverse``.
    """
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
    if not isinstance(allow_reverse, bool):
        raise TypeError(f"allow_reverse: must be True or False, got {allow_reverse!r}")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise ValueError(f"name: must be a non-empty string, got {name!r}")


def _document(
    instance: Instance, options: Mapping[str, Any], allow_reverse: bool, name: str | None
) -> dict[str, Any]:
    """The scenario document of a checked instance (keys in the order the file schema lists)."""
    width, height = instance.width, instance.height
    if name is None:
        name = f"clcbs-{_fmt(width)}x{_fmt(height)}-{len(instance.agents)}agents"
    r_obstacle = float(options["obstacle_radius"])
    # The empty maps list one placeholder point at (-1, -1); a disc wholly outside the
    # workspace can never be touched, so it is left out rather than carried as an obstacle.
    obstacles = [
        {"circle": {"center": [x, y], "radius": r_obstacle}}
        for x, y in instance.points
        if _disc_meets_box(x, y, r_obstacle, width, height)
    ]
    document: dict[str, Any] = {
        "name": name,
        "description": (
            f"CL-CBS instance: {_fmt(width)} m x {_fmt(height)} m map, "
            f"{len(instance.agents)} agents, {len(obstacles)} obstacles (heading = -yaw)"
        ),
        "workspace": [0.0, 0.0, width, height],
        "limits": _limits(options, allow_reverse),
    }
    if options["min_separation"] is not None:
        document["min_separation"] = float(options["min_separation"])
    radius = float(options["radius"])
    document["vehicles"] = [
        {
            "id": agent.name,
            "start": [agent.start[0], agent.start[1], heading_from_yaw(agent.start[2])],
            "goal": [agent.goal[0], agent.goal[1], heading_from_yaw(agent.goal[2])],
            "radius": radius,
        }
        for agent in instance.agents
    ]
    document["obstacles"] = obstacles
    return document


def _limits(options: Mapping[str, Any], allow_reverse: bool) -> dict[str, Any]:
    limits: dict[str, Any] = {key: float(options[key]) for key in ("v_max", "a_t_max", "a_r_max")}
    if options["curvature_max"] is not None:
        limits["curvature_max"] = float(options["curvature_max"])
    limits["allow_reverse"] = allow_reverse
    return limits


def _disc_meets_box(x: float, y: float, r: float, width: float, height: float) -> bool:
    """Whether the disc of radius ``r`` at ``(x, y)`` reaches into ``[0, W] x [0, H]``."""
    dx = max(0.0 - x, 0.0, x - width)
    dy = max(0.0 - y, 0.0, y - height)
    return math.hypot(dx, dy) < r


def in_instance_terms(err: ScenarioError) -> ScenarioError:
    """A scenario error of a converted instance in the instance's own words: vehicle i is
    agent i (``vehicles[3].start`` -> ``agents[3].start``)."""
    return ScenarioError(_agents_terms(err.field), _agents_terms(err.reason))


def _agents_terms(text: str) -> str:
    return re.sub(r"\bvehicles\[(\d+)\]", r"agents[\1]", text)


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


# --------------------------------------------------------------------------------------------
# Checking the instance
# --------------------------------------------------------------------------------------------


def read_instance(data: Any) -> Instance:
    """Check the CL-CBS document's shape; the first problem raises :class:`ScenarioError`."""
    if not isinstance(data, Mapping):
        raise ScenarioError("<document>", "a CL-CBS instance must be a mapping")
    unknown = _unknown_keys(data, ("agents", "map"))
    if unknown:
        raise ScenarioError(unknown[0], "unknown key (a CL-CBS instance has agents and map)")
    width, height, points = _read_map(data["map"])
    return Instance(_read_agents(data["agents"]), width, height, points)


def _read_map(cmap: Any) -> tuple[float, float, list[tuple[float, float]]]:
    """Width (m), height (m) and obstacle points of the ``map`` mapping."""
    if not isinstance(cmap, Mapping):
        raise ScenarioError("map", "must be a mapping with dimensions and obstacles")
    unknown = _unknown_keys(cmap, ("dimensions", "obstacles"))
    if unknown:
        raise ScenarioError(f"map.{unknown[0]}", "unknown key")
    if "dimensions" not in cmap:
        raise ScenarioError("map.dimensions", "required")
    dims = _number_list(cmap["dimensions"], 2)
    if dims is None or not (dims[0] > 0 and dims[1] > 0):
        raise ScenarioError("map.dimensions", "must be [W, H] with W > 0 and H > 0")
    return dims[0], dims[1], _read_points(cmap.get("obstacles"))


def _read_points(raw: Any) -> list[tuple[float, float]]:
    if raw is None:  # ``obstacles:`` with nothing after it in the empty maps
        return []
    if not isinstance(raw, (list, tuple)):
        raise ScenarioError("map.obstacles", "must be a list of [x, y]")
    points: list[tuple[float, float]] = []
    for k, item in enumerate(raw):
        xy = _number_list(item, 2)
        if xy is None:
            raise ScenarioError(f"map.obstacles[{k}]", "must be [x, y]")
        points.append((xy[0], xy[1]))
    return points


def _read_agents(raw: Any) -> list[Agent]:
    if not isinstance(raw, (list, tuple)) or not raw:
        raise ScenarioError("agents", "must be a non-empty list of {name, start, goal}")
    seen: dict[str, int] = {}  # name -> index of the agent that has it
    return [_read_agent(item, i, seen) for i, item in enumerate(raw)]


def _read_agent(agent: Any, i: int, seen: dict[str, int]) -> Agent:
    """Agent ``i``; its name is added to ``seen``, and one already there is refused."""
    where = f"agents[{i}]"
    if not isinstance(agent, Mapping):
        raise ScenarioError(where, "must be a mapping {name, start, goal}")
    for key in _AGENT_KEYS:
        if key not in agent:
            raise ScenarioError(f"{where}.{key}", "required")
    unknown = _unknown_keys(agent, _AGENT_KEYS)
    if unknown:
        raise ScenarioError(f"{where}.{unknown[0]}", "unknown key")
    name = agent["name"]
    if not isinstance(name, str) or not name.strip():
        raise ScenarioError(f"{where}.name", "must be a non-empty string")
    if name in seen:
        raise ScenarioError(f"{where}.name", f"duplicate name {name!r} (also agents[{seen[name]}])")
    seen[name] = i
    poses = []
    for key in ("start", "goal"):
        pose = _number_list(agent[key], 3)
        if pose is None:
            raise ScenarioError(f"{where}.{key}", "must be [x, y, yaw]")
        poses.append(pose)
    return Agent(name, poses[0], poses[1])


def _unknown_keys(mapping: Mapping[Any, Any], known: tuple[str, ...]) -> list[str]:
    return sorted(str(k) for k in mapping if k not in known)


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


def _fmt(x: float) -> str:
    return f"{x:.6g}"
