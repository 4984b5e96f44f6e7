"""Scenario files: the fleet, its limits, the obstacles and the planner settings.

A scenario is one YAML (or JSON, which YAML reads too) mapping; every length is in metres, every
time in seconds, every angle in radians with headings measured from the x-axis::

    name: paper-three-vehicles          # required, non-empty
    description: free text              # optional
    workspace: [xmin, ymin, xmax, ymax] # optional; every start and goal disc must lie inside
    limits:                             # defaults for every vehicle
      v_max: 2.0                        # m/s, > 0, required
      a_t_max: 2.0                      # m/s^2 tangential, > 0, required
      a_r_max: 2.0                      # m/s^2 radial (centripetal), > 0, required
      friction_ellipse: false           # true: (a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1, eq. (24)
      yaw_rate_max: null                # rad/s, > 0 when given
      curvature_max: null               # 1/m, > 0 when given
      allow_reverse: false
    min_separation: 0.38                # m, centre to centre, every pair; null: sum of radii
    vehicles:                           # 1 to 1000 vehicles
      - id: v1                          # non-empty, unique
        start: [0.5, 0.0, 0.0]          # [x, y, heading]
        goal: [2.0, 2.0, 0.0]
        radius: 0.0                     # m, >= 0
        limits: {v_max: 1.5}            # optional per-vehicle override of any limit
    obstacles:                          # optional
      - circle: {center: [x, y], radius: r}
      - polygon: [[x, y], [x, y], [x, y]]   # simple, non-zero area, either orientation
    planner: {seed: 0, particles: 30, iterations: 50}  # optional, see PlannerConfig

Every mapping rejects unknown keys, every number must be finite, and types are strict: ``"2"``
is not a number and ``true`` is not 1 (an integer is fine where a float is expected). YAML 1.2
exponent floats such as ``1e-3`` (common in JSON) are read as numbers, not strings.

The check happens once, here, at the boundary: any problem raises one :class:`ScenarioError`
whose one-line message names the field, e.g. ``vehicles[1].limits.v_max: must be > 0``. Code
that receives a :class:`Scenario` may trust it.

A document with top-level ``agents`` and ``map`` (and no ``vehicles``) is a CL-CBS benchmark
instance; it is converted by :func:`fleetplan.io.clcbs.convert_clcbs` before validation.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import stat
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, NoReturn, Self

import numpy as np
import shapely
import yaml
from pydantic import (
    AfterValidator,
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Strict,
    Tag,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import ErrorDetails, PydanticCustomError
from shapely.validation import explain_validity

__all__ = [
    "MAX_DOCUMENT_BYTES",
    "MAX_VEHICLES",
    "Circle",
    "Limits",
    "LimitsOverride",
    "Obstacle",
    "PlannerConfig",
    "Polygon",
    "Scenario",
    "ScenarioError",
    "Vehicle",
    "load_document",
]

_log = logging.getLogger(__name__)

MAX_VEHICLES = 1000
MAX_DOCUMENT_BYTES = 20 * 1024 * 1024  # 20 MB: far above any real scenario, bounds memory and time

# Two starts (or goals) exactly at the separation distance are allowed; this absorbs the rounding
# of coordinates written with a few decimals.
_SEPARATION_TOLERANCE_M = 1e-9


# --------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------


class ScenarioError(ValueError):
    """A scenario (or its file) is unusable; ``str(err)`` is ``"<field>: <reason>"``, one line.

    ``field`` is the path of the offending value in the document (``vehicles[1].limits.v_max``)
    or, for problems with the file itself, the file name. ``ScenarioError("field: reason")``
    with a single argument splits at the first ``": "``.
    """

    def __init__(self, field: str, reason: str | None = None) -> None:
        if reason is None:
            field, sep, reason = field.partition(": ")
            if not sep:
                field, reason = "", field
        # One line, always: messages from YAML or shapely may carry newlines.
        self.field = " ".join(str(field).split())
        self.reason = " ".join(str(reason).split())
        message = f"{self.field}: {self.reason}" if self.field else self.reason
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.field, self.reason))

    @classmethod
    def from_validation_error(
        cls, exc: ValidationError, prefix: tuple[str | int, ...] = ()
    ) -> ScenarioError:
        """The first of pydantic's errors in our one-line form, counting the others."""
        errors = exc.errors(include_url=False, include_input=False)
        if not errors:  # pragma: no cover - pydantic never raises an empty ValidationError
            return cls("<document>", "invalid")
        first = errors[0]
        ctx = first.get("ctx") or {}
        field = _format_loc(prefix + tuple(first["loc"]))
        extra = ctx.get("field")
        if extra:
            field = f"{field}.{extra}" if field else str(extra)
        reason = _reason(first)
        more = len(errors) - 1 + int(ctx.get("more", 0))
        if more:
            reason += f" (and {more} more problem{'s' if more > 1 else ''})"
        return cls(field or "<document>", reason)


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_-]{1,40}")


def _format_loc(loc: tuple[str | int, ...]) -> str:
    """``('vehicles', 1, 'limits', 'v_max')`` -> ``vehicles[1].limits.v_max``."""
    out = ""
    previous: str | int | None = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part == "vertices" and previous == "polygon":
            # The file writes ``polygon: [[x, y], ...]``; ``vertices`` is only the model's name.
            pass
        elif _PLAIN_KEY.fullmatch(str(part)):
            out += f".{part}" if out else str(part)
        else:  # an odd key (blank, spaces, dots, very long): quote it so the path stays readable
            out += f"[{json.dumps(_short(str(part)))}]"
        previous = part
    return out


_SIMPLE_REASONS = {
    "missing": "required",
    "extra_forbidden": "unknown key",
    "invalid_key": "keys must be strings",
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "finite_number": "must be a finite number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be a string",
    "string_too_short": "must not be empty",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
    "dict_type": "must be a mapping",
    "tuple_type": "must be a list",
    "list_type": "must be a list",
}


def _reason(err: ErrorDetails) -> str:
    """Short English for one pydantic error."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    if "reason" in ctx:  # our own PydanticCustomError
        return str(ctx["reason"])
    if kind in _SIMPLE_REASONS:
        return _SIMPLE_REASONS[kind]
    if kind == "greater_than":
        return f"must be > {_fmt(ctx['gt'])}"
    if kind == "greater_than_equal":
        return f"must be >= {_fmt(ctx['ge'])}"
    if kind == "less_than":
        return f"must be < {_fmt(ctx['lt'])}"
    if kind == "less_than_equal":
        return f"must be <= {_fmt(ctx['le'])}"
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
        return "must be one of: " + ", ".join(choices)
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length')} entries"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length')} entries"
    message = str(err.get("msg", kind)).removeprefix("Value error, ")
    return message[:1].lower() + message[1:]


def _fail(reason: str, field: str | None = None, more: int = 0) -> NoReturn:
    """Raise inside a validator; ``field`` is relative to the validated value's location."""
    ctx: dict[str, Any] = {"reason": reason}
    if field:
        ctx["field"] = field
    if more:
        ctx["more"] = more
    raise PydanticCustomError("scenario", "{reason}", ctx)


# --------------------------------------------------------------------------------------------
# Field types
# --------------------------------------------------------------------------------------------


def _fixed_list(n: int, reason: str) -> BeforeValidator:
    """Check the length of a coordinate list first, so the error says what the list holds."""

    def check(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, (list, tuple)) or len(value) != n:
            _fail(reason)
        return value

    return BeforeValidator(check)


def _not_blank(value: str) -> str:
    if not value.strip():
        _fail("must not be blank")
    return value


Number = Annotated[float, Strict(), AllowInfNan(False)]
PositiveNumber = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0)]
NonNegativeNumber = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0)]
Flag = Annotated[bool, Strict()]
Text = Annotated[str, Strict()]
Name = Annotated[str, Strict(), Field(min_length=1), AfterValidator(_not_blank)]
Point = Annotated[tuple[Number, Number], _fixed_list(2, "must be a list of 2 numbers [x, y]")]
Pose = Annotated[
    tuple[Number, Number, Number], _fixed_list(3, "must be a list of 3 numbers [x, y, heading]")
]
Bounds = Annotated[
    tuple[Number, Number, Number, Number],
    _fixed_list(4, "must be a list of 4 numbers [xmin, ymin, xmax, ymax]"),
]


def _vertex_list(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        _fail("must be a list of at least 3 vertices [x, y]")
    return value


class _Model(BaseModel):
    """Frozen, strict, closed: the common configuration of every scenario model.

    Constructing any model directly from Python raises :class:`ScenarioError`, like the loaders.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ScenarioError.from_validation_error(exc) from None

    # Tell pydantic this __init__ only wraps the base one: nested models (a Vehicle inside a
    # Scenario) are then validated by pydantic-core directly, so their errors keep their full
    # location instead of surfacing as one opaque ValueError from this __init__.
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]


# --------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------


class Limits(_Model):
    """Kinematic limits of one vehicle (SI units).

    ``v_max`` (m/s) bounds the speed, ``a_t_max`` the tangential and ``a_r_max`` the radial
    (centripetal, ``v^2 * curvature``) acceleration (m/s^2). With ``friction_ellipse`` the two
    accelerations share one budget, ``(a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1`` (paper eq. 24);
    otherwise each is bounded on its own (a box). ``yaw_rate_max`` (rad/s) and ``curvature_max``
    (1/m) are optional extra bounds; ``allow_reverse`` lets the planner drive backwards.
    """

    v_max: PositiveNumber
    a_t_max: PositiveNumber
    a_r_max: PositiveNumber
    friction_ellipse: Flag = False
    yaw_rate_max: PositiveNumber | None = None
    curvature_max: PositiveNumber | None = None
    allow_reverse: Flag = False


class LimitsOverride(_Model):
    """A vehicle's departures from the scenario's default :class:`Limits`.

    An absent key inherits the default. ``yaw_rate_max: null`` or ``curvature_max: null`` removes
    that bound for this vehicle; ``null`` for the other keys is an error (they always exist).
    """

    v_max: PositiveNumber | None = None
    a_t_max: PositiveNumber | None = None
    a_r_max: PositiveNumber | None = None
    friction_ellipse: Flag | None = None
    yaw_rate_max: PositiveNumber | None = None
    curvature_max: PositiveNumber | None = None
    allow_reverse: Flag | None = None

    @field_validator("v_max", "a_t_max", "a_r_max", "friction_ellipse", "allow_reverse")
    @classmethod
    def _no_null(cls, value: Any) -> Any:
        # Defaults are not validated, so this only sees an explicit null.
        if value is None:
            _fail("must not be null (leave the key out to use the default)")
        return value

    def applied_to(self, defaults: Limits) -> Limits:
        """``defaults`` with the keys given in this override replaced."""
        return defaults.model_copy(update=self.model_dump(exclude_unset=True))


class Circle(_Model):
    """A disc obstacle; ``center`` (m) and ``radius`` (m, > 0). File form ``{circle: {...}}``."""

    center: Point
    radius: PositiveNumber

    @model_validator(mode="before")
    @classmethod
    def _unwrap(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and len(data) == 1 and "circle" in data:
            return data["circle"]
        return data

    def shapely(self) -> shapely.Polygon:
        """The disc as a polygon (64 segments per quarter circle)."""
        return shapely.Point(self.center).buffer(self.radius, quad_segs=64)

    def to_dict(self) -> dict[str, Any]:
        """File form: ``{"circle": {"center": [x, y], "radius": r}}``."""
        return {"circle": {"center": list(self.center), "radius": self.radius}}


class Polygon(_Model):
    """A simple polygon obstacle, vertices ``(x, y)`` in m, either orientation.

    File form ``{polygon: [[x, y], ...]}``; at least 3 vertices, no self-intersection, non-zero
    area.
    """

    vertices: Annotated[tuple[Point, ...], BeforeValidator(_vertex_list)]

    @model_validator(mode="before")
    @classmethod
    def _unwrap(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and len(data) == 1 and "polygon" in data:
            return {"vertices": data["polygon"]}
        return data

    @field_validator("vertices")
    @classmethod
    def _simple(cls, vertices: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        try:
            with np.errstate(all="ignore"):  # coordinates near 1e308 overflow inside GEOS
                shape = shapely.Polygon(vertices)
                valid, area = bool(shape.is_valid), float(shape.area)
        except (shapely.errors.ShapelyError, ValueError) as exc:
            _fail(f"not a usable polygon ({exc})")
        if not valid:
            with np.errstate(all="ignore"):
                why = explain_validity(shape)
            _fail(f"must be a simple polygon ({why})")
        if not area > 0.0:
            _fail("must have non-zero area")
        return vertices

    def shapely(self) -> shapely.Polygon:
        return shapely.Polygon(self.vertices)

    def to_dict(self) -> dict[str, Any]:
        """File form: ``{"polygon": [[x, y], ...]}``."""
        return {"polygon": [list(v) for v in self.vertices]}


def _obstacle_kind(value: Any) -> str | None:
    """Which model an obstacle entry is; the tag doubles as its name in error paths."""
    if isinstance(value, Circle):
        return "circle"
    if isinstance(value, Polygon):
        return "polygon"
    if isinstance(value, Mapping):
        if len(value) == 1 and ("circle" in value or "polygon" in value):
            return next(iter(value))
        if "vertices" in value:  # model form, as from Python
            return "polygon"
        if "center" in value:
            return "circle"
    return None


Obstacle = Annotated[
    Annotated[Circle, Tag("circle")] | Annotated[Polygon, Tag("polygon")],
    Discriminator(
        _obstacle_kind,
        custom_error_type="obstacle_kind",
        custom_error_message="{reason}",
        custom_error_context={
            "reason": "must be {circle: {center: [x, y], radius: r}} or {polygon: [[x, y], ...]}"
        },
    ),
]


class Vehicle(_Model):
    """One vehicle: ``start`` and ``goal`` poses ``(x m, y m, heading rad)``, disc ``radius``."""

    id: Name
    start: Pose
    goal: Pose
    radius: NonNegativeNumber = 0.0
    limits: LimitsOverride | None = None


class PlannerConfig(_Model):
    """Settings of the path planner (particle swarm over Bezier paths) and its cost.

    Attributes:
        seed: seed of the ``numpy.random.Generator`` behind every random draw (int >= 0).
        particles: swarm size (int >= 2).
        iterations: swarm iterations (int >= 1).
        method: ``"joint"`` optimises all vehicles in one swarm, ``"prioritized"`` one vehicle
            at a time against the already planned ones, ``"auto"`` lets the planner choose.
        cost: ``"makespan"`` minimises the latest finish time (plus conflict penalties);
            ``"paper"`` is the paper's eq. (1) with the weights ``k_*`` below.
        c0: inertia weight of the swarm update (>= 0).
        c1: cognitive (own best) acceleration coefficient (>= 0).
        c2: social (swarm best) acceleration coefficient (>= 0).
        velocity_clamp: largest particle step per iteration, as a fraction of each variable's
            range, in (0, 1].
        timing: whether to also search departure delays and speed scales: ``"on"``,
            ``"off"``, or ``"auto"`` (the planner decides).
        nodes_per_piece: samples per Bezier piece for the velocity profile (int >= 8).
        dt_check: time step (s) of the separation and clearance checks (> 0).
        time_limit: wall-clock budget (s, > 0), or ``None`` for no limit.
        k_t: eq. (1) weight of the travel time (>= 0).
        k_nd_restricted: eq. (1) weight of intrusions into the restricted (collision) zone.
        k_nd_safe: eq. (1) weight of intrusions into the safety zone (>= 0).
    """

    seed: Annotated[int, Strict(), Field(ge=0)] = 0
    particles: Annotated[int, Strict(), Field(ge=2)] = 30
    iterations: Annotated[int, Strict(), Field(ge=1)] = 50
    method: Literal["auto", "joint", "prioritized"] = "auto"
    cost: Literal["makespan", "paper"] = "makespan"
    c0: NonNegativeNumber = 1.0
    c1: NonNegativeNumber = 2.0
    c2: NonNegativeNumber = 2.0
    velocity_clamp: Annotated[float, Strict(), AllowInfNan(False), Field(gt=0, le=1)] = 0.2
    timing: Literal["auto", "off", "on"] = "auto"
    nodes_per_piece: Annotated[int, Strict(), Field(ge=8)] = 48
    dt_check: PositiveNumber = 0.02
    time_limit: PositiveNumber | None = None
    k_t: NonNegativeNumber = 1.0
    k_nd_restricted: NonNegativeNumber = 1000.0
    k_nd_safe: NonNegativeNumber = 10.0


class Scenario(_Model):
    """A validated planning problem; see the module docstring for the file schema."""

    name: Name
    description: Text = ""
    workspace: Bounds | None = None
    limits: Limits
    min_separation: NonNegativeNumber | None = None
    vehicles: tuple[Vehicle, ...]
    obstacles: tuple[Obstacle, ...] = ()
    planner: PlannerConfig = Field(default_factory=PlannerConfig)

    # -- field checks ------------------------------------------------------------------------

    @field_validator("description", "obstacles", "planner", mode="before")
    @classmethod
    def _null_is_default(cls, value: Any, info: ValidationInfo) -> Any:
        # ``description:`` with nothing after it is null in YAML; read it as "not given".
        if value is None:
            return {"description": "", "obstacles": (), "planner": {}}[info.field_name]
        return value

    @field_validator("vehicles", mode="before")
    @classmethod
    def _vehicle_count(cls, value: Any) -> Any:
        # Checked before the items so that a huge list is refused without validating it.
        if isinstance(value, (list, tuple)):
            if not value:
                _fail("must list at least one vehicle")
            if len(value) > MAX_VEHICLES:
                _fail(f"at most {MAX_VEHICLES} vehicles (got {len(value)})")
        return value

    @field_validator("workspace")
    @classmethod
    def _ordered_bounds(cls, value: tuple[float, float, float, float] | None) -> Any:
        if value is not None and not (value[0] < value[2] and value[1] < value[3]):
            _fail("must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")
        return value

    # -- cross-field checks ------------------------------------------------------------------

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        checks: tuple[Callable[[], tuple[int, tuple[str, str] | None]], ...] = (
            self._check_ids,
            self._check_moves,
            self._check_workspace,
            self._check_obstacles,
            lambda: self._check_separation("start"),
            lambda: self._check_separation("goal"),
        )
        total, first = 0, None
        with np.errstate(over="ignore", invalid="ignore"):  # huge but finite coordinates
            for check in checks:
                count, problem = check()
                total += count
                first = first or problem
        if first is not None:
            _fail(first[1], field=first[0], more=total - 1)
        return self

    def _check_moves(self) -> tuple[int, tuple[str, str] | None]:
        """A goal pose equal to the start pose leaves nothing to plan: refused, not guessed at."""
        count, first = 0, None
        for i, v in enumerate(self.vehicles):
            same_place = math.hypot(v.goal[0] - v.start[0], v.goal[1] - v.start[1]) <= 1e-9
            turn = abs(math.remainder(v.goal[2] - v.start[2], 2 * math.pi))
            if same_place and turn <= 1e-9:
                count += 1
                if first is None:
                    first = (
                        f"vehicles[{i}].goal",
                        (
                            "equals its start pose: a vehicle that stays put needs no plan "
                            "(remove it, or model it as a circle obstacle)"
                        ),
                    )
        return count, first

    def _check_ids(self) -> tuple[int, tuple[str, str] | None]:
        seen: dict[str, int] = {}
        count, first = 0, None
        for i, vehicle in enumerate(self.vehicles):
            if vehicle.id in seen:
                count += 1
                if first is None:
                    first = (
                        f"vehicles[{i}].id",
                        f"duplicate id {_short(vehicle.id)!r} (also vehicles[{seen[vehicle.id]}])",
                    )
            else:
                seen[vehicle.id] = i
        return count, first

    def _poses(self) -> np.ndarray:
        """Start and goal positions, shape ``(V, 2, 2)``: vehicle, (start, goal), (x, y)."""
        return np.array([[v.start[:2], v.goal[:2]] for v in self.vehicles], dtype=float)

    def _radii(self) -> np.ndarray:
        return np.array([v.radius for v in self.vehicles], dtype=float)

    def _check_workspace(self) -> tuple[int, tuple[str, str] | None]:
        if self.workspace is None:
            return 0, None
        xmin, ymin, xmax, ymax = self.workspace
        p, r = self._poses(), self._radii()[:, None]
        outside = (
            (p[..., 0] - r < xmin)
            | (p[..., 0] + r > xmax)
            | (p[..., 1] - r < ymin)
            | (p[..., 1] + r > ymax)
        )  # (V, 2)
        if not outside.any():
            return 0, None
        i, which = np.argwhere(outside)[0]
        bounds = ", ".join(_fmt(b) for b in self.workspace)
        return int(outside.sum()), (
            f"vehicles[{i}].{('start', 'goal')[which]}",
            f"disc leaves workspace [{bounds}]",
        )

    def _check_obstacles(self) -> tuple[int, tuple[str, str] | None]:
        if not self.obstacles:
            return 0, None
        p, r = self._poses(), self._radii()[:, None]
        overlap = np.zeros(p.shape[:2] + (len(self.obstacles),), dtype=bool)  # (V, 2, O)
        for k, obstacle in enumerate(self.obstacles):
            if isinstance(obstacle, Circle):
                gap = np.hypot(p[..., 0] - obstacle.center[0], p[..., 1] - obstacle.center[1])
                overlap[..., k] = gap < obstacle.radius + r
            else:
                shape = obstacle.shapely()
                flat = p.reshape(-1, 2)
                inside = shapely.contains_xy(shape, flat[:, 0], flat[:, 1])
                gap = shapely.distance(shape, shapely.points(flat))
                overlap[..., k] = (inside | (gap < np.repeat(r, 2, axis=1).ravel())).reshape(
                    p.shape[:2]
                )
        if not overlap.any():
            return 0, None
        i, which, k = np.argwhere(overlap)[0]
        return int(overlap.sum()), (
            f"vehicles[{i}].{('start', 'goal')[which]}",
            f"disc of radius {_fmt(self.vehicles[i].radius)} m overlaps obstacles[{k}]",
        )

    def _check_separation(
        self, which: Literal["start", "goal"]
    ) -> tuple[int, tuple[str, str] | None]:
        p = self._poses()[:, 0 if which == "start" else 1]  # (V, 2)
        gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])  # (V, V)
        required = self.separation_matrix()
        # Lower triangle: row j > column i, so the first hit names the later vehicle.
        close = np.tril(gap < required - _SEPARATION_TOLERANCE_M, k=-1)
        if not close.any():
            return 0, None
        j, i = np.argwhere(close)[0]
        d, s = float(gap[j, i]), float(required[j, i])
        d_text, s_text = _fmt_apart(d, s)
        rule = (
            f"min_separation {s_text} m"
            if self.min_separation is not None
            else f"the sum of radii {s_text} m"
        )
        return int(close.sum()), (
            f"vehicles[{j}].{which}",
            f"{d_text} m from vehicles[{i}].{which}, closer than {rule}",
        )

    # -- loading -----------------------------------------------------------------------------

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Scenario:
        """Read a YAML or JSON scenario file; every problem raises :class:`ScenarioError`.

        A CL-CBS instance is named after the file's stem, as :func:`fleetplan.io.clcbs.load_scenario`
        names it (so a plan of it and the file it came from match).
        """
        data = load_document(path)
        return cls._from_document(data, source=_source_name(path), stem=Path(path).stem)

    @classmethod
    def from_text(cls, text: str) -> Scenario:
        """Parse a scenario from YAML or JSON text."""
        if not isinstance(text, str):
            raise ScenarioError("<text>", f"must be a str, got {type(text).__name__}")
        if len(text) > MAX_DOCUMENT_BYTES:
            raise ScenarioError("<text>", f"longer than {MAX_DOCUMENT_BYTES // 2**20} MB")
        return cls._from_document(_parse_mapping(text, "<text>"), source="<text>")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """Validate an already parsed document (the file schema)."""
        return cls._from_document(data, source="<document>")

    @classmethod
    def _from_document(cls, data: Any, source: str, stem: str | None = None) -> Scenario:
        if not isinstance(data, Mapping):
            raise ScenarioError(source, f"top level must be a mapping, got {_type_name(data)}")
        try:
            if "agents" in data and "map" in data and "vehicles" not in data:
                data = _convert_clcbs(data, source, stem or None)
            return cls.model_validate(dict(data))
        except ValidationError as exc:
            raise ScenarioError.from_validation_error(exc) from None
        except ScenarioError:
            raise
        except RecursionError:
            raise ScenarioError(source, "nesting too deep") from None
        except Exception as exc:
            # A bug in these validators; still keep the promise of a single error type.
            _log.exception("internal error while validating a scenario")
            raise ScenarioError(
                source, f"internal error ({type(exc).__name__}: {exc}); please report this bug"
            ) from exc

    # -- queries -----------------------------------------------------------------------------

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(v.id for v in self.vehicles)

    def vehicle_limits(self, i: int) -> Limits:
        """The limits of ``vehicles[i]``: the defaults with its override applied."""
        override = self.vehicles[i].limits
        return self.limits if override is None else override.applied_to(self.limits)

    def separation(self, i: int, j: int) -> float:
        """Least allowed centre distance (m) of vehicles ``i`` and ``j``; 0 for ``i == j``.

        ``min_separation`` when given, otherwise the sum of the two radii (discs may touch).
        """
        indices = range(len(self.vehicles))
        if indices[i] == indices[j]:  # also raises IndexError for a bad index
            return 0.0
        if self.min_separation is not None:
            return self.min_separation
        return self.vehicles[i].radius + self.vehicles[j].radius

    def separation_matrix(self) -> np.ndarray:
        """:meth:`separation` for every pair; shape ``(V, V)``, symmetric, zero diagonal."""
        if self.min_separation is not None:
            required = np.full((len(self.vehicles),) * 2, self.min_separation, dtype=float)
        else:
            r = self._radii()
            required = r[:, None] + r[None, :]
        np.fill_diagonal(required, 0.0)
        return required

    # -- writing -----------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The scenario in the file schema (JSON/YAML-ready); ``from_dict`` reads it back equal."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        if self.workspace is not None:
            out["workspace"] = list(self.workspace)
        out["limits"] = self.limits.model_dump(mode="json")
        if self.min_separation is not None:
            out["min_separation"] = self.min_separation
        out["vehicles"] = [_vehicle_dict(v) for v in self.vehicles]
        out["obstacles"] = [o.to_dict() for o in self.obstacles]
        out["planner"] = self.planner.model_dump(mode="json")
        return out

    def with_planner(self, **overrides: Any) -> Scenario:
        """A copy with some :class:`PlannerConfig` fields replaced (validated)."""
        try:
            planner = PlannerConfig.model_validate({**self.planner.model_dump(), **overrides})
        except ValidationError as exc:
            raise ScenarioError.from_validation_error(exc, prefix=("planner",)) from None
        # The planner takes no part in the cross-field checks, so a copy stays valid.
        return self.model_copy(update={"planner": planner})


def _vehicle_dict(vehicle: Vehicle) -> dict[str, Any]:
    out: dict[str, Any] = {
        "id": vehicle.id,
        "start": list(vehicle.start),
        "goal": list(vehicle.goal),
        "radius": vehicle.radius,
    }
    if vehicle.limits is not None:
        # Only the keys that were given: an absent key means "inherit", a null one "no bound".
        out["limits"] = vehicle.limits.model_dump(mode="json", exclude_unset=True)
    return out


# --------------------------------------------------------------------------------------------
# Reading documents
# --------------------------------------------------------------------------------------------


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """``yaml.safe_load`` plus YAML 1.2 exponent floats (``1e-3``), which JSON writers emit.

    libyaml (CSafeLoader) also caps nesting depth, so deep documents fail cleanly instead of
    exhausting the stack; the pure-Python fallback raises RecursionError, which we convert.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _parse_yaml(text: str, source: str) -> Any:
    if text.lstrip().startswith("{"):
        # JSON is YAML, except that YAML rejects JSON's UTF-16 surrogate-pair escapes
        # ("\ud83d\ude80", what json.dumps writes for an emoji): JSON goes to json first.
        try:
            return json.loads(text, parse_constant=_reject_constant)
        except (ValueError, RecursionError):
            pass  # not strict JSON: let YAML read it and report
    try:
        return yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader: no arbitrary objects
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = " ".join(p for p in (exc.problem, exc.context) if p) or "syntax error"
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        if "nesting depth" in what:
            raise ScenarioError(source, f"YAML nesting too deep{where}") from None
        raise ScenarioError(source, f"invalid YAML{where}: {what}") from None
    except yaml.reader.ReaderError as exc:
        raise ScenarioError(
            source, f"invalid YAML at character {exc.position}: {exc.reason}"
        ) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, f"invalid YAML: {exc}") from None
    except RecursionError:
        raise ScenarioError(source, "YAML nesting too deep") from None
    except Exception as exc:  # e.g. a date 2024-13-45 or an int with 10^5 digits
        raise ScenarioError(source, f"invalid YAML: {exc}") from exc


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a finite number")


def load_document(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and parse a YAML/JSON file into a mapping; every I/O or parse problem raises
    :class:`ScenarioError` whose field is the file name."""
    if not isinstance(path, (str, os.PathLike)):
        raise ScenarioError("<file>", f"path must be a str or os.PathLike, got {_type_name(path)}")
    source = _source_name(path)
    try:
        file = Path(path)
        info = file.stat()
        if stat.S_ISDIR(info.st_mode):
            raise ScenarioError(source, "is a directory, not a scenario file")
        if not stat.S_ISREG(info.st_mode):
            raise ScenarioError(source, "is not a regular file")
        if info.st_size > MAX_DOCUMENT_BYTES:
            raise ScenarioError(source, _too_large(info.st_size))
        with file.open("rb") as fh:
            raw = fh.read(MAX_DOCUMENT_BYTES + 1)  # +1: notice a file that grew meanwhile
    except ScenarioError:
        raise
    except FileNotFoundError:
        raise ScenarioError(source, "no such file") from None
    except (OSError, ValueError) as exc:  # permissions, a NUL in the path, ...
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ScenarioError(source, f"cannot read file: {reason}") from None
    if len(raw) > MAX_DOCUMENT_BYTES:
        raise ScenarioError(source, _too_large(len(raw)))
    if b"\x00" in raw:
        raise ScenarioError(source, "binary data, not YAML or JSON text (contains NUL bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError(source, "not valid UTF-8 text") from None
    return _parse_mapping(text, source)


def _parse_mapping(text: str, source: str) -> dict[str, Any]:
    data = _parse_yaml(text, source)
    if data is None:
        raise ScenarioError(source, "empty document")
    if not isinstance(data, dict):
        raise ScenarioError(source, f"top level must be a mapping, got {_type_name(data)}")
    return data


def _convert_clcbs(data: Mapping[str, Any], source: str, name: str | None) -> Mapping[str, Any]:
    """Hand a CL-CBS benchmark instance to :mod:`fleetplan.io.clcbs` (imported only when needed);
    ``name``: the scenario's name, None for the converter's default."""
    try:
        from fleetplan.io.clcbs import convert_clcbs
    except ModuleNotFoundError as exc:
        if exc.name == "fleetplan.io.clcbs":
            raise ScenarioError(source, "CL-CBS instances are not supported yet") from None
        raise ScenarioError(source, f"CL-CBS support is unavailable ({exc})") from None
    except ImportError as exc:
        raise ScenarioError(source, f"CL-CBS support is unavailable ({exc})") from None
    try:
        converted = convert_clcbs(data) if name is None else convert_clcbs(data, name=name)
    except ScenarioError:
        raise
    except Exception as exc:
        raise ScenarioError(
            source, f"cannot convert CL-CBS instance ({type(exc).__name__}: {exc})"
        ) from exc
    if not isinstance(converted, Mapping):
        raise ScenarioError(source, "CL-CBS conversion did not produce a mapping")
    return converted


# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def _source_name(path: str | os.PathLike[str]) -> str:
    try:
        return os.fsdecode(path)
    except (TypeError, ValueError):
        return "<file>"


def _too_large(size: int) -> str:
    return f"file is larger than {MAX_DOCUMENT_BYTES // 2**20} MB ({size} bytes)"


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    return type(value).__name__


def _fmt(x: float) -> str:
    """A number for messages: ``10.0`` -> ``10``, ``0.1200000001`` -> ``0.12``."""
    return f"{x:.6g}"


def _short(text: str, limit: int = 40) -> str:
    """Keep messages one readable line even when a key or id is a megabyte long."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fmt_apart(a: float, b: float) -> tuple[str, str]:
    """Format two different numbers with enough digits that they do not print the same."""
    for digits in range(3, 18):
        left, right = f"{a:.{digits}g}", f"{b:.{digits}g}"
        if left != right or a == b:
            return left, right
    return repr(a), repr(b)
