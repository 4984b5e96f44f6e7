"""The field types of the scenario schema and the frozen, strict, closed base of its models.

Types are strict: ``"2"`` is not a number and ``true`` is not 1 (an integer is fine where a
float is expected); every number must be finite. Coordinate lists check their length first, so
that the error says what the list holds.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import (
    AfterValidator,
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
)

from fleetplan.model.errors import fail, scenario_error

__all__ = [
    "Bounds",
    "Flag",
    "Name",
    "NonNegativeNumber",
    "Number",
    "Point",
    "Pose",
    "PositiveNumber",
    "SchemaModel",
    "Text",
    "vertex_list",
]


def _fixed_list(n: int, reason: str) -> BeforeValidator:
    """Check the length of a coordinate list first, so the error says what the list holds."""

    def check(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, (list, tuple)) or len(value) != n:
            fail(reason)
        return value

    return BeforeValidator(check)


def _not_blank(value: str) -> str:
    if not value.strip():
        fail("must not be blank")
    return value


def vertex_list(value: Any) -> Any:
    """A polygon's vertex list before its items are validated: at least three entries."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        fail("must be a list of at least 3 vertices [x, y]")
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


class SchemaModel(BaseModel):
    """Frozen, strict, closed: the common configuration of every scenario model.

    Constructing any model directly from Python raises :class:`ScenarioError`, like the loaders.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, /, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise scenario_error(exc) from None

    # Tell pydantic this __init__ only wraps the base one: nested models (a Vehicle inside a
    # Scenario) are then validated by pydantic-core directly, so their errors keep their full
    # location instead of surfacing as one opaque ValueError from this __init__.
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]
