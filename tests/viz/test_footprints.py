"""Rectangle vehicles in figures and animations: the moving polygon has the corners of the
footprint at the frame's pose and heading, the end poses show the rectangles, the HTML player
carries and draws them, and bodies that overlap flash red although their poses are far apart."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib import patches as mpatches
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from verification.closed_forms import (
    A_R,
    A_T,
    V_MAX,
    Arc,
    Line,
    Profile,
    drive,
    grid,
    make_plan,
)

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.verification.judge import verify
from fleetplan.viz import artists as art
from fleetplan.viz import frames as frm
from fleetplan.viz.animate import animate
from fleetplan.viz.draw import Fleet, scene_extent
from fleetplan.viz.html import player_data
from fleetplan.viz.plot import plot_paths

CAR = {"front": 2.0, "rear": 1.0, "width": 2.0}
LIMITS = {"v_max": V_MAX, "a_t_max": A_T, "a_r_max": A_R, "allow_reverse": True}
ARC = Arc((0.0, 0.0), 3.0, -math.pi / 2, math.pi / 2)  # (0, -3) heading 0 -> (3, 0) heading pi/2
LANE = Line((-8.0, 6.0), 0.0, 5.0)
DISC_LANE = Line((-8.0, -7.0), 0.0, 5.0)
NODE = shutil.which("node")
HARNESS = Path(__file__).with_name("player_harness.js")


def corners(front: float, rear: float, width: float, x: float, y: float, h: float) -> np.ndarray:
    """The rectangle at a pose, written out here independently of the package: ``(4, 2)``."""
    c, s = math.cos(h), math.sin(h)
    body = [(front, -width / 2), (front, width / 2), (-rear, width / 2), (-rear, -width / 2)]
    return np.array([(x + c * u - s * v, y + s * u + c * v) for u, v in body])


def yard() -> tuple[Scenario, Plan]:
    """Car q turns left a quarter circle, car s drives straight, disc d (radius 0.4) too."""
    profiles = [Profile(route.length, V_MAX, A_T) for route in (ARC, LANE, DISC_LANE)]
    t = grid(max(p.T for p in profiles))
    trajectories = [
        drive(vid, route, prof, t)
        for vid, route, prof in zip("qsd", (ARC, LANE, DISC_LANE), profiles, strict=True)
    ]
    sc = Scenario.from_dict(
        {
            "name": "bodies",
            "workspace": [-10.0, -10.0, 6.0, 9.0],
            "limits": LIMITS,
            "footprint": CAR,  # the default body: q and s are cars
            "vehicles": [
                {"id": "q", "start": [0.0, -3.0, 0.0], "goal": [3.0, 0.0, math.pi / 2]},
                {"id": "s", "start": [-8.0, 6.0, 0.0], "goal": [-3.0, 6.0, 0.0]},
                {"id": "d", "start": [-8.0, -7.0, 0.0], "goal": [-3.0, -7.0, 0.0], "radius": 0.4},
            ],
        }
    )
    plan = make_plan(trajectories, name="bodies")
    report = verify(sc, plan)
    assert report.ok, report.summary()
    return sc, plan


@pytest.fixture(scope="module")
def scene() -> tuple[Scenario, Plan]:
    return yard()


def test_rectangle_artist_has_the_corners_of_the_pose(scene) -> None:
    sc, plan = scene
    _, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=30)
    q, s, d = artists.discs
    assert isinstance(q, mpatches.Polygon) and isinstance(s, mpatches.Polygon)
    assert isinstance(d, mpatches.Circle) and d.get_radius() == 0.4
    samples = plan.vehicles[0].samples
    for k in (0, 250, 400, len(samples.t) - 1):  # sample instants: the state is the sample
        state = frm.frame_state(sc, plan, float(samples.t[k]))
        artists.update(state)
        x, y, h = float(samples.x[k]), float(samples.y[k]), float(samples.heading[k])
        np.testing.assert_allclose(state.positions[0], [x, y], atol=1e-12)
        np.testing.assert_allclose(
            math.remainder(state.headings[0] - h, 2 * math.pi), 0.0, atol=1e-12
        )
        np.testing.assert_allclose(q.get_xy()[:4], corners(2.0, 1.0, 2.0, x, y, h), atol=1e-9)
    # Halfway round the arc the car points north-west-ish: heading pi/4 at polar angle -pi/4.
    mid = float(samples.t[np.argmin(np.abs(samples.heading - math.pi / 4))])
    state = frm.frame_state(sc, plan, mid)
    artists.update(state)
    (x, y), h = state.positions[0], float(state.headings[0])
    assert math.hypot(x, y) == pytest.approx(3.0, abs=1e-4)
    assert h == pytest.approx(math.pi / 4, abs=0.01)
    np.testing.assert_allclose(q.get_xy()[:4], corners(2, 1, 2, x, y, h), atol=1e-9)
    # The goal pose is drawn as a dotted outline of the rectangle.
    goal = corners(2.0, 1.0, 2.0, 3.0, 0.0, math.pi / 2)
    outlines = [p for p in q.axes.patches if isinstance(p, mpatches.Polygon) and p is not q]
    assert any(np.allclose(p.get_xy()[:4], goal) and p.get_linestyle() == ":" for p in outlines)


def test_plot_paths_draws_the_rectangles_at_both_ends(scene) -> None:
    sc, plan = scene
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = plot_paths(sc, plan, ax=fig.add_subplot())
    outlines = [p.get_xy()[:4] for p in ax.patches if isinstance(p, mpatches.Polygon)]
    for pose in ((0.0, -3.0, 0.0), (3.0, 0.0, math.pi / 2), (-8.0, 6.0, 0.0), (-3.0, 6.0, 0.0)):
        assert any(np.allclose(xy, corners(2.0, 1.0, 2.0, *pose)) for xy in outlines), pose
    circles = [p for p in ax.patches if isinstance(p, mpatches.Circle) and p.get_radius() == 0.4]
    assert len(circles) == 2  # the disc vehicle at its start and goal
    # The margin holds a car's farthest corner (2.24 m) twice over.
    xmin, _, _, _ = scene_extent(sc, plan)
    assert xmin == pytest.approx(-10.0 - 2 * math.hypot(2.0, 1.0))


def test_player_data_carries_the_footprints_and_the_script_runs(scene, tmp_path) -> None:
    sc, plan = scene
    states = frm.fleet_states(sc, plan, frm.frame_times(plan, 5, 1.0))
    data = player_data(sc, plan, states, speed=1.0, trail_s=1.0)
    assert [v["footprint"] for v in data["vehicles"]] == [[2.0, 1.0, 2.0]] * 2 + [None]
    assert data["vehicles"][2]["radius"] == 0.4
    page = animate(sc, plan, tmp_path / "bodies.html", fps=5)
    if NODE is None:
        pytest.skip("node is not installed")
    done = subprocess.run(
        [NODE, str(HARNESS), str(page), '[["click", "play"], ["frame", 16], ["frame", 500]]'],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert "Pause" in done.stdout


def head_on(gap: float, body: dict | float) -> tuple[Scenario, Plan]:
    """Car a drives 5 m and stops facing car b, ``gap`` ahead, which then backs 5 m away."""
    prof = Profile(5.0, V_MAX, A_T)
    t = grid(2 * prof.T)
    a = drive("a", Line((0.0, 0.0), 0.0, 5.0), prof, t)
    s, sd, sdd = prof(np.clip(t - prof.T, 0.0, None))  # b waits until a has stopped
    sdd = np.where(t < prof.T, 0.0, sdd)
    b = VehicleTrajectory(
        id="b",
        finish_time=2 * prof.T,
        segments=Line((5.0 + gap, 0.0), 0.0, 5.0).segments(),
        samples=Samples(
            t=t,
            x=5.0 + gap + s,
            y=np.zeros_like(t),
            heading=np.full_like(t, math.pi),  # backing away: the front faces a
            v=-sd,
            a_t=-sdd,
            a_r=np.zeros_like(t),
        ),
        directions=(-1,),
        departure=prof.T,
        path_length=5.0,
    )
    shape = {"footprint": body} if isinstance(body, dict) else {"radius": body}
    vehicles = [
        {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [5.0, 0.0, 0.0], **shape},
        {"id": "b", "start": [5 + gap, 0.0, math.pi], "goal": [10 + gap, 0.0, math.pi], **shape},
    ]
    sc = Scenario.from_dict({"name": "bodies", "limits": LIMITS, "vehicles": vehicles})
    return sc, make_plan([a, b], name="bodies")


def test_overlapping_bodies_flash_though_their_poses_are_apart() -> None:
    sc, plan = head_on(3.601, CAR)
    # The fronts overlap by 0.4 m while both wait at t = 7 s; the verifier says so too.
    assert {c.name for c in verify(sc, plan).violations} == {"separation.body"}
    assert frm.frame_state(sc, plan, 7.0).too_close == {(0, 1)}
    assert frm.frame_state(sc, plan, 2.0).too_close == frozenset()
    _, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=30)
    artists.update(frm.frame_state(sc, plan, 7.0))
    assert artists.discs[0].get_edgecolor()[:3] == pytest.approx(art.FLASH[:3])
    # Discs of 1.8 m at the same poses clear, and so do the cars 4.01 m apart.
    for scene_plan in (head_on(3.601, 1.8), head_on(4.01, CAR)):
        assert verify(*scene_plan).ok
        assert frm.frame_state(*scene_plan, 7.0).too_close == frozenset()


pose = st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-math.pi, math.pi))


@settings(max_examples=60, deadline=None)
@given(p=st.lists(pose, min_size=3, max_size=3), clearance=st.floats(0.0, 1.0))
def test_body_pairs_match_shapely_on_random_poses(p, clearance) -> None:
    sc = Scenario.from_dict(
        {
            "name": "bodies",
            "limits": LIMITS,
            "min_clearance": clearance,
            "vehicles": [
                {"id": "a", "start": [0, 0, 0], "goal": [1, 0, 0], "footprint": CAR},
                {"id": "b", "start": [0, 9, 0], "goal": [1, 9, 0], "footprint": CAR},
                {"id": "c", "start": [0, -9, 0], "goal": [1, -9, 0], "radius": 0.5},
            ],
        }
    )
    footprints = tuple(sc.vehicle_footprint(i) for i in range(3))
    colors = ((0.0, 0.0, 0.0, 1.0),) * 3
    fleet = Fleet((), (0, 1, 2), colors, (0.0, 0.0, 0.5), footprints)
    positions = np.array([[q[:2] for q in p]], dtype=float)
    headings = np.array([[q[2] for q in p]], dtype=float)
    (got,) = frm.body_too_close_pairs(positions, headings, fleet, clearance)
    shapes = [shapely.Polygon(corners(2, 1, 2, *p[0])), shapely.Polygon(corners(2, 1, 2, *p[1]))]
    shapes.append(shapely.Point(p[2][:2]).buffer(0.5, quad_segs=256))
    want = {
        (k, l)
        for k in range(3)
        for l in range(k + 1, 3)
        if shapes[k].distance(shapes[l]) < clearance - 1e-6
    }
    near = {
        (k, l)
        for k in range(3)
        for l in range(k + 1, 3)
        if abs(shapes[k].distance(shapes[l]) - clearance) < 1e-3  # the polygonised disc
    }
    assert want - near <= got <= want | near
