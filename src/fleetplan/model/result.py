"""Plan results: frozen containers and their JSON round trip (the files are written and read by
:mod:`fleetplan.io.results`; the JSON Schema of the layout is
:func:`fleetplan.model.schemas.result_schema`).

The JSON layout (``format: fleetplan.result/2``)::

    {"format": "fleetplan.result/2", "scenario": "<name>", "feasible": true,
     "makespan": 2.41, "closest_approach": 0.52, "dt": 0.01,
     "vehicles": [{"id": "v1", "finish_time": 2.41, "departure": 0.0, "speed_scale": 1.0,
                   "path_length": 3.2,
                   "segments": [[[x, y], [x, y], [x, y], [x, y]], ...],
                   "directions": [1, ...],
                   "samples": {"t": [], "x": [], "y": [], "heading": [],
                               "v": [], "a_t": [], "a_r": []}}],
     "violations": [{"kind": "separation", "vehicles": ["v1", "v2"], "time": 1.2,
                     "position": [x, y], "amount": 0.03, "message": "..."}],
     "planner": {"seed": 0, "evaluations": 1500, "wall_time_s": 0.2, ...}}

``samples`` share one uniform time grid from 0 to the makespan for all vehicles. ``v`` is the
signed speed along the body heading (negative when reversing), ``a_t`` the tangential and ``a_r``
the signed radial (centripetal) acceleration, all in SI units. ``closest_approach`` (m) is the
smallest centre-to-centre distance of any pair over the plan, ``null`` with fewer than two
vehicles (standard JSON has no Infinity; every non-finite number is written as ``null``).

Large plans (more than :data:`PACK_FROM_SAMPLES` vehicle samples) are written with their
samples packed (:mod:`fleetplan.io.compact`): each column rounded to the decimals of
:data:`SAMPLE_DECIMALS` and written as integer steps, ``{"decimals": 10, "delta": [...]}``,
and ``t`` as ``{"start": 0.0, "stop": <makespan>, "count": K}``; the same format ``/2``, whose
readers take both layouts, column by column. ``Plan.to_json(path, samples=...)`` chooses.
A path ending in ``.gz`` (``r.json.gz``) is written gzip-compressed, and every reader
(:func:`load_result`, hence ``verify``, ``plot`` and ``animate``) takes gzip files as they are.

Format history: ``/1`` called ``closest_approach`` ``min_separation``, the name a scenario uses
for the required distance. ``/1`` files are still read: see :func:`upgrade_document`. Writing is always ``/2``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fleetplan.io.compact import MAX_DECIMALS, pack_column, pack_grid, unpack_column
from fleetplan.io.errors import ResultError
from fleetplan.io.results import read_json, read_result_json, write_json

if TYPE_CHECKING:
    import pandas

__all__ = [
    "PACK_FROM_SAMPLES",
    "RESULT_FORMAT",
    "RESULT_FORMATS_V1",
    "SAMPLE_DECIMALS",
    "SAMPLE_ENCODINGS",
    "SAMPLE_FIELDS",
    "Plan",
    "ResultError",
    "Samples",
    "VehicleTrajectory",
    "Violation",
    "load_result",
    "time_decimals",
    "upgrade_document",
]

RESULT_FORMAT = "fleetplan.result/2"
#: Read and upgraded to ``/2`` on loading.
RESULT_FORMATS_V1 = ("fleetplan.result/1",)
SAMPLE_FIELDS = ("t", "x", "y", "heading", "v", "a_t", "a_r")
#: How samples are written: ``exact`` (lists of floats, bit for bit) or ``packed`` (rounded to
#: :data:`SAMPLE_DECIMALS`, as integer steps); ``auto`` packs plans past PACK_FROM_SAMPLES.
SAMPLE_ENCODINGS = ("exact", "packed", "auto")
#: Vehicles x samples above which ``auto`` packs: about 13 MB of exact JSON.
PACK_FROM_SAMPLES = 100_000
#: Decimal places of the packed columns, each well inside what the verifier resolves:
#: positions to 1e-10 m (an error of 5e-11 m, 1/20 of the 1e-9 m position noise its finite
#: differences allow for), heading to 1e-9 rad (its pose check allows 1e-6 rad), speed and
#: accelerations to 1e-6 (the reported-speed check allows 1e-3 m/s; a_t, a_r are only
#: measured). ``t`` is packed losslessly as its linspace grid, else see :func:`time_decimals`.
SAMPLE_DECIMALS = {"x": 10, "y": 10, "heading": 9, "v": 6, "a_t": 6, "a_r": 6}


@dataclass(frozen=True)
class Samples:
    """One vehicle's trajectory on the plan's common time grid; every array has shape ``(K,)``."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a_t: np.ndarray
    a_r: np.ndarray

    @property
    def positions(self) -> np.ndarray:
        """Shape ``(K, 2)``."""
        return np.stack([self.x, self.y], axis=-1)

    def to_dict(self, packed: bool = False) -> dict[str, Any]:
        """Every column as a list of floats, or ``packed`` (see the module docstring)."""
        if not packed:
            return {
                name: np.asarray(getattr(self, name), dtype=float).tolist()
                for name in SAMPLE_FIELDS
            }
        t = np.asarray(self.t, dtype=float)
        out: dict[str, Any] = {"t": pack_grid(t) or pack_column(t, time_decimals(t))}
        for name, decimals in SAMPLE_DECIMALS.items():
            out[name] = pack_column(getattr(self, name), decimals)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Samples:
        """The samples of either layout, column by column (``ValueError`` for a bad one)."""
        return cls(**{name: unpack_column(data[name], f"samples.{name}") for name in SAMPLE_FIELDS})


@dataclass(frozen=True)
class VehicleTrajectory:
    """The plan of one vehicle.

    ``segments`` has shape ``(n_pieces, 4, 2)``: the cubic Bezier pieces of its path, in order.
    ``directions`` holds +1 (forward) or -1 (reverse) per piece.
    """

    id: str
    finish_time: float
    segments: np.ndarray
    samples: Samples
    directions: tuple[int, ...] = ()
    departure: float = 0.0
    speed_scale: float = 1.0
    path_length: float = 0.0

    def to_dict(self, packed: bool = False) -> dict[str, Any]:
        """The JSON object of this vehicle; its samples ``packed`` or exact."""
        directions = list(self.directions) or [1] * len(self.segments)
        return {
            "id": self.id,
            "finish_time": _finite_or_none(self.finish_time),
            "departure": float(self.departure),
            "speed_scale": float(self.speed_scale),
            "path_length": float(self.path_length),
            "segments": np.asarray(self.segments, dtype=float).tolist(),
            "directions": [int(d) for d in directions],
            "samples": self.samples.to_dict(packed),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleTrajectory:
        segments = np.asarray(data["segments"], dtype=float).reshape(-1, 4, 2)
        directions = tuple(int(d) for d in data.get("directions") or [1] * len(segments))
        return cls(
            id=str(data["id"]),
            finish_time=_number(data["finish_time"], float("inf")),
            segments=segments,
            samples=Samples.from_dict(data["samples"]),
            directions=directions,
            departure=float(data.get("departure", 0.0)),
            speed_scale=float(data.get("speed_scale", 1.0)),
            path_length=float(data.get("path_length", 0.0)),
        )


@dataclass(frozen=True)
class Violation:
    """One broken constraint in a plan, located in time and space."""

    kind: str  # "separation", "obstacle", "workspace", "curvature", ...
    vehicles: tuple[str, ...]
    time: float
    position: tuple[float, float]
    amount: float  # by how much (m, or the limit's unit) the constraint is broken
    message: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "vehicles": list(self.vehicles),
            "time": _finite_or_none(self.time),
            "position": [_finite_or_none(self.position[0]), _finite_or_none(self.position[1])],
            "amount": _finite_or_none(self.amount),
            "message": self.message,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Violation:
        pos = data.get("position") or [None, None]
        return cls(
            kind=str(data["kind"]),
            vehicles=tuple(data.get("vehicles", ())),
            time=_number(data.get("time")),
            position=(_number(pos[0]), _number(pos[1])),
            amount=_number(data.get("amount"), 0.0),
            message=str(data.get("message", "")),
        )


@dataclass(frozen=True)
class Plan:
    """A planned fleet trajectory: what ``fleetplan.plan`` returns and ``plan`` writes."""

    scenario: str
    feasible: bool
    makespan: float
    # The closest centre-to-centre approach of any pair over the plan (m; inf for one vehicle).
    # The field keeps its old name for the callers; the JSON calls it ``closest_approach``.
    min_separation: float
    dt: float
    vehicles: tuple[VehicleTrajectory, ...]
    planner: dict[str, Any] = field(default_factory=dict)
    violations: tuple[Violation, ...] = ()

    @property
    def closest_approach(self) -> float:
        """The closest centre-to-centre approach of any pair over the plan (m), ``inf`` with
        fewer than two vehicles: :attr:`min_separation` under its name in the result file."""
        return self.min_separation

    def vehicle(self, vehicle_id: str) -> VehicleTrajectory:
        for traj in self.vehicles:
            if traj.id == vehicle_id:
                return traj
        raise KeyError(vehicle_id)

    def samples_frame(self) -> pandas.DataFrame:
        """Every vehicle's samples as one long-format table, one row per vehicle and sample
        (vehicles in plan order, each in time order) with the columns ``vehicle`` (the id),
        ``t``, ``x``, ``y``, ``heading``, ``v``, ``a_t``, ``a_r`` (float64; s, m, m, rad, m/s,
        m/s^2, m/s^2). Needs pandas (the ``fleetplan[frame]`` extra).
        """
        try:
            import pandas
        except ImportError as exc:
            raise ImportError(
                "Plan.samples_frame() needs pandas: pip install 'fleetplan[frame]'"
            ) from exc
        counts = [len(v.samples.t) for v in self.vehicles]
        ids = np.array([v.id for v in self.vehicles], dtype=object)
        columns: dict[str, np.ndarray] = {"vehicle": np.repeat(ids, counts)}
        for name in SAMPLE_FIELDS:
            arrays = [np.asarray(getattr(v.samples, name), dtype=float) for v in self.vehicles]
            columns[name] = np.concatenate(arrays or [np.zeros(0)])
        return pandas.DataFrame(columns)

    @property
    def sample_count(self) -> int:
        """Samples over all vehicles (vehicles x time steps)."""
        return sum(len(v.samples.t) for v in self.vehicles)

    def to_dict(self, samples: str = "exact") -> dict[str, Any]:
        """The result document; ``samples``: one of :data:`SAMPLE_ENCODINGS`."""
        packed = self._packs(samples)
        return {
            "format": RESULT_FORMAT,
            "scenario": self.scenario,
            "feasible": bool(self.feasible),
            "makespan": _finite_or_none(self.makespan),
            "closest_approach": _finite_or_none(self.min_separation),  # null: fewer than 2
            "dt": float(self.dt),
            "vehicles": [v.to_dict(packed) for v in self.vehicles],
            "violations": [v.to_dict() for v in self.violations],
            "planner": _jsonable(self.planner),
        }

    def to_json(self, path: str | os.PathLike[str], samples: str = "auto") -> Path:
        """Write the plan atomically: a temporary file in the same folder, then a rename;
        gzip-compressed when ``path`` ends in ``.gz``. ``samples`` (one of
        :data:`SAMPLE_ENCODINGS`): ``auto`` writes them exactly, bit for bit, unless the plan
        has more than :data:`PACK_FROM_SAMPLES` samples, which are packed."""
        return write_json(path, self.to_dict(samples))

    def _packs(self, samples: str) -> bool:
        if samples not in SAMPLE_ENCODINGS:
            raise ValueError(
                f"samples: expected one of {', '.join(SAMPLE_ENCODINGS)}, got {samples!r}"
            )
        return samples == "packed" or (samples == "auto" and self.sample_count > PACK_FROM_SAMPLES)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Plan:
        """The plan in a result document of format ``/2`` or ``/1`` (see the module docstring)."""
        data = upgrade_document(data)
        return cls(
            scenario=str(data["scenario"]),
            feasible=bool(data["feasible"]),
            makespan=_number(data["makespan"], float("inf")),
            min_separation=_number(data["closest_approach"], float("inf")),
            dt=float(data["dt"]),
            vehicles=tuple(VehicleTrajectory.from_dict(v) for v in data["vehicles"]),
            planner=dict(data.get("planner", {})),
            violations=tuple(Violation.from_dict(v) for v in data.get("violations", [])),
        )

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> Plan:
        return cls.from_dict(read_json(path))


def upgrade_document(data: dict[str, Any]) -> dict[str, Any]:
    """A result document in the current format: a ``/2`` one as it is, a ``/1`` one as a copy
    with ``min_separation`` renamed ``closest_approach`` (the one field ``/2`` renamed).

    Raises ``ValueError`` (``"format: ..."``) for any other format, ``KeyError`` for a ``/1``
    document without ``min_separation``.
    """
    found = data.get("format")
    if found == RESULT_FORMAT:
        return data
    if found not in RESULT_FORMATS_V1:
        raise ValueError(f"format: expected {RESULT_FORMAT!r} (or a /1 result), got {found!r}")
    upgraded = {k: v for k, v in data.items() if k != "min_separation"}
    upgraded["format"] = RESULT_FORMAT
    upgraded["closest_approach"] = data["min_separation"]
    return upgraded


def time_decimals(t: np.ndarray) -> int:
    """Decimal places that keep the grid ``t`` ``(K,)`` within ``1e-11`` of its step (the
    verifier's grid check allows ``1e-9``): ``ceil(11 - log10(step))``, at most
    :data:`~fleetplan.io.compact.MAX_DECIMALS`."""
    steps = np.diff(np.asarray(t, dtype=float))
    step = float(np.min(steps)) if steps.size and np.all(steps > 0) else 1.0
    return int(min(MAX_DECIMALS, max(0, math.ceil(11.0 - math.log10(step)))))


def _finite_or_none(x: float) -> float | None:
    """Standard JSON has no NaN or Infinity: a non-finite number is written as null."""
    x = float(x)
    return x if np.isfinite(x) else None


def _number(x: Any, default: float = float("nan")) -> float:
    """Inverse of :func:`_finite_or_none`; null reads as ``default``."""
    return default if x is None else float(x)


def _jsonable(value: Any) -> Any:
    if isinstance(value, float):
        return _finite_or_none(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return value


def load_result(path: str | os.PathLike[str]) -> Plan:
    """Read a result JSON written by ``fleetplan plan``; every problem is a :class:`ResultError`."""
    p = Path(path)
    data = read_result_json(p, RESULT_FORMAT)
    try:
        plan = Plan.from_dict(data)
    except KeyError as exc:
        raise ResultError(f"{p}: missing field {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ResultError(f"{p}: {exc}") from None
    lengths = {len(v.samples.t) for v in plan.vehicles}
    for v in plan.vehicles:
        sizes = {len(getattr(v.samples, f)) for f in SAMPLE_FIELDS}
        if len(sizes) != 1:
            raise ResultError(f"{p}: vehicles[{v.id}].samples: arrays of different lengths")
    if len(lengths) > 1:
        raise ResultError(f"{p}: vehicles do not share one time grid")
    return plan
