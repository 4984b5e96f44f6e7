"""GIF frames made by blitting: the same pictures as a full redraw, one per frame, small files."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import numpy as np
from PIL import Image

from fleetplan.viz import artists as art
from fleetplan.viz.animate import animate, frame_count
from fleetplan.viz.blit import blitted_frames
from fleetplan.viz.frames import fleet_states, frame_times


def test_moving_artists_are_animated_and_left_out_of_the_background(yard) -> None:
    sc, plan = yard
    _, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=40)
    assert artists.moving and all(a.get_animated() for a in artists.moving)
    assert len(artists.labels) == 2
    assert [label.get_text() for label in artists.labels] == ["north-1", "south-2"]
    zorders = [a.get_zorder() for a in artists.moving]
    assert zorders == sorted(zorders)


def test_a_blitted_frame_matches_a_full_redraw(yard) -> None:
    sc, plan = yard
    states = fleet_states(sc, plan, frame_times(plan, 2, 1.0))
    fig, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=50)
    picks = [states[f] for f in (0, 2, 5)]
    blitted = list(blitted_frames(fig, artists, picks))
    for frame, state in zip(blitted, picks, strict=True):
        artists.update(state)
        for artist in artists.moving:
            artist.set_animated(False)
        fig.canvas.draw()
        full = np.asarray(fig.canvas.buffer_rgba())
        for artist in artists.moving:
            artist.set_animated(True)
        assert frame.shape == full.shape
        # Blitting draws the moving artists over every static one; a full draw interleaves
        # them by zorder (the goal arrows lie above the trails): a few pixels may differ.
        differ = np.any(frame != full, axis=-1)
        assert differ.mean() < 0.003
    assert not np.array_equal(blitted[0], blitted[1])  # the fleet moved


def test_gif_frame_count_size_and_file_size(yard, tmp_path) -> None:
    sc, plan = yard
    fig, _ = art.build_figure(sc, plan, trail_s=1.5, dpi=40)
    out = animate(sc, plan, tmp_path / "yard.gif", fps=5, dpi=40)
    with Image.open(out) as gif:
        assert gif.n_frames == frame_count(plan, 5) == 24  # makespan 4.4 s: 0, 0.2, ..., 4.4
        assert gif.size == fig.canvas.get_width_height()
        assert gif.size[0] == 300  # 7.5 in at 40 dpi: the scene and the legend beside it
        assert gif.info["duration"] == 200  # ms: 5 frames per second of real time
        assert gif.info["loop"] == 0
    assert out.stat().st_size < 150_000
