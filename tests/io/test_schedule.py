"""Tests of fleetplan.io.schedule: plans as CL-CBS schedules (yaw = -heading, at most 10 Hz)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from fleetplan.cli import main as cli_main
from fleetplan.io.clcbs import heading_from_yaw
from fleetplan.io.schedule import export_schedule, schedule_dict, subsample
from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.planner import plan as run_plan
from fleetplan.verification.judge import verify


def main(argv: list[str]) -> int:
    """``fleetplan`` in-process, as an exit code."""
    try:
        return cli_main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


def synthetic_plan(dt: float = 0.01, duration: float = 2.0) -> Plan:
    """Two vehicles on a common grid, headings sweeping through +-pi."""
    t = np.linspace(0.0, duration, round(duration / dt) + 1)
    vehicles = []
    for k, sweep in enumerate((np.linspace(-math.pi, math.pi, t.size), np.full(t.size, 0.3))):
        zeros = np.zeros_like(t)
        samples = Samples(t=t, x=t + k, y=2 * t, heading=sweep, v=zeros, a_t=zeros, a_r=zeros)
        vehicles.append(
            VehicleTrajectory(
                id=f"agent{k}",
                finish_time=duration - k * 0.5,
                segments=np.zeros((1, 4, 2)),
                samples=samples,
            )
        )
    return Plan(
        scenario="synthetic",
        feasible=True,
        makespan=duration,
        min_separation=1.0,
        dt=dt,
        vehicles=tuple(vehicles),
        planner={"wall_time_s": 0.25},
    )


def test_schedule_round_trip(tmp_path: Path) -> None:
    plan = synthetic_plan()
    path = export_schedule(plan, tmp_path / "out" / "schedule.yaml")
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    assert data["statistics"] == {"cost": 2.0 + 1.5, "makespan": 2.0, "runtime": 0.25}
    assert list(data["schedule"]) == ["agent0", "agent1"]
    for vehicle in plan.vehicles:
        rows = data["schedule"][vehicle.id]
        assert all(set(r) == {"x", "y", "yaw", "t"} for r in rows)
        t = np.array([r["t"] for r in rows])
        assert t[0] == 0.0 and t[-1] == plan.makespan  # both ends kept
        assert np.all(np.diff(t) >= 0.1 - 1e-9) and np.all(np.diff(t) <= 0.1 + 1e-9)  # 10 Hz
        index = np.searchsorted(vehicle.samples.t, t)
        assert np.array_equal(vehicle.samples.t[index], t)
        assert [r["x"] for r in rows] == pytest.approx(vehicle.samples.x[index])
        assert [r["y"] for r in rows] == pytest.approx(vehicle.samples.y[index])
        yaw = np.array([r["yaw"] for r in rows])
        heading = vehicle.samples.heading[index]
        assert np.all((yaw > -math.pi) & (yaw <= math.pi))
        # yaw = -heading (mod 2 pi); exact where no wrapping is needed.
        assert np.allclose(np.exp(1j * yaw), np.exp(-1j * heading), atol=1e-12)
        plain = np.abs(heading) < math.pi
        assert np.array_equal(yaw[plain], -heading[plain])
        # Back through the importer's convention: heading_from_yaw inverts yaw_from_heading.
        back = np.array([heading_from_yaw(w) for w in yaw])
        assert np.allclose(np.exp(1j * back), np.exp(1j * heading), atol=1e-12)


def test_schedule_keeps_coarse_grids_and_checks_rate() -> None:
    coarse = synthetic_plan(dt=0.25, duration=1.0)
    times = [r["t"] for r in schedule_dict(coarse)["schedule"]["agent0"]]
    assert times == [0.0, 0.25, 0.5, 0.75, 1.0]  # already below 10 Hz: every sample kept
    assert len(schedule_dict(synthetic_plan(), rate_hz=2.0)["schedule"]["agent1"]) == 5
    with pytest.raises(ValueError, match="rate_hz"):
        schedule_dict(coarse, rate_hz=0.0)


def test_cli_export_schedule(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "pair.yaml"
    scenario.write_text(
        yaml.safe_dump(
            {
                "name": "pair",
                "workspace": [0, 0, 10, 10],
                "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
                "vehicles": [
                    {"id": "agent0", "start": [1, 2, 0], "goal": [8, 2, 0], "radius": 0.3},
                    {
                        "id": "agent1",
                        "start": [8, 6, math.pi],
                        "goal": [1, 6, math.pi],
                        "radius": 0.3,
                    },
                ],
                "planner": {"particles": 8, "iterations": 5},
            }
        )
    )
    sc = Scenario.from_file(scenario)
    result = run_plan(sc, seed=0)
    assert verify(sc, result).ok
    result.to_json(tmp_path / "result.json")
    out = tmp_path / "schedule.yaml"
    assert (
        main(["export-schedule", str(scenario), str(tmp_path / "result.json"), "-o", str(out)]) == 0
    )
    data = yaml.safe_load(out.read_text(encoding="utf-8"))
    first = data["schedule"]["agent1"][0]
    assert (first["x"], first["y"], first["t"]) == pytest.approx((8.0, 6.0, 0.0))
    assert abs(first["yaw"]) == pytest.approx(math.pi)  # heading pi: yaw -pi, wrapped to pi
    assert data["statistics"]["makespan"] == pytest.approx(result.makespan)
    # A result of another scenario is refused.
    other = tmp_path / "other.yaml"
    other.write_text(scenario.read_text().replace("agent1", "agent9"))
    capsys.readouterr()
    assert main(["export-schedule", str(other), str(tmp_path / "result.json"), "-o", str(out)]) == 2
    assert "do not match" in capsys.readouterr().err


def test_subsample_steps_by_the_period_and_keeps_both_ends() -> None:
    t = np.linspace(0.0, 1.0, 101)  # dt 0.01 s
    assert subsample(t, 0.1).tolist() == list(range(0, 101, 10))
    assert subsample(t, 0.07).tolist() == [*range(0, 101, 7), 100]  # the last kept too
    assert subsample(t, 0.001).tolist() == list(range(101))  # finer than the grid: all
    assert subsample(np.zeros(0), 0.1).size == 0 and subsample(np.ones(1), 0.1).tolist() == [0]
