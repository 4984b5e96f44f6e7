"""ROS map YAML + PGM/PNG reading: map_server / Nav2 semantics checked against hand-computed cells,
every bad map refused with the field named, and the image's top row at the map's top."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from fleetplan.io.errors import ScenarioError
from fleetplan.io.raster import parse_pgm
from fleetplan.io.ros_map import read_ros_map

Image = pytest.importorskip("PIL.Image")

META = {
    "image": "m.pgm",
    "resolution": 0.1,
    "origin": [1.0, 2.0, 0.0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
}


def pgm_bytes(image: np.ndarray, magic: str = "P5", maxval: int = 255) -> bytes:
    """A PGM file of ``image`` ``(rows, cols)`` (row 0 the top), with a comment in its header."""
    rows, cols = image.shape
    header = f"{magic}\n# written by a test\n{cols} {rows}\n{maxval}\n".encode()
    if magic == "P2":
        return header + "\n".join(" ".join(map(str, row)) for row in image).encode() + b"\n"
    dtype = np.uint8 if maxval < 256 else np.dtype(">u2")
    return header + image.astype(dtype).tobytes()


def write_map(folder: Path, pixels: bytes | np.ndarray, **fields: Any) -> Path:
    """``m.yaml`` (``META`` with ``fields``; a None value drops the key) next to its image
    ``pixels`` (a grey image, or the file's bytes; ``b""`` leaves an existing file alone)."""
    meta = {k: v for k, v in {**META, **fields}.items() if v is not None}
    data = pgm_bytes(pixels) if isinstance(pixels, np.ndarray) else pixels
    if isinstance(meta.get("image"), str) and data:
        (folder / meta["image"]).write_bytes(data)
    path = folder / "m.yaml"
    path.write_text(yaml.safe_dump(meta))
    return path


#: Grey values across both thresholds (occupied_thresh 0.65, free_thresh 0.196), and their cells
#: by p = (255 - v) / 255: p > 0.65 iff v <= 89; p < 0.196 iff v >= 206.
VALUES = np.array([[0, 89, 90, 100, 204, 205, 206, 254, 255]], dtype=np.uint8)
TRINARY = "OOUUUUFFF"
#: negate: p = v / 255, so p > 0.65 iff v >= 166 and p < 0.196 iff v <= 49.
NEGATED_VALUES = np.array([[0, 49, 50, 165, 166, 255]], dtype=np.uint8)
NEGATED = "FFUUOO"


def cells(grid: Any) -> str:
    """The bottom row of a map as letters: O occupied, U unknown, F free."""
    occ, unk = grid.occupied[0], grid.unknown[0]
    return "".join("O" if o else "U" if u else "F" for o, u in zip(occ, unk, strict=True))


def test_trinary_thresholds_match_hand_computed_cells(tmp_path: Path) -> None:
    grid = read_ros_map(write_map(tmp_path, VALUES))
    assert cells(grid) == TRINARY
    assert not (grid.occupied & grid.unknown).any()


def test_negate_swaps_black_and_white_not_the_thresholds(tmp_path: Path) -> None:
    grid = read_ros_map(write_map(tmp_path, NEGATED_VALUES, negate=1))
    assert cells(grid) == NEGATED
    assert cells(read_ros_map(write_map(tmp_path, NEGATED_VALUES, negate=True))) == NEGATED


def test_a_value_exactly_at_a_threshold_is_unknown(tmp_path: Path) -> None:
    # p = 1 - 102/255 = 0.6 exactly (also in binary floating point): not "> occupied_thresh".
    # 1 - 153/255 = 0.4 exactly: not "< free_thresh" either.
    image = np.array([[102, 153]], dtype=np.uint8)
    grid = read_ros_map(write_map(tmp_path, image, occupied_thresh=0.6, free_thresh=0.4))
    assert 1 - 102 / 255 == 0.6 and 1 - 153 / 255 == 0.4
    assert cells(grid) == "UU"


def test_raw_mode_reads_values_as_cell_values(tmp_path: Path) -> None:
    # raw: the cell value is the pixel (0..100), unknown above 100; Nav2's costmap then reads 100
    # as occupied and 0..99 as free. Thresholds and negate play no part.
    image = np.array([[0, 99, 100, 101, 255]], dtype=np.uint8)
    grid = read_ros_map(write_map(tmp_path, image, mode="raw", negate=1))
    assert cells(grid) == "FFOUU"


def test_scale_mode_transparent_unknown_and_in_between_free(tmp_path: Path) -> None:
    # scale, thresholds 0.65 / 0.196, shade from R, G, B only: opaque black p = 1 -> occupied;
    # white p = 0 -> free; grey 128: p = 0.498, rint(100 (0.498 - 0.196) / 0.454) = 67 and
    # grey 90: p = 0.647, rint(99.4) = 99, both free for Nav2's costmap (only 100 is lethal);
    # any transparency -> unknown, even black.
    pixels = [[0, 0, 0, 255], [255] * 4, [128] * 3 + [255], [0, 0, 0, 0], [255] * 3 + [254]]
    pixels.append([90] * 3 + [255])
    Image.fromarray(np.array([pixels], np.uint8), "RGBA").save(tmp_path / "m.png")
    grid = read_ros_map(write_map(tmp_path, b"", image="m.png", mode="scale"))
    assert cells(grid) == "OFFUUF"


def test_trinary_rgba_averages_alpha_in_like_nav2(tmp_path: Path) -> None:
    # shade = (R + G + B + A) / 4 / 255. Opaque black: 0.25 -> p 0.75 occupied. Transparent
    # black: 0 -> p 1 occupied. Transparent white: 0.75 -> p 0.25 unknown. Opaque white: free.
    image = np.array([[[0, 0, 0, 255], [0, 0, 0, 0], [255, 255, 255, 0], [255] * 4]], np.uint8)
    Image.fromarray(image, "RGBA").save(tmp_path / "m.png")
    assert cells(read_ros_map(write_map(tmp_path, b"", image="m.png"))) == "OOUF"


def test_rgb_is_the_mean_of_its_channels(tmp_path: Path) -> None:
    # (0, 0, 255): mean 85 -> p 0.667 occupied; (0, 255, 255): 170 -> p 0.333 unknown.
    image = np.array([[[0, 0, 255], [0, 255, 255], [255, 255, 250]]], np.uint8)
    Image.fromarray(image, "RGB").save(tmp_path / "m.png")
    assert cells(read_ros_map(write_map(tmp_path, b"", image="m.png"))) == "OUF"


def random_map_image(seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.choice(np.array([0, 100, 205, 254], dtype=np.uint8), size=(17, 23))


@pytest.mark.parametrize("form", ["P2", "P5-16", "png", "png-16", "png-LA", "png-P"])
def test_pgm_p5_p2_and_png_give_the_same_grid(tmp_path: Path, form: str) -> None:
    image = random_map_image()
    reference = read_ros_map(write_map(tmp_path, pgm_bytes(image, "P5")))
    other = tmp_path / "other"
    other.mkdir()
    if form == "P2":
        path = write_map(other, pgm_bytes(image, "P2"))
    elif form == "P5-16":
        path = write_map(other, pgm_bytes(image.astype(np.uint16) * 257, "P5", 65535))
    else:
        pil = {
            "png": Image.fromarray(image, "L"),
            "png-16": Image.fromarray(image.astype(np.uint16) * 257),
            "png-LA": Image.fromarray(image, "L").convert("LA"),
            "png-P": Image.fromarray(image, "L").convert("P"),
        }[form]
        pil.save(other / "m.png")
        path = write_map(other, b"", image="m.png")
    grid = read_ros_map(path)
    if form == "png-LA":
        # trinary averages the (opaque) alpha in: (3 v + 255) / 4 is another shade, so compare
        # with the same rule applied by hand: occupied iff p = 1 - (3 v + 255) / 1020 > 0.65.
        p = 1 - (3 * image[::-1].astype(float) + 255) / 1020
        assert np.array_equal(grid.occupied, p > 0.65)
        assert np.array_equal(grid.unknown, (p <= 0.65) & (p >= 0.196))
        return
    assert np.array_equal(grid.occupied, reference.occupied)
    assert np.array_equal(grid.unknown, reference.unknown)


def test_image_top_left_pixel_is_the_maps_top_left(tmp_path: Path) -> None:
    image = np.full((4, 5), 254, dtype=np.uint8)
    image[0, 0] = 0  # the picture's top-left pixel
    grid = read_ros_map(write_map(tmp_path, image))  # origin (1, 2), 0.1 m cells
    assert grid.shape == (4, 5)
    assert grid.extent == pytest.approx((1.0, 2.0, 1.5, 2.4))
    (row,), (col,) = np.nonzero(grid.occupied)
    assert (row, col) == (3, 0)  # the grid's top row, first column
    assert grid.cell_center(row, col) == pytest.approx((1.05, 2.35))
    r, c = grid.cell_index(np.array([[1.01, 2.39], [1.49, 2.01], [0.9, 2.1]]))
    assert r.tolist() == [3, 0, -1] and c.tolist() == [0, 4, -1]


def test_image_path_relative_to_the_yaml_or_absolute(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "site.pgm").write_bytes(pgm_bytes(VALUES))
    meta = tmp_path / "maps" / "site.yaml"
    text = "\n".join(f"{k}: {v}" for k, v in META.items() if k != "image")
    meta.write_text(f"image: site.pgm\n{text}\n")
    assert cells(read_ros_map(meta)) == TRINARY
    meta.write_text(f"image: {tmp_path / 'maps' / 'site.pgm'}\n{text}\n")
    assert cells(read_ros_map(meta)) == TRINARY


def test_map_is_read_only_and_compares_by_value(tmp_path: Path) -> None:
    path = write_map(tmp_path, VALUES)
    grid = read_ros_map(path)
    assert grid == read_ros_map(path)
    with pytest.raises(ValueError):
        grid.occupied[0, 0] = False


GOOD = np.full((3, 4), 254, dtype=np.uint8)

BAD_MAPS = [
    # (fields, image bytes or None for a good one, field named, words in the reason)
    ({"image": None}, None, "map.image", "required"),
    ({"image": "missing.pgm"}, b"", "map.image", "no such image file"),
    ({"image": 3}, None, "map.image", "must be a file name"),
    ({}, pgm_bytes(GOOD)[:-2], "map.image", "truncated P5 data"),
    ({}, pgm_bytes(GOOD) + b"\x00\x01", "map.image", "wrong size"),
    ({}, pgm_bytes(GOOD, "P2").rsplit(b" ", 1)[0], "map.image", "truncated P2 data"),
    ({}, pgm_bytes(GOOD, "P2") + b" 7", "map.image", "wrong size P2 data"),
    ({}, pgm_bytes(GOOD, "P2").replace(b"254", b"2x4", 1), "map.image", "decimal integers"),
    ({}, b"P5\n4 three\n255\n" + bytes(12), "map.image", "height is missing"),
    ({}, b"P5\n0 3\n255\n", "map.image", "empty"),
    ({}, b"P5\n4 3\n0\n" + bytes(12), "map.image", "maxval must be 1 to 65535"),
    ({}, pgm_bytes(np.full((3, 4), 200), "P5", 100), "map.image", "exceeds the maxval 100"),
    ({}, b"not an image at all", "map.image", "cannot read image"),
    ({"mode": "fancy"}, None, "map.mode", "unknown mode 'fancy'; known: trinary, scale, raw"),
    ({"mode": 3}, None, "map.mode", "unknown mode"),
    ({"resolution": "fast"}, None, "map.resolution", "must be a number"),
    ({"resolution": True}, None, "map.resolution", "must be a number"),
    ({"resolution": 0}, None, "map.resolution", "must be > 0"),
    ({"resolution": float("nan")}, None, "map.resolution", "finite"),
    ({"resolution": None}, None, "map.resolution", "required"),
    ({"origin": [1.0, 2.0]}, None, "map.origin", "3 numbers"),
    ({"origin": ["a", 2.0, 0.0]}, None, "map.origin", "must be a number"),
    ({"origin": None}, None, "map.origin", "required"),
    ({"origin": [0.0, 0.0, 0.5]}, None, "map.origin", "rotated map is not supported"),
    ({"occupied_thresh": 1.5}, None, "map.occupied_thresh", "must be in [0, 1]"),
    ({"occupied_thresh": "high"}, None, "map.occupied_thresh", "must be a number"),
    ({"free_thresh": -0.1}, None, "map.free_thresh", "must be in [0, 1]"),
    ({"free_thresh": None}, None, "map.free_thresh", "required"),
    ({"free_thresh": 0.7}, None, "map.free_thresh", "must be <= occupied_thresh"),
    ({"mode": "scale", "free_thresh": 0.65}, None, "map.free_thresh", "< occupied_thresh"),
    ({"negate": 2}, None, "map.negate", "must be 0, 1, false or true"),
    ({"negate": "yes"}, None, "map.negate", "must be 0, 1"),
    ({"negate": None}, None, "map.negate", "required"),
]


@pytest.mark.parametrize(("fields", "image", "field", "words"), BAD_MAPS)
def test_bad_map_names_its_field(
    tmp_path: Path, fields: dict[str, Any], image: bytes | None, field: str, words: str
) -> None:
    path = write_map(tmp_path, pgm_bytes(GOOD) if image is None else image, **fields)
    with pytest.raises(ScenarioError) as info:
        read_ros_map(path)
    assert info.value.field == field
    assert words in info.value.reason
    assert "\n" not in str(info.value)


def test_missing_or_broken_yaml_names_the_map(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"^map: .*no such file"):
        read_ros_map(tmp_path / "absent.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match=r"^site: .*must be a mapping"):
        read_ros_map(tmp_path / "list.yaml", field="site")


def test_png_without_pillow_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    Image.fromarray(GOOD, "L").save(tmp_path / "m.png")
    path = write_map(tmp_path, b"", image="m.png")
    monkeypatch.setitem(sys.modules, "PIL", None)  # import PIL now raises ImportError
    with pytest.raises(ScenarioError, match=r"fleetplan\[ros\]") as info:
        read_ros_map(path)
    assert info.value.field == "map.image"
    assert read_ros_map(write_map(tmp_path, GOOD)).shape == (3, 4)  # PGM needs no Pillow


def test_parse_pgm_accepts_comments_and_trailing_newline() -> None:
    raw = b"P5 # comment\n2 # two\n 1\n# maxval next\n255\n\x00\xfe\n"
    raster = parse_pgm(raw, "f")
    assert raster.shape == (1, 2) and raster.channels[0, :, 0].tolist() == [0, 254]
