"""Raster images of occupancy maps: PGM (P5 binary and P2 plain, 8 or 16 bit) read with numpy,
every other format (PNG above all) through Pillow, an optional dependency (``fleetplan[ros]``).

An image comes back as a :class:`Raster`: its channels as integers ``(rows, cols, channels)``
with row 0 the TOP row of the picture (as stored in the file), the largest value a channel can
take, and the alpha channel when the image has one. What the values mean is
:mod:`fleetplan.io.ros_map`'s business.
"""

from __future__ import annotations

import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fleetplan.io.errors import ScenarioError

__all__ = ["MAX_IMAGE_BYTES", "MAX_PIXELS", "Raster", "parse_pgm", "read_raster"]

#: 10^8 pixels (a 10 000 x 10 000 map): far above a site map, bounds memory (about 1 GB at most).
MAX_PIXELS = 100_000_000
#: A plain (P2) PGM spends up to 6 bytes a pixel; no acceptable image file is larger.
MAX_IMAGE_BYTES = 6 * MAX_PIXELS + 4096

_PGM_MAGIC = (b"P5", b"P2")
_HEADER_SPACE = re.compile(rb"(?:\s|#[^\r\n]*)*")
_DIGITS = re.compile(rb"[0-9]+")


@dataclass(frozen=True, eq=False)
class Raster:
    """Pixel values ``channels`` ``(rows, cols, C)`` (C = 1 grey or 3 colour), ``alpha``
    ``(rows, cols)`` or None, both integers in ``[0, maxval]``; row 0 is the top of the picture."""

    channels: NDArray[np.integer]
    maxval: int
    alpha: NDArray[np.integer] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``: the picture's height and width in pixels."""
        return int(self.channels.shape[0]), int(self.channels.shape[1])


def read_raster(path: Path, field: str) -> Raster:
    """Read the image at ``path``; any problem raises :class:`ScenarioError` naming ``field``."""
    raw = _read_bytes(path, field)
    if raw[:2] in _PGM_MAGIC:
        return parse_pgm(raw, field)
    return _read_with_pillow(path, field)


def _read_bytes(path: Path, field: str) -> bytes:
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ScenarioError(field, f"{path} is not a regular file")
        if info.st_size > MAX_IMAGE_BYTES:
            raise ScenarioError(field, f"{path} is larger than {MAX_IMAGE_BYTES // 2**20} MB")
        return path.read_bytes()
    except ScenarioError:
        raise
    except FileNotFoundError:
        raise ScenarioError(field, f"no such image file {str(path)!r}") from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ScenarioError(field, f"cannot read image file {str(path)!r}: {reason}") from None


def parse_pgm(raw: bytes, field: str) -> Raster:
    """A PGM file's bytes (netpbm's P5 binary or P2 plain grey map) as a one-channel raster.

    Header: magic, width, height, maxval (1 to 65535), separated by whitespace and ``#``
    comments; then, for P5, one whitespace byte and exactly ``width * height`` samples of one
    byte (maxval < 256) or two big-endian bytes; for P2, as many decimal numbers.
    """
    magic = raw[:2]
    pos, numbers = 2, []
    for name in ("width", "height", "maxval"):
        pos = _HEADER_SPACE.match(raw, pos).end()  # type: ignore[union-attr]
        digits = _DIGITS.match(raw, pos)
        if digits is None:
            raise ScenarioError(field, f"PGM header: {name} is missing or not a number")
        numbers.append(int(digits.group()))
        pos = digits.end()
    width, height, maxval = numbers
    _check_header(width, height, maxval, field)
    if magic == b"P5":
        values = _p5_samples(raw, pos, width, height, maxval, field)
    else:
        values = _p2_samples(raw[pos:], width * height, field)
    if int(values.max()) > maxval:
        raise ScenarioError(field, f"pixel value {int(values.max())} exceeds the maxval {maxval}")
    return Raster(values.reshape(height, width, 1), maxval)


def _check_header(width: int, height: int, maxval: int, field: str) -> None:
    if width < 1 or height < 1:
        raise ScenarioError(field, f"PGM header: image is {width} x {height} pixels (empty)")
    if width * height > MAX_PIXELS:
        raise ScenarioError(
            field, f"image is {width} x {height} pixels, more than {MAX_PIXELS} in all"
        )
    if not 1 <= maxval <= 65535:
        raise ScenarioError(field, f"PGM header: maxval must be 1 to 65535, got {maxval}")


def _p5_samples(
    raw: bytes, pos: int, width: int, height: int, maxval: int, field: str
) -> NDArray[np.integer]:
    if pos >= len(raw) or raw[pos : pos + 1] not in (b" ", b"\t", b"\n", b"\r", b"\v", b"\f"):
        raise ScenarioError(field, "PGM header: no whitespace between maxval and the pixels")
    start = pos + 1
    size = 1 if maxval < 256 else 2
    need = width * height * size
    have = len(raw) - start
    if have < need:
        raise ScenarioError(
            field,
            f"truncated P5 data: {width} x {height} pixels need {need} bytes, the file has {have}",
        )
    if have > need and raw[start + need :].strip():
        raise ScenarioError(
            field,
            f"wrong size: {width} x {height} pixels need {need} bytes, the file has {have}",
        )
    dtype = np.uint8 if size == 1 else np.dtype(">u2")
    return np.frombuffer(raw, dtype=dtype, count=width * height, offset=start).astype(np.uint16)


def _p2_samples(body: bytes, count: int, field: str) -> NDArray[np.integer]:
    if b"#" in body:  # comments are allowed in a plain PGM's raster by some writers
        body = re.sub(rb"#[^\r\n]*", b" ", body)
    tokens = body.split()
    if len(tokens) != count:
        what = "truncated" if len(tokens) < count else "wrong size"
        raise ScenarioError(field, f"{what} P2 data: expected {count} pixels, found {len(tokens)}")
    text = np.array(tokens)  # bytes strings, as wide as the longest token
    if not np.char.isdigit(text).all():
        raise ScenarioError(field, "P2 data: pixels must be non-negative decimal integers")
    if text.dtype.itemsize > 5:  # 6 digits or more: above 65535 whatever they say
        raise ScenarioError(field, "P2 data: a pixel value exceeds 65535")
    values = text.astype(np.int64)
    if int(values.max()) > 65535:
        raise ScenarioError(field, f"P2 data: pixel value {int(values.max())} exceeds 65535")
    return values.astype(np.uint16)


def _read_with_pillow(path: Path, field: str) -> Raster:
    """PNG (and any other format Pillow reads) as grey or RGB channels plus alpha."""
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError:
        raise ScenarioError(
            field,
            "reading a PNG (non-PGM) map image needs Pillow: pip install 'fleetplan[ros]'",
        ) from None
    try:
        with Image.open(path) as img:
            cols, rows = img.size
            if rows * cols > MAX_PIXELS:
                raise ScenarioError(
                    field, f"image is {cols} x {rows} pixels, more than {MAX_PIXELS} in all"
                )
            return _pillow_raster(img)
    except ScenarioError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError) as exc:
        raise ScenarioError(field, f"cannot read image {str(path)!r}: {exc}") from None


def _pillow_raster(img: object) -> Raster:
    """Channels of a Pillow image: 16-bit grey keeps its 16 bits, palettes become RGB(A)."""
    mode = img.mode  # type: ignore[attr-defined]
    if mode.startswith("I"):  # 16-bit grey PNG ("I;16") or 32-bit int
        values = np.asarray(img).astype(np.int64)
        maxval = 65535
        if values.min() < 0 or values.max() > maxval:
            raise ValueError(f"grey values outside 0 to {maxval}")
        return Raster(values.astype(np.uint16)[..., None], maxval)
    if mode in ("1", "L", "LA", "RGB", "RGBA"):
        converted = img.convert("L") if mode == "1" else img  # type: ignore[attr-defined]
    elif "transparency" in img.info or mode in ("PA", "La"):  # type: ignore[attr-defined]
        converted = img.convert("RGBA")  # type: ignore[attr-defined]
    else:
        converted = img.convert("RGB")  # type: ignore[attr-defined]
    array = np.asarray(converted).astype(np.uint16)
    if array.ndim == 2:
        array = array[..., None]
    has_alpha = converted.mode in ("LA", "RGBA")
    alpha = array[..., -1] if has_alpha else None
    channels = array[..., :-1] if has_alpha else array
    return Raster(channels, 255, alpha)
