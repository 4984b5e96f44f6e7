"""Obstacles of the scenario schema: discs and simple polygons, in their file forms."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

import numpy as np
import shapely
from pydantic import BeforeValidator, Discriminator, Tag, field_validator, model_validator
from shapely.validation import explain_validity

from fleetplan.model.errors import fail
from fleetplan.model.fields import Point, PositiveNumber, SchemaModel, vertex_list

__all__ = ["Circle", "Obstacle", "Polygon"]


class Circle(SchemaModel):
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


class Polygon(SchemaModel):
    """A simple polygon obstacle, vertices ``(x, y)`` in m, either orientation.

    File form ``{polygon: [[x, y], ...]}``; at least 3 vertices, no self-intersection, non-zero
    area.
    """

    vertices: Annotated[tuple[Point, ...], BeforeValidator(vertex_list)]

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
            fail(f"not a usable polygon ({exc})")
        if not valid:
            with np.errstate(all="ignore"):
                why = explain_validity(shape)
            fail(f"must be a simple polygon ({why})")
        if not area > 0.0:
            fail("must have non-zero area")
        return vertices

    def shapely(self) -> shapely.Polygon:
        return shapely.Polygon(self.vertices)

    def to_dict(self) -> dict[str, Any]:
        """File form: ``{"polygon": [[x, y], ...]}``."""
        return {"polygon": [list(v) for v in self.vertices]}


def obstacle_kind(value: Any) -> str | None:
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
        obstacle_kind,
        custom_error_type="obstacle_kind",
        custom_error_message="{reason}",
        custom_error_context={
            "reason": "must be {circle: {center: [x, y], radius: r}} or {polygon: [[x, y], ...]}"
        },
    ),
]
