"""One vehicle of the scenario schema: its start and goal poses, disc radius and limits."""

from __future__ import annotations

from typing import Any

from fleetplan.model.fields import Name, NonNegativeNumber, Pose, SchemaModel
from fleetplan.model.limits import LimitsOverride

__all__ = ["Vehicle"]


class Vehicle(SchemaModel):
    """One vehicle: ``start`` and ``goal`` poses ``(x m, y m, heading rad)``, disc ``radius``."""

    id: Name
    start: Pose
    goal: Pose
    radius: NonNegativeNumber = 0.0
    limits: LimitsOverride | None = None

    def to_dict(self) -> dict[str, Any]:
        """File form; ``limits`` holds only the keys given (absent: inherit, null: no bound)."""
        out: dict[str, Any] = {
            "id": self.id,
            "start": list(self.start),
            "goal": list(self.goal),
            "radius": self.radius,
        }
        if self.limits is not None:
            out["limits"] = self.limits.model_dump(mode="json", exclude_unset=True)
        return out
