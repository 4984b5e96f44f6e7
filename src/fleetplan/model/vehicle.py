"""One vehicle of the scenario schema: its start and goal poses, its body (a disc ``radius`` or a
rectangular :class:`Footprint`) and its limits.

A footprint is the rectangle ``x in [-rear, front]``, ``y in [-width/2, width/2]`` in the body
frame: x along the body heading (the path tangent forwards, the opposite in reverse), the pose
(the reference point, e.g. a car's rear axle) at the origin. Its methods are plain numpy, so every
layer above the model can use them.
"""

from __future__ import annotations

import math
from typing import Any, Self

import numpy as np
from pydantic import model_validator

from fleetplan.model.errors import fail
from fleetplan.model.fields import Name, NonNegativeNumber, Pose, PositiveNumber, SchemaModel
from fleetplan.model.limits import LimitsOverride

__all__ = ["MAX_COVERING_DISCS", "Footprint", "Vehicle"]

#: The most discs :meth:`Footprint.covering` uses (a long, thin body gets this many).
MAX_COVERING_DISCS = 6


class Footprint(SchemaModel):
    """A rectangular body (m): ``front`` ahead of the pose, ``rear`` behind it, ``width`` across.

    ``front >= 0``, ``rear >= 0``, ``front + rear > 0``, ``width > 0``.
    """

    front: NonNegativeNumber
    rear: NonNegativeNumber
    width: PositiveNumber

    @model_validator(mode="after")
    def _has_length(self) -> Self:
        if not self.front + self.rear > 0:
            fail("front + rear must be > 0")
        return self

    @property
    def length(self) -> float:
        """``front + rear`` (m)."""
        return self.front + self.rear

    @property
    def reach(self) -> float:
        """The largest distance (m) from the pose to a point of the body (a corner's)."""
        return math.hypot(max(self.front, self.rear), self.width / 2)

    def corners(self) -> np.ndarray:
        """The corners in the body frame, counter-clockwise from the front right; shape (4, 2)."""
        half = self.width / 2
        return np.array(
            [[self.front, -half], [self.front, half], [-self.rear, half], [-self.rear, -half]]
        )

    def corners_at(self, poses: Any) -> np.ndarray:
        """The corners placed at ``poses`` ``(..., 3)`` (x m, y m, heading rad); shape
        ``(..., 4, 2)``, counter-clockwise."""
        p = np.asarray(poses, dtype=float)
        c, s = np.cos(p[..., 2])[..., None], np.sin(p[..., 2])[..., None]  # (..., 1)
        u, v = self.corners().T  # (4,) each
        x = p[..., 0:1] + c * u - s * v
        y = p[..., 1:2] + s * u + c * v
        return np.stack([x, y], axis=-1)

    def covering(self) -> tuple[np.ndarray, float]:
        """Discs centred on the body axis that together cover the rectangle.

        Returns ``(offsets, radius)``: offsets (m) along body x, shape ``(n,)``, and one radius
        (m). The length is cut into ``n = clip(ceil(length / width), 1, 6)`` equal pieces and
        each piece is covered by its circumscribed disc, radius ``hypot(length / (2n), width /
        2)``.
        """
        n = int(np.clip(math.ceil(self.length / self.width), 1, MAX_COVERING_DISCS))
        piece = self.length / n
        offsets = -self.rear + piece * (np.arange(n) + 0.5)
        return offsets, math.hypot(piece / 2, self.width / 2)

    def to_dict(self) -> dict[str, float]:
        """File form: ``{"front": F, "rear": B, "width": W}``."""
        return {"front": self.front, "rear": self.rear, "width": self.width}


class Vehicle(SchemaModel):
    """One vehicle: ``start`` and ``goal`` poses ``(x m, y m, heading rad)`` and its body, a disc
    of ``radius`` (m) or a rectangular ``footprint``, never both.

    A vehicle that gives neither takes the scenario's default ``footprint`` if it has one (see
    :meth:`fleetplan.model.scenario.Scenario.vehicle_footprint`), else it is a disc of radius 0.
    """

    id: Name
    start: Pose
    goal: Pose
    radius: NonNegativeNumber = 0.0
    footprint: Footprint | None = None
    limits: LimitsOverride | None = None

    @model_validator(mode="after")
    def _one_body(self) -> Self:
        if self.footprint is not None and self.radius_given:
            fail("give radius or footprint, not both")
        return self

    @property
    def radius_given(self) -> bool:
        """Whether ``radius`` was given explicitly (a disc, whatever the scenario's default)."""
        return "radius" in self.model_fields_set

    def to_dict(self) -> dict[str, Any]:
        """File form: ``footprint`` for a rectangle, else ``radius``; ``limits`` holds only the
        keys given (absent: inherit, null: no bound)."""
        out: dict[str, Any] = {"id": self.id, "start": list(self.start), "goal": list(self.goal)}
        if self.footprint is not None:
            out["footprint"] = self.footprint.to_dict()
        else:
            out["radius"] = self.radius
        if self.limits is not None:
            out["limits"] = self.limits.model_dump(mode="json", exclude_unset=True)
        return out
