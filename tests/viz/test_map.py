"""The occupancy map drawn under the plan, the right way up (image row 0 is the top of the map),
in the figures, the GIF frames and the HTML page."""

from __future__ import annotations

import base64
import io
import json
import re

import matplotlib

matplotlib.use("Agg")  # tests only; the package itself never picks a backend

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image
from viz import scenes

from fleetplan.viz import artists as art
from fleetplan.viz import mapimage
from fleetplan.viz.animate import animate
from fleetplan.viz.blit import blitted_frames
from fleetplan.viz.frames import FrameState
from fleetplan.viz.plot import plot_paths


def grey_at(image: np.ndarray, ax, point: tuple[float, float]) -> float:
    """Mean RGB (0-255) of ``image`` (rows from the top) at world ``point`` drawn on ``ax``."""
    x, y = ax.transData.transform(point)
    row, col = round(float(image.shape[0] - y)), round(float(x))
    return float(np.asarray(image[row, col, :3], dtype=float).mean())


def test_shades_put_row_zero_at_the_top(map_scene) -> None:
    _, sc, _ = map_scene
    shades = mapimage.map_shades(sc.site_map.grid)
    assert shades.shape == (scenes.MAP_ROWS, scenes.MAP_COLS)
    expected = np.full(shades.shape, mapimage.FREE_SHADE)
    expected[2:7, 30:37] = mapimage.OCCUPIED_SHADE  # as written in the PGM, top row first
    expected[26:29, 2:6] = mapimage.UNKNOWN_SHADE
    np.testing.assert_array_equal(shades, expected)


def test_plot_draws_the_map_under_the_plan(map_scene, tmp_path) -> None:
    _, sc, plan = map_scene
    fig = Figure(figsize=(6.0, 5.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = plot_paths(sc, plan, ax=fig.add_subplot())
    png = tmp_path / "paths.png"
    fig.savefig(png, format="png", dpi=100)
    with Image.open(png) as im:
        pixels = np.asarray(im.convert("RGB"))
    assert grey_at(pixels, ax, scenes.OCCUPIED_POINT) < 80  # the occupied cells: dark
    assert grey_at(pixels, ax, scenes.MIRRORED_POINT) > 230  # not upside down: free there
    assert 150 < grey_at(pixels, ax, scenes.UNKNOWN_POINT) < 225  # unknown: grey
    (image,) = ax.get_images()
    assert image.get_zorder() < min(line.get_zorder() for line in ax.get_lines())
    assert any(c.get_label() == "map obstacle" for c in ax.collections)


def test_gif_frames_draw_the_map(map_scene, tmp_path) -> None:
    _, sc, plan = map_scene
    fig, artists = art.build_figure(sc, plan, trail_s=1.0, dpi=60)
    states = [FrameState(0.0, np.array([[0.6, 1.2]]), np.zeros(1), frozenset())]
    (frame,) = list(blitted_frames(fig, artists, states))
    ax = artists.moving[0].axes
    assert grey_at(frame, ax, scenes.OCCUPIED_POINT) < 80
    assert grey_at(frame, ax, scenes.MIRRORED_POINT) > 230
    out = animate(sc, plan, tmp_path / "m.gif", fps=4, dpi=40)
    assert out.read_bytes()[:6] == b"GIF89a"


def test_html_inlines_the_map_picture(map_scene, tmp_path) -> None:
    _, sc, plan = map_scene
    text = animate(sc, plan, tmp_path / "m.html", fps=5).read_text(encoding="utf-8")
    data = json.loads(re.search(r'id="fleet-data">(.*?)</script>', text, re.DOTALL).group(1))
    assert data["map"]["extent"] == list(sc.site_map.grid.extent) == [0.0, 0.0, 4.0, 3.0]
    uri = data["map"]["image"]
    assert uri.startswith("data:image/png;base64,")
    with Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1]))) as im:
        picture = np.asarray(im)
    np.testing.assert_array_equal(picture, mapimage.map_shades(sc.site_map.grid))
    assert data["map_outlines"] and data["polygons"] == [] and data["circles"] == []


def test_a_large_map_is_shrunk_keeping_every_occupied_cell(map_scene) -> None:
    _, sc, _ = map_scene
    grid = sc.site_map.grid
    uri, extent = mapimage.map_picture(grid, max_side=16)  # blocks of 3 x 3 cells
    with Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1]))) as im:
        picture = np.asarray(im)
    assert picture.shape == (10, 14)
    side = 3 * grid.resolution
    np.testing.assert_allclose(extent, [0.0, 3.0 - 10 * side, 14 * side, 3.0])
    x, y = scenes.OCCUPIED_POINT
    assert picture[int((extent[3] - y) / side), int((x - extent[0]) / side)] == 40
    x, y = scenes.MIRRORED_POINT
    assert picture[int((extent[3] - y) / side), int((x - extent[0]) / side)] == 255
    assert (picture == mapimage.OCCUPIED_SHADE).sum() >= 4  # 7 x 5 cells cover >= 2 x 2 blocks
