"""Initial routes: which pieces each vehicle's path has, and where its via-points start."""

from __future__ import annotations

from typing import Any

import numpy as np

from fleetplan.encoding import VehicleEncoding
from fleetplan.obstacles import ObstacleField


def initial_encodings(scenario: Any, obstacles: ObstacleField) -> list[VehicleEncoding]:
    """One encoding per vehicle: a single piece from start to goal when nothing is in the way."""
    return [
        VehicleEncoding.direct(np.asarray(v.start, dtype=float), np.asarray(v.goal, dtype=float))
        for v in scenario.vehicles
    ]
