"""Result files as JSON: written compactly and atomically, read back with one-line errors.

What the JSON object holds is defined by :mod:`fleetplan.model.result`; this module only moves
it to and from disk. A path ending in ``.gz`` (``r.json.gz``) is written gzip-compressed, and
every reader here takes gzip files whatever their name (they are told by their first bytes).
"""

from __future__ import annotations

import gzip
import json
import os
import zlib
from pathlib import Path
from typing import Any

from fleetplan.io.atomic import atomic_write_bytes, atomic_write_text
from fleetplan.io.errors import ResultError

__all__ = [
    "GZIP_LEVEL",
    "GZIP_MAGIC",
    "is_gzip_path",
    "json_text",
    "read_json",
    "read_result_json",
    "write_json",
]

#: The first two bytes of every gzip file (RFC 1952).
GZIP_MAGIC = b"\x1f\x8b"
#: Fast: packed samples are mostly short integers, which level 1 compresses to within 10 % of
#: level 6 in a fifth of the time (300 vehicles: 12.4 MB in 0.4 s against 11.4 MB in 1.9 s).
GZIP_LEVEL = 1


def is_gzip_path(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` asks for a gzip file: its name ends in ``.gz`` (any case)."""
    return os.fspath(path).lower().endswith(".gz")


def json_text(data: Any) -> str:
    """``data`` as compact standard JSON (no NaN or Infinity: ``ValueError``), one line."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False)


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as compact standard JSON to ``path``, atomically; gzip-compressed when
    the path ends in ``.gz`` (with no time stamp: the same data makes the same bytes)."""
    text = json_text(data)
    if not is_gzip_path(path):
        return atomic_write_text(path, text)
    packed = gzip.compress(text.encode("utf-8"), compresslevel=GZIP_LEVEL, mtime=0)
    return atomic_write_bytes(path, packed)


def _decoded(raw: bytes) -> bytes:
    """``raw`` itself, or decompressed when it is a gzip file."""
    return gzip.decompress(raw) if raw[:2] == GZIP_MAGIC else raw


def read_json(path: str | os.PathLike[str]) -> Any:
    """The JSON value in ``path`` (plain or gzip); OS, gzip and decoding errors propagate as
    they are."""
    with open(path, "rb") as fh:
        return json.loads(_decoded(fh.read()).decode("utf-8"))


def read_result_json(path: str | os.PathLike[str], expected_format: str) -> dict[str, Any]:
    """The JSON object in a result file (plain or gzip); every problem is a
    :class:`ResultError` naming the file (``expected_format`` is quoted when the top level is
    not an object)."""
    p = Path(path)
    if not p.exists():
        raise ResultError(f"{p}: no such file")
    if p.is_dir():
        raise ResultError(f"{p}: is a directory, expected a result JSON file")
    try:
        raw = p.read_bytes()
        data = json.loads(_decoded(raw).decode("utf-8"))
    except (EOFError, gzip.BadGzipFile, zlib.error) as exc:
        raise ResultError(f"{p}: not a complete gzip file ({exc})") from None
    except UnicodeDecodeError:
        raise ResultError(f"{p}: not valid UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise ResultError(f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno})") from None
    except OSError as exc:
        raise ResultError(f"{p}: cannot read ({exc.strerror})") from None
    if not isinstance(data, dict):
        raise ResultError(f"{p}: expected a JSON object with format {expected_format!r}")
    return data
