"""Figures of a hand-made plan: three vehicles on straight lines with a closed-form trapezoid
speed profile, one circle and one polygon obstacle, a workspace."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.viz import plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
V_MAX, A_MAX, LENGTH = 1.0, 0.5, 4.0
# Trapezoid on 4 m with v_max 1 m/s, a 0.5 m/s^2: 2 s up (1 m), 2 s cruise (2 m), 2 s down.
MAKESPAN = 6.0


def scenario_dict(min_separation: float | None = None, friction: bool = False) -> dict:
    return {
        "name": "plot-test",
        "workspace": [-1.0, -3.0, 5.0, 3.0],
        "limits": {
            "v_max": V_MAX,
            "a_t_max": A_MAX,
            "a_r_max": A_MAX,
            "friction_ellipse": friction,
        },
        "min_separation": min_separation,
        "vehicles": [
            {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [4.0, 0.0, 0.0], "radius": 0.3},
            {"id": "b", "start": [4.0, 0.5, math.pi], "goal": [0.0, 0.5, math.pi], "radius": 0.3},
            {"id": "c", "start": [0.0, -2.5, 0.0], "goal": [4.0, -2.5, 0.0], "radius": 0.2},
        ],
        "obstacles": [
            {"circle": {"center": [2.0, 1.5], "radius": 0.3}},
            {"polygon": [[1.0, -1.5], [3.0, -1.5], [2.0, -1.0]]},
        ],
    }


def trapezoid(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc length s (m), speed v (m/s), tangential acceleration (m/s^2) of the profile."""
    t_ramp = V_MAX / A_MAX
    up, down = t < t_ramp, t > MAKESPAN - t_ramp
    rest = np.clip(MAKESPAN - t, 0.0, None)
    s = np.where(
        up,
        0.5 * A_MAX * t**2,
        np.where(down, LENGTH - 0.5 * A_MAX * rest**2, 1.0 + V_MAX * (t - t_ramp)),
    )
    v = np.where(up, A_MAX * t, np.where(down, A_MAX * rest, V_MAX))
    a_t = np.where(up, A_MAX, np.where(down, -A_MAX, 0.0))
    return s, v, a_t


def straight_plan(sc: Scenario, dt: float = 0.05, order: tuple[int, ...] | None = None) -> Plan:
    t = np.linspace(0.0, MAKESPAN, round(MAKESPAN / dt) + 1)
    s, v, a_t = trapezoid(t)
    trajectories = []
    for vehicle in sc.vehicles:
        p0, p1 = np.array(vehicle.start[:2]), np.array(vehicle.goal[:2])
        pos = p0 + (s / LENGTH)[:, None] * (p1 - p0)
        segments = np.array([[p0 + (p1 - p0) * k / 3 for k in range(4)]])  # straight cubic
        trajectories.append(
            VehicleTrajectory(
                id=vehicle.id,
                finish_time=MAKESPAN,
                segments=segments,
                samples=Samples(
                    t,
                    pos[:, 0],
                    pos[:, 1],
                    np.full_like(t, vehicle.start[2]),
                    v,
                    a_t,
                    np.zeros_like(t),
                ),
                path_length=LENGTH,
            )
        )
    if order is not None:
        trajectories = [trajectories[k] for k in order]
    # a and b pass 0.5 m apart at t = 3 s, closer than their 0.6 m: infeasible.
    return Plan(
        scenario=sc.name,
        feasible=False,
        makespan=MAKESPAN,
        min_separation=0.5,
        dt=dt,
        vehicles=tuple(trajectories),
    )


@pytest.fixture
def sc() -> Scenario:
    return Scenario.from_dict(scenario_dict())


@pytest.fixture
def plan(sc: Scenario) -> Plan:
    return straight_plan(sc)


@pytest.fixture
def ax() -> Axes:
    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def test_vehicle_colors_cycle_tab10_then_tab20() -> None:
    tab10 = matplotlib.colormaps["tab10"]
    assert plot.vehicle_colors(3) == [tuple(tab10(i)) for i in range(3)]
    ten = plot.vehicle_colors(10)
    assert len(set(ten)) == 10
    assert plot.vehicle_colors(25)[20] == plot.vehicle_colors(25)[0]  # tab20 cycles
    assert len(set(plot.vehicle_colors(20))) == 20


def test_plot_paths_draws_paths_control_polygons_and_environment(sc, plan, ax) -> None:
    assert plot.plot_paths(sc, plan, ax=ax) is ax
    # One sampled path and one (NaN-separated) control polygon line per vehicle.
    assert len(ax.lines) == 2 * len(plan.vehicles)
    for k, traj in enumerate(plan.vehicles):
        path, polygon = ax.lines[2 * k], ax.lines[2 * k + 1]
        np.testing.assert_array_equal(path.get_xdata(), traj.samples.x)
        np.testing.assert_array_equal(path.get_ydata(), traj.samples.y)
        assert path.get_label() == traj.id
        xy = np.column_stack([polygon.get_xdata(), polygon.get_ydata()])
        np.testing.assert_array_equal(xy[:4], traj.segments[0])
        assert np.isnan(xy[4]).all()
    # workspace 1 + obstacles 2 + inflated outlines 2 + per vehicle 2 arrows and 2 footprints.
    assert len(ax.patches) == 5 + 4 * len(plan.vehicles)
    dashed = [p for p in ax.patches if p.get_linestyle() == "--"]
    assert len(dashed) == 2
    # The inflated outline is the obstacle grown by the largest radius (0.3 m).
    circle_outline = dashed[0].get_xy()
    np.testing.assert_allclose(
        np.hypot(circle_outline[:, 0] - 2.0, circle_outline[:, 1] - 1.5), 0.6, rtol=1e-3
    )
    assert ax.get_aspect() == 1.0
    # Workspace plus a margin of twice the largest radius.
    assert ax.get_xlim() == pytest.approx((-1.6, 5.6))
    assert ax.get_ylim() == pytest.approx((-3.6, 3.6))
    title = ax.get_title()
    assert "plot-test" in title and "6.00 s" in title and "INFEASIBLE" in title
    assert sorted(t.get_text() for t in ax.texts) == ["a", "b", "c"]


def test_plot_paths_feasible_title_and_violations(sc, plan, ax) -> None:
    from dataclasses import replace

    from fleetplan.model.result import Violation

    bad = replace(
        plan, violations=(Violation("separation", ("a", "b"), 3.0, (2.0, 0.25), 0.1, "too close"),)
    )
    plot.plot_paths(sc, bad, ax=ax)
    assert len(ax.collections) == 1
    np.testing.assert_array_equal(ax.collections[0].get_offsets(), [[2.0, 0.25]])
    ok = replace(plan, feasible=True)
    ax2 = plot.plot_paths(sc, ok, ax=Figure().add_subplot())
    assert ax2.get_title().endswith("feasible") and "INFEASIBLE" not in ax2.get_title()


def test_plot_speed_lines_are_abs_v_and_v_max(sc, plan, ax) -> None:
    assert plot.plot_speed(sc, plan, ax=ax) is ax
    assert len(ax.lines) == len(plan.vehicles) + 1  # every vehicle shares v_max: one line
    for line, traj in zip(ax.lines, plan.vehicles, strict=False):
        np.testing.assert_array_equal(line.get_ydata(), np.abs(traj.samples.v))
    limit = ax.lines[-1]
    assert set(limit.get_ydata()) == {V_MAX}


def test_plot_speed_per_vehicle_limits_when_they_differ(ax) -> None:
    data = scenario_dict()
    data["vehicles"][2]["limits"] = {"v_max": 1.5}
    sc = Scenario.from_dict(data)
    plot.plot_speed(sc, straight_plan(sc), ax=ax)
    assert len(ax.lines) == 3 + 3
    assert sorted(line.get_ydata()[0] for line in ax.lines[3:]) == [1.0, 1.0, 1.5]


@pytest.mark.parametrize("friction", [False, True])
def test_plot_accelerations_two_axes_with_limits(friction) -> None:
    sc = Scenario.from_dict(scenario_dict(friction=friction))
    plan = straight_plan(sc)
    fig = Figure()
    FigureCanvasAgg(fig)
    given = fig.subplots(2, 1)
    ax_t, ax_r = plot.plot_accelerations(sc, plan, axes=given)
    assert (ax_t, ax_r) == tuple(given)
    for ax, field in ((ax_t, "a_t"), (ax_r, "a_r")):
        assert len(ax.lines) == len(plan.vehicles) + 2  # one per vehicle, +limit and -limit
        for line, traj in zip(ax.lines, plan.vehicles, strict=False):
            np.testing.assert_array_equal(line.get_ydata(), getattr(traj.samples, field))
        assert sorted(line.get_ydata()[0] for line in ax.lines[-2:]) == [-A_MAX, A_MAX]
    assert ("friction ellipse" in ax_t.get_title()) is friction


def test_plot_accelerations_rejects_wrong_axes_count(sc, plan, ax) -> None:
    with pytest.raises(ValueError, match="expected 2 axes"):
        plot.plot_accelerations(sc, plan, axes=[ax])


def test_plot_separation_matches_closed_form_distance(sc, plan, ax) -> None:
    assert plot.plot_separation(sc, plan, ax=ax) is ax
    # Radii differ (0.3, 0.3, 0.2) and min_separation is null: each pair has its own limit.
    assert len(ax.lines) == 3 + 3
    labels = [line.get_label() for line in ax.lines[:3]]
    assert labels == ["a\u2013b", "a\u2013c", "b\u2013c"]
    t = ax.lines[0].get_xdata()
    s, _, _ = trapezoid(t)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.hypot(4.0 - 2.0 * s, 0.5), atol=1e-12)
    np.testing.assert_allclose(ax.lines[1].get_ydata(), 2.5, atol=1e-12)
    assert min(ax.lines[0].get_ydata()) == pytest.approx(0.5)
    assert sorted(line.get_ydata()[0] for line in ax.lines[3:]) == pytest.approx([0.5, 0.5, 0.6])


def test_plot_separation_one_limit_when_shared(ax) -> None:
    sc = Scenario.from_dict(scenario_dict(min_separation=0.6))
    plot.plot_separation(sc, straight_plan(sc), ax=ax)
    assert len(ax.lines) == 3 + 1
    assert ax.lines[-1].get_ydata()[0] == 0.6


def test_colours_follow_vehicle_id_whatever_the_plan_order(sc, ax) -> None:
    ax2 = Figure().add_subplot()
    plot.plot_speed(sc, straight_plan(sc), ax=ax)
    plot.plot_paths(sc, straight_plan(sc, order=(2, 0, 1)), ax=ax2)
    by_id_speed = {line.get_label(): line.get_color() for line in ax.lines[:3]}
    by_id_paths = {line.get_label(): line.get_color() for line in ax2.lines[::2]}
    assert by_id_speed == by_id_paths
    assert len(set(by_id_speed.values())) == 3


def test_unknown_vehicle_in_plan_is_an_error(sc, plan, ax) -> None:
    from dataclasses import replace

    stray = replace(plan.vehicles[0], id="ghost")
    with pytest.raises(ValueError, match="'ghost' is not in scenario 'plot-test'"):
        plot.plot_speed(sc, replace(plan, vehicles=(stray,)), ax=ax)


def test_new_axes_when_none_given(sc, plan) -> None:
    import matplotlib.pyplot as plt

    try:
        assert isinstance(plot.plot_paths(sc, plan), Axes)
        assert isinstance(plot.plot_speed(sc, plan), Axes)
        assert len(plot.plot_accelerations(sc, plan)) == 2
        assert isinstance(plot.plot_separation(sc, plan), Axes)
    finally:
        plt.close("all")


def test_save_figures_writes_pngs_atomically(sc, plan, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    written = plot.save_figures(sc, plan, out, dpi=50)
    names = ["paths.png", "speed.png", "accelerations.png", "separation.png", "overview.png"]
    assert [p.name for p in written] == names
    assert sorted(p.name for p in out.iterdir()) == sorted(names)  # no temporary files left
    sizes = {}
    for path in written:
        assert path.read_bytes()[:8] == PNG_MAGIC
        image = mpimg.imread(path)
        sizes[path.name] = image.shape[:2]
        assert image.std() > 0  # something was drawn
    assert sizes["paths.png"] == (350, 350)  # 7 x 7 in at 50 dpi
    assert sizes["overview.png"] == (450, 700)  # 14 x 9 in


def test_matplotlib_is_not_imported_by_the_numeric_core() -> None:
    code = (
        "import sys, fleetplan, fleetplan.model.result, fleetplan.model.scenario\n"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def lane_scenario(n: int) -> Scenario:
    """``n`` vehicles on parallel lanes 0.4 m apart, no workspace, no obstacles."""
    return Scenario.from_dict(
        {
            "name": "lanes",
            "limits": {"v_max": V_MAX, "a_t_max": A_MAX, "a_r_max": A_MAX},
            "vehicles": [
                {
                    "id": f"v{k}",
                    "start": [0.0, 0.4 * k, 0.0],
                    "goal": [4.0, 0.4 * k, 0.0],
                    "radius": 0.1,
                }
                for k in range(n)
            ],
        }
    )


def test_large_fleet_shows_closest_pairs_and_envelope(ax) -> None:
    sc = lane_scenario(12)  # 66 pairs > MAX_PAIR_LINES
    plot.plot_separation(sc, straight_plan(sc), ax=ax)
    envelope, *pair_lines, limit = ax.lines
    assert envelope.get_label() == "closest of 66 pairs"
    np.testing.assert_allclose(envelope.get_ydata(), 0.4, atol=1e-12)  # neighbouring lanes
    assert len(pair_lines) == plot.MAX_PAIR_LINES == 45
    # Closest first: lane gaps 1..4 give 11 + 10 + 9 + 8 = 38 pairs, then 7 of gap 5.
    gaps = sorted(round(line.get_ydata()[0] / 0.4) for line in pair_lines)
    assert gaps == [1] * 11 + [2] * 10 + [3] * 9 + [4] * 8 + [5] * 7
    assert set(limit.get_ydata()) == {0.2}
    assert ax.get_legend() is None  # 45 entries would cover the plot
    assert "45 closest of 66 pairs" in ax.get_title()


def test_closest_pairs_chunked_matches_brute_force() -> None:
    rng = np.random.default_rng(7)
    positions = rng.uniform(0.0, 5.0, size=(9, 40, 2))
    required = rng.uniform(0.1, 0.5, size=(9, 9))
    required = (required + required.T) / 2
    pairs, envelope = plot._closest_pairs(positions, required, 5, max_elements=100)
    d = np.linalg.norm(positions[:, None] - positions[None, :], axis=-1)  # (V, V, K)
    k, l = np.triu_indices(9, k=1)
    margin = (d[k, l] - required[k, l][:, None]).min(axis=-1)
    best = np.argsort(margin)[:5]
    assert pairs == sorted(zip(k[best].tolist(), l[best].tolist(), strict=True))
    np.testing.assert_allclose(envelope, d[k, l].min(axis=0))


def test_paths_without_workspace_frame_everything(ax) -> None:
    sc = lane_scenario(3)
    plot.plot_paths(sc, straight_plan(sc), ax=ax)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < 0.0 and x1 > 4.0 and y0 < 0.0 and y1 > 0.8
    assert not any(p.get_label() == "workspace" for p in ax.patches)
