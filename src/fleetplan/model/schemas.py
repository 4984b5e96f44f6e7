"""JSON Schemas (draft 2020-12) of fleetplan's two documents, for editors, CI and other tools.

- ``scenario``: generated from the pydantic :class:`~fleetplan.model.scenario.Scenario` model,
  with the file forms of obstacles (``{circle: {...}}``, ``{polygon: [...]}``) and of the map
  (``map: site.yaml``). It checks the document's shape, types and ranges; what needs geometry
  or other files (a start inside an obstacle, two starts too close, the map's image) only the
  loader checks.
- ``result``: written out here to match the result format of :mod:`fleetplan.model.result`
  (``fleetplan.result/2``) exactly: every field the writer writes is required, and nothing else
  is allowed except inside ``planner``, which is free-form.

The repository keeps both under ``schemas/``; regenerate them from its root with
``python -c "from fleetplan.model.schemas import write_schema_files as w; w('schemas')"``.
"""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Any

from fleetplan.io.atomic import atomic_write_text
from fleetplan.io.compact import MAX_DECIMALS
from fleetplan.model.result import RESULT_FORMAT, SAMPLE_FIELDS
from fleetplan.model.scenario import MAX_VEHICLES, Scenario

__all__ = [
    "DIALECT",
    "SCHEMA_NAMES",
    "result_schema",
    "scenario_schema",
    "schema",
    "schema_text",
    "write_schema_files",
]

DIALECT = "https://json-schema.org/draft/2020-12/schema"
SCHEMA_NAMES = ("scenario", "result")


def schema(name: str) -> dict[str, Any]:
    """The schema called ``name`` (one of :data:`SCHEMA_NAMES`)."""
    if name == "scenario":
        return scenario_schema()
    if name == "result":
        return result_schema()
    raise ValueError(f"schema: unknown name {name!r}; known: {', '.join(SCHEMA_NAMES)}")


def schema_text(name: str) -> str:
    """The schema called ``name`` as the text of its file (2-space indents, final newline)."""
    return json.dumps(schema(name), indent=2, ensure_ascii=False) + "\n"


def write_schema_files(folder: str | os.PathLike[str]) -> list[Path]:
    """Write ``<name>.schema.json`` for every schema into ``folder`` (atomically, each)."""
    return [
        atomic_write_text(Path(folder) / f"{name}.schema.json", schema_text(name))
        for name in SCHEMA_NAMES
    ]


def scenario_schema() -> dict[str, Any]:
    """The scenario file's schema: the model's JSON Schema, with the forms a file uses where the
    models accept them through a before-validator, which pydantic cannot see."""
    generated = copy.deepcopy(Scenario.model_json_schema())
    defs = generated["$defs"]
    for name, file_form in _FILE_FORMS.items():
        defs[name] = file_form(defs[name])
    # Checked by a validator that runs before the items, so not in the generated schema.
    generated["properties"]["vehicles"].update(minItems=1, maxItems=MAX_VEHICLES)
    return {"$schema": DIALECT, "title": "fleetplan scenario", **generated}


def _circle_file_form(model: dict[str, Any]) -> dict[str, Any]:
    """``{circle: {center, radius}}``."""
    body = {k: v for k, v in model.items() if k not in ("title", "description")}
    return _wrapped("circle", body, model)


def _polygon_file_form(model: dict[str, Any]) -> dict[str, Any]:
    """``{polygon: [[x, y], ...]}``, at least three vertices."""
    vertices = {**model["properties"]["vertices"], "minItems": 3}
    vertices.pop("title", None)
    return _wrapped("polygon", vertices, model)


def _map_file_form(model: dict[str, Any]) -> dict[str, Any]:
    """``map: site.yaml`` is short for ``map: {file: site.yaml}``."""
    path = {"type": "string", "minLength": 1, "description": "the map YAML, relative path"}
    return {"anyOf": [path, model]}


_FILE_FORMS = {
    "Circle": _circle_file_form,
    "Polygon": _polygon_file_form,
    "MapSource": _map_file_form,
}


def _wrapped(key: str, body: dict[str, Any], model: dict[str, Any]) -> dict[str, Any]:
    """``{key: body}``, the one-key file form of an obstacle."""
    return {
        "title": model.get("title", key),
        "description": model.get("description", ""),
        "type": "object",
        "properties": {key: body},
        "required": [key],
        "additionalProperties": False,
    }


def result_schema() -> dict[str, Any]:
    """The schema of a result file in the current format (``fleetplan.result/2``)."""
    number = {"type": "number"}
    maybe = {"type": ["number", "null"], "description": "null: infinite or undefined"}
    return {
        "$schema": DIALECT,
        "title": "fleetplan result",
        "description": "A planned fleet trajectory, as written by `fleetplan plan` (SI units).",
        **_closed(
            format={"const": RESULT_FORMAT},
            scenario={"type": "string", "description": "the scenario's name"},
            feasible={"type": "boolean"},
            makespan={**maybe, "description": "s; null: infinite (no complete plan)"},
            closest_approach={**maybe, "description": "m, any pair; null: fewer than 2 vehicles"},
            dt={**number, "exclusiveMinimum": 0, "description": "s, spacing of the samples"},
            vehicles={"type": "array", "items": {"$ref": "#/$defs/vehicle"}},
            violations={"type": "array", "items": {"$ref": "#/$defs/violation"}},
            planner={"type": "object", "description": "the planner's settings and statistics"},
        ),
        "$defs": {"vehicle": _vehicle_schema(), "violation": _violation_schema()},
    }


def _closed(**properties: dict[str, Any]) -> dict[str, Any]:
    """An object with exactly these properties, all required."""
    return {
        "type": "object",
        "properties": properties,
        "required": list(properties),
        "additionalProperties": False,
    }


def _point(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "prefixItems": [item, item], "minItems": 2, "maxItems": 2}


def _vehicle_schema() -> dict[str, Any]:
    number = {"type": "number"}
    numbers = {"type": "array", "items": number}
    control_points = {"type": "array", "prefixItems": [_point(number)] * 4}
    samples = _closed(**_sample_columns(numbers))
    samples["description"] = (
        "one time grid for all vehicles; every column has its length, as a list of numbers or "
        "packed (large plans): integer steps of fixed decimals, t as its uniform grid"
    )
    return _closed(
        id={"type": "string", "minLength": 1},
        finish_time={"type": ["number", "null"], "description": "s; null: never"},
        departure={**number, "description": "s"},
        speed_scale=number,
        path_length={**number, "description": "m"},
        segments={
            "type": "array",
            "items": {**control_points, "minItems": 4, "maxItems": 4},
            "description": "cubic Bezier pieces, 4 control points [x, y] each (m)",
        },
        directions={"type": "array", "items": {"enum": [-1, 1]}, "description": "per piece"},
        samples=samples,
    )


def _sample_columns(numbers: dict[str, Any]) -> dict[str, Any]:
    """Each sample column: a list of numbers, or packed (see :mod:`fleetplan.io.compact`)."""
    whole = {"type": "integer"}
    steps = _closed(
        decimals={**whole, "minimum": 0, "maximum": MAX_DECIMALS},
        delta={"type": "array", "items": whole, "description": "first value, then steps"},
    )
    steps["description"] = "values round(x, decimals): cumsum(delta) / 10^decimals"
    grid = _closed(
        start={"type": "number"},
        stop={"type": "number"},
        count={**whole, "minimum": 0},
    )
    grid["description"] = "count values evenly spaced from start to stop (numpy.linspace)"
    columns = {name: {"anyOf": [numbers, steps]} for name in SAMPLE_FIELDS}
    columns["t"] = {"anyOf": [numbers, steps, grid]}
    return columns


def _violation_schema() -> dict[str, Any]:
    maybe = {"type": ["number", "null"]}
    return _closed(
        kind={"type": "string"},
        vehicles={"type": "array", "items": {"type": "string"}},
        time={**maybe, "description": "s"},
        position={**_point(maybe), "description": "m"},
        amount={**maybe, "description": "by how much the constraint is broken"},
        message={"type": "string"},
    )
