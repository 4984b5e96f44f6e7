"""fleetplan: collision-free paths and time-optimal trajectories for fleets of vehicles.

After A. K. Pamosoaji and K.-S. Hong, "Collision-Free Path and Trajectory Planning Algorithm for
Multiple-Vehicle Systems", IEEE RAM 2011. Public names are imported lazily so that importing the
package (and ``fleetplan --help``) stays fast.
"""

from __future__ import annotations

import importlib
import logging
from typing import Any

__version__ = "0.1.0"

logging.getLogger(__name__).addHandler(logging.NullHandler())

_EXPORTS = {
    "CubicBezier": "fleetplan.geometry.bezier",
    "BezierPath": "fleetplan.geometry.bezier",
    "Limits": "fleetplan.model.scenario",
    "Scenario": "fleetplan.model.scenario",
    "ScenarioError": "fleetplan.model.scenario",
    "VelocityProfile": "fleetplan.motion.profile",
    "time_optimal_profile": "fleetplan.motion.profile",
    "Plan": "fleetplan.model.result",
    "VehicleTrajectory": "fleetplan.model.result",
    "load_result": "fleetplan.model.result",
    "plan": "fleetplan.planner",
    "verify": "fleetplan.verification.judge",
    "VerifyReport": "fleetplan.verification.judge",
}

__all__ = [
    "BezierPath",
    "CubicBezier",
    "Limits",
    "Plan",
    "Scenario",
    "ScenarioError",
    "VehicleTrajectory",
    "VelocityProfile",
    "VerifyReport",
    "__version__",
    "load_result",
    "plan",
    "time_optimal_profile",
    "verify",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fleetplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
