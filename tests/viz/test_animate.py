"""Animations of a hand-made plan: frame grid, interpolated state, red flash, the three formats
and atomic writes. Frame rates are low and figures small so the whole file runs in seconds."""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import numpy as np
import pytest
from matplotlib import patches as mpatches
from matplotlib.lines import Line2D
from PIL import Image

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.viz import artists as art
from fleetplan.viz import frames as frm
from fleetplan.viz.animate import MAX_FRAMES, AnimationError, animate, frame_count

V_MAX, A_MAX, LENGTH, MAKESPAN = 1.0, 0.5, 4.0, 6.0  # trapezoid: 2 s up, 2 s cruise, 2 s down
FAST = {"fps": 2, "speed": 2.0, "dpi": 30}  # 1 s of plan per frame: 7 frames


def scenario(radius_c: float = 0.2) -> Scenario:
    return Scenario.from_dict(
        {
            "name": "anim <test>",
            "workspace": [-1.0, -3.0, 5.0, 3.0],
            "limits": {"v_max": V_MAX, "a_t_max": A_MAX, "a_r_max": A_MAX},
            "vehicles": [
                {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [4.0, 0.0, 0.0], "radius": 0.3},
                {
                    "id": "b",
                    "start": [4.0, 0.5, math.pi],
                    "goal": [0.0, 0.5, math.pi],
                    "radius": 0.3,
                },
                {
                    "id": "c",
                    "start": [0.0, -2.5, 0.0],
                    "goal": [4.0, -2.5, 0.0],
                    "radius": radius_c,
                },
            ],
            "obstacles": [
                {"circle": {"center": [2.0, 1.5], "radius": 0.3}},
                {"polygon": [[1.0, -1.5], [3.0, -1.5], [2.0, -1.0]]},
            ],
        }
    )


def arc_length(t: np.ndarray) -> np.ndarray:
    """Closed-form trapezoid profile on 4 m, v_max 1 m/s, a 0.5 m/s^2."""
    rest = np.clip(MAKESPAN - t, 0.0, None)
    return np.where(t < 2.0, 0.25 * t**2, np.where(t > 4.0, LENGTH - 0.25 * rest**2, t - 1.0))


def straight_plan(sc: Scenario, dt: float = 0.05) -> Plan:
    t = np.linspace(0.0, MAKESPAN, round(MAKESPAN / dt) + 1)
    s = arc_length(t)
    zeros = np.zeros_like(t)
    trajectories = []
    for vehicle in sc.vehicles:
        p0, p1 = np.array(vehicle.start[:2]), np.array(vehicle.goal[:2])
        pos = p0 + (s / LENGTH)[:, None] * (p1 - p0)
        trajectories.append(
            VehicleTrajectory(
                id=vehicle.id,
                finish_time=MAKESPAN,
                segments=np.array([[p0 + (p1 - p0) * k / 3 for k in range(4)]]),
                samples=Samples(
                    t,
                    pos[:, 0],
                    pos[:, 1],
                    np.full_like(t, vehicle.start[2]),
                    np.gradient(s, t),
                    zeros,
                    zeros,
                ),
            )
        )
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
    return scenario()


@pytest.fixture
def plan(sc: Scenario) -> Plan:
    return straight_plan(sc)


# -- frame grid --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fps", "speed", "expected"),
    [
        (2, 2.0, 7),  # step 1 s lands on 6 s
        (3, 1.0, 19),  # step 1/3 s: 18 steps despite rounding
        (10, 1.0, 61),
        (20, 7.0, 19),  # step 0.35 s: 17 steps to 5.95 s, then the last instant 6 s
        (0.1, 1.0, 2),  # one step of 10 s overshoots: just 0 and 6 s
    ],
)
def test_frame_count_and_times(plan, fps, speed, expected) -> None:
    assert frame_count(plan, fps, speed) == expected
    times = frm.frame_times(plan, fps, speed)
    assert len(times) == expected
    assert times[0] == 0.0 and times[-1] == MAKESPAN
    steps = np.diff(times)
    np.testing.assert_allclose(steps[:-1], speed / fps)
    assert 0.0 < steps[-1] <= speed / fps + 1e-12


def test_frame_count_of_an_instant_plan(plan) -> None:
    assert frame_count(replace(plan, makespan=0.0), 20, 1.0) == 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"fps": 0}, "fps"),
        ({"fps": -5}, "fps"),
        ({"fps": math.nan}, "fps"),
        ({"speed": 0.0}, "speed"),
        ({"speed": -1.0}, "speed"),
        ({"speed": math.inf}, "speed"),
        ({"trail_s": -1.0}, "trail_s"),
    ],
)
def test_bad_arguments_raise_animation_error(sc, plan, tmp_path, kwargs, field) -> None:
    with pytest.raises(AnimationError, match=f"^{field}: ") as info:
        animate(sc, plan, tmp_path / "x.gif", **kwargs)
    assert isinstance(info.value, ValueError)
    assert list(tmp_path.iterdir()) == []


def test_too_many_frames_is_refused_before_rendering(sc, plan, tmp_path) -> None:
    with pytest.raises(AnimationError, match=f"at most {MAX_FRAMES}"):
        animate(sc, plan, tmp_path / "x.gif", fps=1000, speed=0.5)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["x.avi", "x.png", "x"])
def test_unknown_suffix_lists_known_formats(sc, plan, tmp_path, name) -> None:
    with pytest.raises(AnimationError, match=r"known: \.gif, \.html, \.mp4"):
        animate(sc, plan, tmp_path / name)


# -- interpolated state and the red flash ------------------------------------------------------


@pytest.mark.parametrize("t", [0.0, 1.0, 1.025, 2.5, 3.0, 4.71, 6.0])
def test_frame_state_interpolates_the_closed_form(sc, plan, t) -> None:
    state = frm.frame_state(sc, plan, t)
    s = float(arc_length(np.array(t)))
    expected = [[s, 0.0], [4.0 - s, 0.5], [s, -2.5]]
    # Linear interpolation between 0.05 s samples of a parabola errs by at most a dt^2 / 8.
    np.testing.assert_allclose(state.positions, expected, atol=A_MAX * 0.05**2 / 8 + 1e-12)
    np.testing.assert_allclose(state.headings, [0.0, math.pi, 0.0])


def test_too_close_pairs_follow_the_required_separation(sc, plan) -> None:
    # a and b are sqrt((4 - 2 s)^2 + 0.25) apart; below 0.6 m (sum of radii) while
    # |4 - 2 s| < sqrt(0.11), i.e. s in (1.834, 2.166) m, t in (2.834, 3.166) s.
    assert frm.frame_state(sc, plan, 3.0).too_close == {(0, 1)}
    assert frm.frame_state(sc, plan, 2.9).too_close == {(0, 1)}
    assert frm.frame_state(sc, plan, 2.8).too_close == frozenset()
    assert frm.frame_state(sc, plan, 0.0).too_close == frozenset()
    assert frm.frame_state(sc, plan, 3.2).too_close == frozenset()


def _is_red(color) -> bool:
    r, g, b = matplotlib.colors.to_rgb(color)
    return r > 0.8 and g < 0.1 and b < 0.1


def test_red_flash_on_a_too_close_frame(sc, plan) -> None:
    _, artists = art.build_figure(sc, plan, trail_s=1.5, dpi=30)
    artists.update(frm.frame_state(sc, plan, 3.0))
    a, b, c = artists.discs
    for disc in (a, b):
        assert _is_red(disc.get_edgecolor()) and _is_red(disc.get_facecolor())
    assert not _is_red(c.get_edgecolor()) and not _is_red(c.get_facecolor())
    (segment,) = artists.pair_lines.get_segments()
    np.testing.assert_allclose(segment, [[2.0, 0.0], [2.0, 0.5]])
    assert _is_red(artists.pair_lines.get_color()[0])
    assert artists.clock.get_text() == "t = 3.00 s"

    # The same artists, moved on: no flash once the pair is apart again.
    artists.update(frm.frame_state(sc, plan, 5.0))
    assert not any(_is_red(d.get_facecolor()) for d in artists.discs)
    assert artists.pair_lines.get_segments() == []
    np.testing.assert_allclose(a.get_center(), [float(arc_length(np.array(5.0))), 0.0])
    assert artists.clock.get_text() == "t = 5.00 s"


def test_trail_covers_the_last_trail_seconds_and_fades(sc, plan) -> None:
    _, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=30)
    artists.update(frm.frame_state(sc, plan, 3.0))
    segments = artists.trails[0].get_segments()
    start, end = segments[0][0], segments[-1][1]
    np.testing.assert_allclose(start, [float(arc_length(np.array(2.0))), 0.0], atol=1e-12)
    np.testing.assert_allclose(end, [2.0, 0.0], atol=1e-12)
    alpha = artists.trails[0].get_colors()[:, 3]
    assert np.all(np.diff(alpha) > 0) and alpha[-1] == pytest.approx(art.TRAIL_ALPHA)
    # At t = 0 there is nothing behind the vehicle yet.
    artists.update(frm.frame_state(sc, plan, 0.0))
    assert artists.trails[0].get_segments() == []


def test_zero_radius_vehicle_is_a_fixed_size_marker(tmp_path) -> None:
    sc = scenario(radius_c=0.0)
    plan = straight_plan(sc)
    _, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=30)
    assert isinstance(artists.discs[0], mpatches.Circle)
    assert isinstance(artists.discs[2], Line2D)
    artists.update(frm.frame_state(sc, plan, 2.0))
    np.testing.assert_allclose(
        [artists.discs[2].get_xdata()[0], artists.discs[2].get_ydata()[0]], [1.0, -2.5]
    )
    assert animate(sc, plan, tmp_path / "p.gif", **FAST).stat().st_size > 0


# -- files ---------------------------------------------------------------------------------------


def test_gif_has_one_frame_per_step(sc, plan, tmp_path) -> None:
    out = animate(sc, plan, tmp_path / "fleet.gif", **FAST)
    assert out == tmp_path / "fleet.gif"
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == frame_count(plan, FAST["fps"], FAST["speed"]) == 7
    assert [p.name for p in tmp_path.iterdir()] == ["fleet.gif"]  # no temporary left


def test_html_is_a_standalone_page_with_every_frame(sc, plan, tmp_path) -> None:
    out = animate(sc, plan, tmp_path / "sub" / "fleet.html", **FAST)
    text = out.read_text(encoding="utf-8")
    assert text.lstrip().startswith("<!DOCTYPE html>") and "<html" in text
    assert "<title>anim &lt;test&gt;</title>" in text  # the name, escaped
    data = json.loads(re.search(r'id="fleet-data">(.*?)</script>', text, re.DOTALL).group(1))
    n = frame_count(plan, FAST["fps"], FAST["speed"])
    assert len(data["t"]) == n == 7
    assert all(len(v["x"]) == len(v["y"]) == len(v["heading"]) == n for v in data["vehicles"])
    assert 'type="range"' in text  # the slider
    assert "://" not in text  # nothing fetched from the network: works offline
    # a and b are too close around t = 3 s (see the flash test): frame 3 carries the pair.
    assert [3, 0, 1] in data["close"]
    assert [p.name for p in out.parent.iterdir()] == ["fleet.html"]


def test_mp4_written_or_clear_error_without_ffmpeg(sc, plan, tmp_path) -> None:
    target = tmp_path / "fleet.mp4"
    if shutil.which("ffmpeg") is None:
        with pytest.raises(AnimationError, match="needs ffmpeg on PATH"):
            animate(sc, plan, target, **FAST)
        assert list(tmp_path.iterdir()) == []
    else:
        animate(sc, plan, target, **FAST)
        assert target.read_bytes()[4:8] == b"ftyp"  # an ISO media file


def test_interrupted_run_keeps_the_old_file(sc, plan, tmp_path, monkeypatch) -> None:
    target = tmp_path / "fleet.gif"
    target.write_bytes(b"old")
    calls = {"n": 0}
    real_update = art.FleetArtists.update

    def failing_update(self, state):
        calls["n"] += 1
        if calls["n"] > 3:
            raise KeyboardInterrupt
        return real_update(self, state)

    monkeypatch.setattr(art.FleetArtists, "update", failing_update)
    with pytest.raises(KeyboardInterrupt):
        animate(sc, plan, target, **FAST)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["fleet.gif"]


def test_overwrites_an_existing_file(sc, plan, tmp_path) -> None:
    target = tmp_path / "fleet.gif"
    target.write_bytes(b"old")
    animate(sc, plan, target, **FAST)
    assert target.read_bytes()[:6] == b"GIF89a"


def test_too_close_pairs_chunked_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 4.0, size=(25, 6, 2))  # (F, V, 2)
    required = np.full((6, 6), 0.7)
    np.fill_diagonal(required, 0.0)
    chunked = frm.too_close_pairs(positions, required, max_elements=40)
    for f, pairs in enumerate(chunked):
        d = np.linalg.norm(positions[f][:, None] - positions[f][None, :], axis=-1)
        expected = {(k, l) for k in range(6) for l in range(k + 1, 6) if d[k, l] < 0.7}
        assert pairs == expected
    assert any(chunked) and not all(chunked)  # the draw exercises both cases
