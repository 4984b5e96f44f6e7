"""What the prioritised-planning tests share: the corridor of two vehicles each parked on the
other's way, set up as the planner sets it up (see fleet_setup)."""

from __future__ import annotations

import numpy as np
import pytest
from search.prioritized.fleet_setup import Setup, timed_setup

from fleetplan.model.scenario import Scenario


@pytest.fixture
def corridor() -> Setup:
    """Two vehicles in a corridor, each goal on the other's way (see test_repair)."""
    sc = Scenario.from_dict(
        {
            "name": "mutual",
            "workspace": [0.0, -3.5, 24.0, 3.5],
            "limits": {"v_max": 2.0, "a_t_max": 2.0, "a_r_max": 2.0},
            "min_separation": 3.0,
            "vehicles": [
                {"id": "a", "start": [1.5, 0.0, 0.0], "goal": [15.0, 0.0, 0.0], "radius": 1.0},
                {"id": "b", "start": [22.5, 0.0, np.pi], "goal": [9.0, 0.0, np.pi], "radius": 1.0},
            ],
        }
    )
    return timed_setup(sc)
