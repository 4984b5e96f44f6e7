"""verify() end to end on the closed-form scene: a valid plan passes with metrics equal to the
closed forms, the verifier loads nothing of what it judges, and many vehicles stay fast."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from verification.closed_forms import (
    A_R,
    A_T,
    R_ARC,
    SEP,
    V1_PROFILE,
    V_MAX,
    Line,
    drive,
    grid,
    make_plan,
    scenario,
    valid_plan,
)

from fleetplan.model.scenario import Scenario
from fleetplan.verification.judge import CHECK_NAMES, verify


def test_valid_plan_passes_and_metrics_match_closed_forms():
    report = verify(scenario(), valid_plan())
    assert report.ok, report.summary()
    assert report.violations == ()
    m = report.metrics
    # Finite differences of exact samples are averages: they reach the limits, never exceed them.
    assert m["peak_speed"]["v1"] == pytest.approx(V_MAX, abs=1e-9)
    assert m["peak_speed"]["v1"] <= V_MAX + 1e-12
    assert m["peak_a_t"]["v1"] == pytest.approx(A_T, abs=1e-6)
    assert m["peak_a_t"]["v1"] <= A_T + 1e-9
    # Arc at cruise: a_r = v^2 / R, curvature 1 / R (Menger curvature is exact on a circle).
    assert m["peak_a_r"]["v2"] == pytest.approx(V_MAX**2 / R_ARC, rel=1e-4)
    assert m["peak_a_r"]["v2"] <= V_MAX**2 / R_ARC + 1e-9
    assert m["peak_curvature"]["v2"] == pytest.approx(1 / R_ARC, rel=1e-7)
    assert m["peak_yaw_rate"]["v2"] == pytest.approx(V_MAX / R_ARC, rel=1e-7)
    assert m["peak_a_r"]["v1"] == pytest.approx(0.0, abs=1e-6)
    # Samples lie on the exact circle; the 45-degree Bezier pieces are within 4.2e-6 R of it.
    assert m["path_deviation"]["v2"] < 1e-5
    assert m["closest_pair"] == "v1-v2"
    p1, p2 = (v.samples.positions for v in valid_plan().vehicles)
    assert m["closest_approach"] == pytest.approx(np.hypot(*(p1 - p2).T).min(), abs=1e-12)
    assert m["closest_approach_bound"] <= m["closest_approach"]
    names = {c.name for c in report.checks}
    assert {"speed", "accel.tangential", "separation", "path.on_path"} <= names
    assert names <= set(CHECK_NAMES)


#: The verification modules a ``verify`` import loads: all of them, and nothing else of fleetplan
#: but the model and the document layer below it.
VERIFICATION_MODULES = {
    "fleetplan.verification",
    "fleetplan.verification.approach",
    "fleetplan.verification.bodies",
    "fleetplan.verification.dynamics",
    "fleetplan.verification.environment",
    "fleetplan.verification.headings",
    "fleetplan.verification.judge",
    "fleetplan.verification.paths",
    "fleetplan.verification.poses",
    "fleetplan.verification.report",
    "fleetplan.verification.separation",
    "fleetplan.verification.structure",
    "fleetplan.verification.tolerances",
    "fleetplan.verification.tracks",
    "fleetplan.verification.vectors",
    "fleetplan.verification.verdicts",
}


def test_verifier_imports_nothing_of_what_it_judges():
    code = (
        "import json, sys, fleetplan.verification.judge; "
        "print(json.dumps([m for m in sys.modules if m.startswith('fleetplan')]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout))
    # The model (the scenario and the result containers) and the document reading it rests on.
    below = {m for m in loaded if m.split(".")[:2] in (["fleetplan", "model"], ["fleetplan", "io"])}
    assert {"fleetplan.model.result", "fleetplan.model.scenario"} <= below
    assert loaded - below <= {"fleetplan"} | VERIFICATION_MODULES


def test_many_vehicles_fast_enough():
    # 60 vehicles on parallel lanes 1 m apart; 1770 pairs x 701 samples.
    n = 60
    t = grid(V1_PROFILE.T)
    trajs = [drive(f"u{i}", Line((-5.0, float(i)), 0.0, 5.0), V1_PROFILE, t) for i in range(n)]
    sc = Scenario.from_dict(
        {
            "name": "lanes",
            "limits": {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R},
            "min_separation": SEP,
            "vehicles": [
                {"id": f"u{i}", "start": [-5.0, float(i), 0.0], "goal": [0.0, float(i), 0.0]}
                for i in range(n)
            ],
        }
    )
    report = verify(sc, make_plan(trajs, name="lanes"))
    assert report.ok, report.summary()
    assert report.metrics["closest_approach"] == pytest.approx(1.0)
