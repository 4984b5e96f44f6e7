"""Result files as JSON: written compactly and atomically, read back with one-line errors.

What the JSON object holds is defined by :mod:`fleetplan.model.result`; this module only moves
it to and from disk.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from fleetplan.io.atomic import atomic_write_text
from fleetplan.io.errors import ResultError

__all__ = ["read_json", "read_result_json", "write_json"]


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as compact standard JSON (no NaN or Infinity) to ``path``, atomically."""
    return atomic_write_text(path, json.dumps(data, separators=(",", ":"), allow_nan=False))


def read_json(path: str | os.PathLike[str]) -> Any:
    """The JSON value in ``path``; OS and decoding errors propagate as they are."""
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def read_result_json(path: str | os.PathLike[str], expected_format: str) -> dict[str, Any]:
    """The JSON object in a result file; every problem is a :class:`ResultError` naming the
    file (``expected_format`` is quoted when the top level is not an object)."""
    p = Path(path)
    if not p.exists():
        raise ResultError(f"{p}: no such file")
    if p.is_dir():
        raise ResultError(f"{p}: is a directory, expected a result JSON file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ResultError(f"{p}: not valid UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise ResultError(f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno})") from None
    except OSError as exc:
        raise ResultError(f"{p}: cannot read ({exc.strerror})") from None
    if not isinstance(data, dict):
        raise ResultError(f"{p}: expected a JSON object with format {expected_format!r}")
    return data
