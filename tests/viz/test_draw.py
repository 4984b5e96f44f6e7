"""The drawing helpers plot and animate share (:mod:`fleetplan.viz.draw`): the fleet matched by
id, the scene extent, the environment, pose arrows and the required separation, checked against
the numbers they must produce."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import numpy as np
import pytest
from matplotlib import patches as mpatches
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.viz import draw


def scenario(workspace: bool = True, min_separation: float | None = None) -> Scenario:
    doc = {
        "name": "draw-test",
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "min_separation": min_separation,
        "vehicles": [
            {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [4.0, 0.0, 0.0], "radius": 0.3},
            {"id": "b", "start": [4.0, 2.0, math.pi], "goal": [0.0, 2.0, math.pi], "radius": 0.2},
            {"id": "c", "start": [0.0, -2.5, 0.0], "goal": [4.0, -2.5, 0.0], "radius": 0.1},
        ],
        "obstacles": [
            {"circle": {"center": [2.0, 1.0], "radius": 0.3}},
            {"polygon": [[1.0, -1.5], [3.0, -1.5], [2.0, -1.0]]},
        ],
    }
    if workspace:
        doc["workspace"] = [-1.0, -3.0, 5.0, 3.0]
    return Scenario.from_dict(doc)


def plan(sc: Scenario, order: tuple[int, ...] = (0, 1, 2)) -> Plan:
    """Straight lines from start to goal at constant speed over 4 s, in ``order``."""
    t = np.linspace(0.0, 4.0, 41)
    trajectories = []
    for k in order:
        v = sc.vehicles[k]
        p0, p1 = np.array(v.start[:2]), np.array(v.goal[:2])
        pos = p0 + (t / 4.0)[:, None] * (p1 - p0)
        zeros = np.zeros_like(t)
        samples = Samples(t, pos[:, 0], pos[:, 1], zeros + v.start[2], zeros + 1, zeros, zeros)
        trajectories.append(
            VehicleTrajectory(
                id=v.id, finish_time=4.0, segments=np.zeros((1, 4, 2)), samples=samples
            )
        )
    return Plan(
        scenario=sc.name,
        feasible=True,
        makespan=4.0,
        min_separation=2.0,
        dt=0.1,
        vehicles=tuple(trajectories),
    )


@pytest.fixture
def ax() -> Axes:
    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def test_vehicle_colors_cycle_tab10_then_tab20() -> None:
    tab10, tab20 = matplotlib.colormaps["tab10"], matplotlib.colormaps["tab20"]
    assert draw.vehicle_colors(3) == [tuple(tab10(i)) for i in range(3)]
    assert draw.vehicle_colors(25) == [tuple(tab20(i % 20)) for i in range(25)]


def test_fleet_follows_the_scenario_index_whatever_the_plan_order() -> None:
    sc = scenario()
    fleet = draw.match_fleet(sc, plan(sc, order=(2, 0, 1)))
    assert fleet.index == (2, 0, 1)
    colors = draw.vehicle_colors(3)
    assert fleet.colors == (colors[2], colors[0], colors[1])
    assert fleet.radii == (0.1, 0.3, 0.2)
    assert [t.id for t in fleet.trajectories] == ["c", "a", "b"]


def test_unknown_vehicle_is_a_value_error() -> None:
    sc = scenario()
    p = plan(sc)
    stray = replace(p, vehicles=(replace(p.vehicles[0], id="ghost"),))
    with pytest.raises(ValueError, match="'ghost' is not in scenario 'draw-test'"):
        draw.match_fleet(sc, stray)


def test_extent_is_the_workspace_plus_a_margin() -> None:
    sc = scenario()
    # Margin: max(5 % of the larger side 6 m, twice the largest radius 0.3 m, 0.5 m) = 0.6 m.
    assert draw.scene_extent(sc, plan(sc)) == pytest.approx((-1.6, -3.6, 5.6, 3.6))
    assert draw.arrow_length(sc, plan(sc)) == pytest.approx(0.06 * 7.2)
    assert draw.max_radius(sc) == 0.3


def test_extent_without_workspace_covers_everything_drawn() -> None:
    sc = scenario(workspace=False)
    # Paths and poses span x in [0, 4], y in [-2.5, 2]; the obstacles lie inside. Margin 0.6 m.
    assert draw.scene_extent(sc, plan(sc)) == pytest.approx((-0.6, -3.1, 4.6, 2.6))


def test_environment_patches(ax: Axes) -> None:
    draw.draw_environment(ax, scenario())
    workspace, circle, circle_out, polygon, polygon_out = ax.patches
    assert isinstance(workspace, mpatches.Rectangle) and workspace.get_label() == "workspace"
    assert (workspace.get_x(), workspace.get_y()) == (-1.0, -3.0)
    assert (workspace.get_width(), workspace.get_height()) == (6.0, 6.0)
    # The circle exactly, not shapely's polygon approximation.
    assert isinstance(circle, mpatches.Circle) and circle.get_label() == "obstacle"
    assert circle.center == (2.0, 1.0) and circle.get_radius() == 0.3
    np.testing.assert_allclose(polygon.get_xy()[:3], [[1.0, -1.5], [3.0, -1.5], [2.0, -1.0]])
    # Outlines grown by the largest radius, dashed; only the first one labelled.
    for outline in (circle_out, polygon_out):
        assert outline.get_linestyle() == "--" and not outline.get_fill()
    xy = circle_out.get_xy()
    np.testing.assert_allclose(np.hypot(xy[:, 0] - 2.0, xy[:, 1] - 1.0), 0.6, rtol=1e-3)
    assert circle_out.get_label() == "inflated by 0.3 m"
    assert not str(polygon_out.get_label()).startswith("inflated")


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5, math.pi])
@pytest.mark.parametrize("hollow", [False, True])
def test_pose_arrow_points_along_the_heading(ax: Axes, heading: float, hollow: bool) -> None:
    arrow = draw.pose_arrow(ax, (1.0, 2.0, heading), 0.5, (0.1, 0.2, 0.3, 1.0), hollow=hollow)
    assert arrow in ax.patches
    rel = arrow.get_xy() - [1.0, 2.0]
    along = rel @ [math.cos(heading), math.sin(heading)]
    assert along.max() == pytest.approx(0.5) and along.min() == pytest.approx(0.0, abs=1e-12)
    assert (arrow.get_facecolor()[3] == 0.0) is hollow
    assert arrow.get_edgecolor() == pytest.approx((0.1, 0.2, 0.3, 1.0))


@pytest.mark.parametrize("min_separation", [None, 1.5])
def test_separation_matrix_follows_the_plan_order(min_separation: float | None) -> None:
    sc = scenario(min_separation=min_separation)
    fleet = draw.match_fleet(sc, plan(sc, order=(2, 0, 1)))
    required = draw.separation_matrix(sc, fleet)
    expected = [[sc.separation(i, j) for j in fleet.index] for i in fleet.index]
    np.testing.assert_array_equal(required, expected)
    # Without the vectorised matrix, pair by pair gives the same.
    plain = SimpleNamespace(separation=sc.separation)
    np.testing.assert_array_equal(draw.separation_matrix(plain, fleet), expected)


def test_plan_title() -> None:
    sc = scenario()
    assert draw.plan_title(sc, plan(sc)) == "draw-test \u2014 makespan 4.00 s \u2014 feasible"
    bad = replace(plan(sc), feasible=False)
    assert draw.plan_title(sc, bad).endswith("INFEASIBLE")


def test_importing_viz_does_not_import_matplotlib() -> None:
    code = (
        "import sys, fleetplan.viz.plot, fleetplan.viz.animate, fleetplan.viz.draw\n"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
