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
* **Body.** CL-CBS's car by default: ``footprint {front: 2.0, rear: 1.0, width: 2.0}``, the
  rectangle reaching 2 m ahead of the pose (the rear axle), 1 m behind it, 2 m wide, and no
  ``min_separation``: the bodies themselves must never overlap, as in CL-CBS's precise build
  (``PRCISE_COLLISION``, which compares the rectangles). ``clcbs_rule=True`` adds CL-CBS's fast
  default rule as well (``agentCollision`` in its ``cl_cbs.cpp``): rear axles at least
  ``sqrt((2 LF)^2 + W^2) = 4.4721`` m apart, as ``min_separation``. ``radius=R`` is the older
  disc conversion instead: every vehicle a disc of radius R on its pose, ``min_separation`` 2R.
* **Obstacles.** Each point is a disc of 0.8 m, as in CL-CBS. Discs wholly outside the map are
  dropped: the empty maps carry one placeholder point at ``(-1, -1)``. CL-CBS does not check its
  start and goal states, and some put a car body within 0.8 m of a point (197 of the 3000
  instances): an obstacle that a start or goal body comes closer to than its radius is converted
  with its radius shrunk to that clearance less 1 cm (never below 0.1 m; one closer still is left
  as it is, and validation refuses the instance naming it).
* **Map edges.** Many starts and goals put a car corner on the map edge (1144 of the 3000
  instances within 1 cm of it), and CL-CBS's yaws are rounded (3.14, 1.57), so 939 put it up to
  1.6 mm past the edge. An edge that a start or goal body comes closer to than 1 cm, or crosses
  by at most 1 cm, is moved out to leave 1 cm (the plan's continuous-time bound needs room to
  leave a pose touching a wall); a body farther out is left for validation to refuse.
* **Motion.** CL-CBS has no speed or acceleration limits (its costs are path lengths); the limits
  added here (``v_max`` 2 m/s, accelerations 1 m/s^2) are fleetplan's choice. The minimum turning
  radius of 3 m becomes ``curvature_max = 1/3`` 1/m, and reverse driving stays allowed.

What was adjusted is logged as one warning, written into the ``description``, and listed by
:attr:`Conversion.adjustments` (then :attr:`fleetplan.model.scenario.Scenario.adjustments`),
each an :class:`Adjustment` naming the scenario field (``obstacles[3].radius``,
``workspace[0]``), its old and new value and why.

:func:`convert_clcbs` checks the shape of the CL-CBS document itself (a bad field raises one
:class:`~fleetplan.io.errors.ScenarioError` naming it, e.g. ``agents[2].start: must be [x, y,
yaw]``); the document it returns is then validated as any other by the model
(:meth:`fleetplan.model.scenario.Scenario.from_dict`), which may still refuse an instance whose
bodies leave the workspace or overlap an obstacle or each other; :func:`in_instance_terms` says
so in the instance's words.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from fleetplan.io.errors import ScenarioError

__all__ = [
    "CLCBS_DEFAULTS",
    "CLCBS_FOOTPRINT",
    "CLCBS_RULE_SEPARATION",
    "CLEARANCE_MARGIN_M",
    "MIN_SHRUNK_RADIUS_M",
    "Adjustment",
    "Conversion",
    "body_extents",
    "body_gaps",
    "car_corners",
    "check_clcbs_options",
    "clcbs_conversion",
    "convert_clcbs",
    "heading_from_yaw",
    "in_instance_terms",
    "is_clcbs",
    "yaw_from_heading",
]

_log = logging.getLogger(__name__)

#: CL-CBS's car (m): 2 m ahead of the rear axle (LF), 1 m behind it (LB), 2 m wide.
CLCBS_FOOTPRINT: dict[str, float] = {"front": 2.0, "rear": 1.0, "width": 2.0}
#: CL-CBS's default conflict rule (m): rear axles closer than sqrt((2 LF)^2 + W^2) = sqrt(20).
CLCBS_RULE_SEPARATION = 4.4721
#: What the conversion leaves between a start or goal body and an obstacle or the map edge that
#: it comes closer to (m); the plan's continuous-time bound needs some room there.
CLEARANCE_MARGIN_M = 0.01
#: An obstacle is never shrunk below this radius (m).
MIN_SHRUNK_RADIUS_M = 0.1

#: Keyword defaults of :func:`convert_clcbs` (SI units); the CLI shows these in its help.
CLCBS_DEFAULTS: dict[str, Any] = {
    "radius": None,  # m: None, every vehicle CL-CBS's car (CLCBS_FOOTPRINT); a disc of it
    "min_separation": None,  # m between poses: none; 2 x radius for discs; see clcbs_rule
    "clcbs_rule": False,  # True: min_separation CLCBS_RULE_SEPARATION, CL-CBS's fast rule
    "obstacle_radius": 0.8,  # m: CL-CBS's own obstacle radius
    "v_max": 2.0,  # m/s
    "a_t_max": 1.0,  # m/s^2
    "a_r_max": 1.0,  # m/s^2
    "curvature_max": 1.0 / 3.0,  # 1/m: CL-CBS's minimum turning radius of 3 m
    "allow_reverse": True,  # CL-CBS has reverse motion primitives
}

_AGENT_KEYS = ("name", "start", "goal")


@dataclass(frozen=True)
class Adjustment:
    """One number the conversion changed so that the start and goal bodies fit: the scenario
    ``field`` (``obstacles[3].radius``, ``workspace[0]``) from ``old`` to ``new`` (m), and the
    ``reason`` (which body came how close, in the instance's terms)."""

    field: str
    old: float
    new: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"field", "old", "new", "reason"}``."""
        return asdict(self)

    def __str__(self) -> str:
        return f"{self.field} {_fmt(self.old)} -> {_fmt(self.new)} m ({self.reason})"


@dataclass(frozen=True)
class Conversion:
    """What :func:`clcbs_conversion` returns: the scenario ``document`` and what it adjusted."""

    document: dict[str, Any]
    adjustments: tuple[Adjustment, ...] = ()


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


def convert_clcbs(data: Mapping[str, Any], **options: Any) -> dict[str, Any]:
    """The scenario document of :func:`clcbs_conversion` (same keywords), without the list of
    what it adjusted (the warning and the description still say it)."""
    return clcbs_conversion(data, **options).document


def clcbs_conversion(
    data: Mapping[str, Any],
    *,
    radius: float | None = CLCBS_DEFAULTS["radius"],
    min_separation: float | None = CLCBS_DEFAULTS["min_separation"],
    clcbs_rule: bool = CLCBS_DEFAULTS["clcbs_rule"],
    obstacle_radius: float = CLCBS_DEFAULTS["obstacle_radius"],
    v_max: float = CLCBS_DEFAULTS["v_max"],
    a_t_max: float = CLCBS_DEFAULTS["a_t_max"],
    a_r_max: float = CLCBS_DEFAULTS["a_r_max"],
    curvature_max: float | None = CLCBS_DEFAULTS["curvature_max"],
    allow_reverse: bool = CLCBS_DEFAULTS["allow_reverse"],
    name: str | None = None,
) -> Conversion:
    """A fleetplan scenario document (the schema of :mod:`fleetplan.model.scenario`) from a
    CL-CBS one, and what it adjusted so that the start and goal bodies fit.

    Vehicles are named by the agents' ``name``; poses ``[x, y, yaw]`` become ``[x, y, heading]``
    with ``heading = -yaw`` in ``(-pi, pi]``. Every vehicle is CL-CBS's car (the document's
    ``footprint``, :data:`CLCBS_FOOTPRINT`), or with ``radius`` (m) a disc of that radius
    centred on its pose. ``min_separation`` (m, between poses) defaults to none for the car
    (its bodies must not overlap), to ``2 * radius`` for discs, and to
    :data:`CLCBS_RULE_SEPARATION` with ``clcbs_rule`` (which cannot be combined with an
    explicit ``min_separation``). Point obstacles become circles of ``obstacle_radius`` (m),
    leaving out those wholly outside the map (CL-CBS's empty maps hold one at ``(-1, -1)``),
    and shrunk where a start or goal body comes closer; the workspace is ``[0, 0, W, H]``, an
    edge moved out where a start or goal body touches it (see the module docstring). ``curvature_max`` (1/m) ``None`` means no curvature bound.
    ``name`` is the scenario's name (callers pass the file stem); without it a name is made from
    the map size and agent count.

    Raises :class:`ScenarioError` naming the CL-CBS field that is malformed, and ``ValueError``
    (``TypeError`` for ``allow_reverse`` and ``clcbs_rule``) for a bad keyword argument. The
    returned document is not yet validated as a scenario.
    """
    given = {k: v for k, v in locals().items() if k != "data"}
    options = check_clcbs_options(**given)
    return _document(read_instance(data), options, options["allow_reverse"], name)


def check_clcbs_options(**options: Any) -> dict[str, Any]:
    """The keywords of :func:`clcbs_conversion` (without ``data``) checked, completed with the
    defaults, and ``min_separation`` resolved (2 x ``radius`` for discs,
    :data:`CLCBS_RULE_SEPARATION` with ``clcbs_rule``).

    Raises ``TypeError`` for an unknown keyword or a non-bool ``allow_reverse`` or
    ``clcbs_rule``, ``ValueError`` for a bad value; a batch checks its options with this before
    any task runs.
    """
    unknown = sorted(set(options) - set(CLCBS_DEFAULTS) - {"name"})
    if unknown:
        known = ", ".join([*CLCBS_DEFAULTS, "name"])
        raise TypeError(f"{unknown[0]}: unknown CL-CBS conversion option; known: {known}")
    values = {**CLCBS_DEFAULTS, "name": None, **options}
    numbers = ("radius", "min_separation", "obstacle_radius", "v_max", "a_t_max", "a_r_max")
    _check_options(
        {k: values[k] for k in (*numbers, "curvature_max")},
        allow_reverse=values["allow_reverse"],
        name=values["name"],
    )
    if not isinstance(values["clcbs_rule"], bool):
        raise TypeError(f"clcbs_rule: must be True or False, got {values['clcbs_rule']!r}")
    if values["clcbs_rule"] and values["min_separation"] is not None:
        raise ValueError(
            f"min_separation: clcbs_rule sets it ({CLCBS_RULE_SEPARATION} m); give one or the other"
        )
    if values["clcbs_rule"]:
        values["min_separation"] = CLCBS_RULE_SEPARATION
    elif values["min_separation"] is None and values["radius"] is not None:
        values["min_separation"] = 2.0 * values["radius"]
    return values


def _check_options(
    values: Mapping[str, float | None], *, allow_reverse: Any = True, name: Any = None
) -> None:
    """Keyword arguments are the caller's input: check them once, with their own names.

    Raises ``ValueError`` for a bad number or name, ``TypeError`` for a non-bool
    ``allow_reverse``.
    """
    may_be_none = {"radius", "min_separation", "curvature_max"}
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
) -> Conversion:
    """The scenario document of a checked instance (keys in the order the file schema lists)."""
    if name is None:
        name = f"clcbs-{_fmt(instance.width)}x{_fmt(instance.height)}-{len(instance.agents)}agents"
    radius = None if options["radius"] is None else float(options["radius"])
    poses = np.array(_poses(instance.agents), dtype=float).reshape(-1, 3)  # (2A, 3)
    workspace, moved = _workspace(instance, poses, radius)
    obstacles, shrunk = _obstacles(instance, poses, radius, float(options["obstacle_radius"]))
    adjustments = moved + shrunk
    document: dict[str, Any] = {
        "name": name,
        "description": _description(instance, len(obstacles), radius, adjustments),
        "workspace": workspace,
        "limits": _limits(options, allow_reverse),
    }
    if radius is None:
        document["footprint"] = dict(CLCBS_FOOTPRINT)
    if options["min_separation"] is not None:
        document["min_separation"] = float(options["min_separation"])
    body = {} if radius is None else {"radius": radius}
    plain = poses.tolist()  # floats, not numpy's: the document is written as YAML or JSON
    document["vehicles"] = [
        {"id": agent.name, "start": plain[2 * i], "goal": plain[2 * i + 1], **body}
        for i, agent in enumerate(instance.agents)
    ]
    document["obstacles"] = obstacles
    if adjustments:
        _log.warning("%s: %s", name, _adjusted_text(adjustments))
    return Conversion(document, adjustments)


def _poses(agents: list[Agent]) -> list[tuple[float, float, float]]:
    """Start and goal poses ``(x, y, heading)`` of every agent, start then goal: ``2A`` poses."""
    return [
        (pose[0], pose[1], heading_from_yaw(pose[2]))
        for agent in agents
        for pose in (agent.start, agent.goal)
    ]


def _pose_name(n: int) -> str:
    """Pose ``n`` of :func:`_poses` in the instance's terms (``agents[3].goal``)."""
    return f"agents[{n // 2}].{('start', 'goal')[n % 2]}"


def _workspace(
    instance: Instance, poses: np.ndarray, radius: float | None
) -> tuple[list[float], tuple[Adjustment, ...]]:
    """The map ``[0, 0, W, H]``, each edge that a start or goal body (``poses`` ``(2A, 3)``)
    comes closer to than ``CLEARANCE_MARGIN_M``, or crosses by at most that, moved out to leave
    that margin. CL-CBS's yaws are rounded (3.14, 1.57), so a car meant to touch the edge crosses
    it by up to 1.6 mm; a body farther out is left for validation to refuse."""
    bounds = [0.0, 0.0, instance.width, instance.height]
    extents = body_extents(poses, radius)  # (2A, 4)
    adjustments = []
    for k in range(4):
        outward = -1.0 if k < 2 else 1.0
        n = int(np.argmax(outward * extents[:, k]))
        past = outward * (extents[n, k] - bounds[k])  # > 0: outside the map
        if not -CLEARANCE_MARGIN_M < past <= CLEARANCE_MARGIN_M:
            continue
        exact = bounds[k] + outward * (past + CLEARANCE_MARGIN_M)
        # Rounded outwards to the micrometre, so that the file stays readable.
        new = (math.floor if outward < 0 else math.ceil)(exact * 1e6) / 1e6
        axis = "xy"[k % 2]
        reason = f"{_pose_name(n)} body reaches {axis} = {_fmt(extents[n, k])} m"
        adjustments.append(Adjustment(f"workspace[{k}]", bounds[k], new, reason))
        bounds[k] = new
    return bounds, tuple(adjustments)


def _obstacles(
    instance: Instance, poses: np.ndarray, radius: float | None, r_obstacle: float
) -> tuple[list[dict[str, Any]], tuple[Adjustment, ...]]:
    """The circle obstacles of the instance's points, each shrunk where a start or goal body
    (``poses`` ``(2A, 3)``; a disc of ``radius``, else CL-CBS's car) comes closer than it."""
    # The empty maps list one placeholder point at (-1, -1); a disc wholly outside the
    # workspace can never be touched, so it is left out rather than carried as an obstacle.
    kept = [
        k
        for k, (x, y) in enumerate(instance.points)
        if _disc_meets_box(x, y, r_obstacle, instance.width, instance.height)
    ]
    points = np.array([instance.points[k] for k in kept], dtype=float).reshape(-1, 2)
    gaps = body_gaps(poses, points, radius)  # (2A, O)
    obstacles, adjustments = [], []
    for index, k in enumerate(kept):
        r = r_obstacle
        n = int(np.argmin(gaps[:, index])) if len(poses) else 0
        clearance = float(gaps[n, index]) if len(poses) else math.inf
        # Closer than MIN_SHRUNK_RADIUS_M: left as it is, for validation to refuse.
        if MIN_SHRUNK_RADIUS_M <= clearance < r_obstacle:
            # Rounded down to the micrometre, so that the file stays readable.
            r = max(math.floor((clearance - CLEARANCE_MARGIN_M) * 1e6) / 1e6, MIN_SHRUNK_RADIUS_M)
            reason = f"{_pose_name(n)} body {_fmt(clearance)} m from map.obstacles[{k}]"
            adjustments.append(Adjustment(f"obstacles[{index}].radius", r_obstacle, r, reason))
        obstacles.append({"circle": {"center": list(instance.points[k]), "radius": r}})
    return obstacles, tuple(adjustments)


def car_corners(poses: np.ndarray) -> np.ndarray:
    """Corners of CL-CBS's car (:data:`CLCBS_FOOTPRINT`) at ``poses`` ``(N, 3)`` (x, y,
    heading); shape ``(N, 4, 2)``, counter-clockwise from the front right."""
    front, rear, half = (
        CLCBS_FOOTPRINT["front"],
        CLCBS_FOOTPRINT["rear"],
        CLCBS_FOOTPRINT["width"] / 2,
    )
    u = np.array([front, front, -rear, -rear])
    v = np.array([-half, half, half, -half])
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])  # (N, 1)
    x = poses[:, 0:1] + c * u - s * v
    y = poses[:, 1:2] + s * u + c * v
    return np.stack([x, y], axis=-1)


def body_extents(poses: np.ndarray, radius: float | None = None) -> np.ndarray:
    """``[xmin, ymin, xmax, ymax]`` (m) of the body at every pose ``(N, 3)``: a disc of
    ``radius``, or CL-CBS's car for None; shape ``(N, 4)``."""
    if radius is not None:
        xy = poses[:, :2]
        return np.concatenate([xy - radius, xy + radius], axis=1)
    corners = car_corners(poses)
    return np.concatenate([corners.min(axis=1), corners.max(axis=1)], axis=1)


def body_gaps(poses: np.ndarray, points: np.ndarray, radius: float | None = None) -> np.ndarray:
    """Distance (m) from every body at ``poses`` ``(N, 3)`` (x, y, heading) to every point
    ``(O, 2)``, 0 for a point inside; shape ``(N, O)``. A body is a disc of ``radius``, or
    CL-CBS's car (:data:`CLCBS_FOOTPRINT`) for None."""
    d = points[None, :, :] - poses[:, None, :2]  # (N, O, 2)
    if radius is not None:
        return np.maximum(np.hypot(d[..., 0], d[..., 1]) - radius, 0.0)
    c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])  # (N, 1)
    u = c * d[..., 0] + s * d[..., 1]  # body frame: along the heading
    v = -s * d[..., 0] + c * d[..., 1]
    front, rear, width = (CLCBS_FOOTPRINT[k] for k in ("front", "rear", "width"))
    gx = np.maximum(np.maximum(-rear - u, u - front), 0.0)
    gy = np.maximum(np.abs(v) - width / 2, 0.0)
    return np.hypot(gx, gy)


def _description(
    instance: Instance,
    n_obstacles: int,
    radius: float | None,
    adjustments: tuple[Adjustment, ...],
) -> str:
    body = "CL-CBS's car" if radius is None else f"discs of {_fmt(radius)} m"
    text = (
        f"CL-CBS instance: {_fmt(instance.width)} m x {_fmt(instance.height)} m map, "
        f"{len(instance.agents)} agents ({body}), {n_obstacles} obstacles (heading = -yaw)"
    )
    if adjustments:
        text += "; " + _adjusted_text(adjustments)
    return text


def _adjusted_text(adjustments: tuple[Adjustment, ...], shown: int = 5) -> str:
    """One line naming what was adjusted (the first ``shown`` of them)."""
    items = [str(a) for a in adjustments[:shown]]
    if len(adjustments) > shown:
        items.append(f"and {len(adjustments) - shown} more")
    return "adjusted to fit the start and goal bodies: " + ", ".join(items)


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
