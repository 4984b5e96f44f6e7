"""The batch CSV: one row per task, appended and flushed as tasks finish, read back with types.

A row's key is (instance, seed, setting); a batch run again skips every key already in its CSV.
A last line without its newline is a row cut off by a kill: it is removed, and its task runs
again.
"""

from __future__ import annotations

import csv
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from fleetplan.batch.inputs import BatchError

log = logging.getLogger(__name__)

__all__ = ["COLUMNS", "CsvAppender", "Key", "prepare_csv", "read_rows", "row_key"]

COLUMNS: tuple[str, ...] = (
    "instance",
    "set",
    "seed",
    "setting",
    "agents",
    "feasible",
    "verified",
    "makespan",
    "sum_of_finish_times",
    "plan_time_s",
    "closest_approach",
    "error",
)
_INT_COLUMNS = ("seed", "agents")
_BOOL_COLUMNS = ("feasible", "verified")
_FLOAT_COLUMNS = ("makespan", "sum_of_finish_times", "plan_time_s", "closest_approach")

Key = tuple[str, int, str]  # (instance, seed, setting)


def row_key(row: Mapping[str, Any]) -> Key:
    """The (instance, seed, setting) a row belongs to."""
    return (str(row["instance"]), int(row["seed"]), str(row["setting"]))


def prepare_csv(path: Path) -> set[Key]:
    """Create ``path`` with the header, or check an existing one; returns the keys it holds.

    A last line without its newline is a row cut off by a kill: it is removed, and its task
    runs again.
    """
    if not path.exists() or path.stat().st_size == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="", encoding="utf-8") as fh:
            csv.writer(fh, lineterminator="\n").writerow(COLUMNS)
        return set()
    with path.open("rb+") as fh:
        data = fh.read()
        if not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            if cut == 0:
                raise BatchError(f"{path}: not a fleetplan batch CSV (no complete header line)")
            fh.truncate(cut)
            log.warning("%s: removed an incomplete last row", path)
    return {row_key(row) for row in read_rows(path)}


class CsvAppender:
    """Appends rows to the batch CSV, flushing each so that a kill loses nothing written."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __enter__(self) -> Self:
        self.fh = self.path.open("a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        return self

    def __exit__(self, *exc: object) -> None:
        self.fh.close()

    def write(self, row: Mapping[str, Any]) -> None:
        self.writer.writerow([_cell(row.get(c)) for c in COLUMNS])
        self.fh.flush()


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return str(value)


def read_rows(csv_path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a batch CSV with their types back (int, bool, float, None for empty)."""
    path = Path(csv_path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            if tuple(reader.fieldnames or ()) != COLUMNS:
                raise BatchError(
                    f"{path}: not a fleetplan batch CSV (expected columns {', '.join(COLUMNS)})"
                )
            rows = []
            for line, raw in enumerate(reader, start=2):
                try:
                    rows.append(_typed(raw))
                except (TypeError, ValueError):
                    raise BatchError(f"{path}: line {line}: malformed row") from None
            return rows
    except FileNotFoundError:
        raise BatchError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise BatchError(f"{path}: not UTF-8 text") from None


def _typed(raw: Mapping[str, str | None]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for column in COLUMNS:
        text = raw.get(column)
        if text is None:
            raise ValueError(column)
        row[column] = _value(column, text)
    if row["seed"] is None:
        raise ValueError("seed")
    return row


def _value(column: str, text: str) -> Any:
    """One cell with its type back; ``ValueError`` for a cell that is not of its type."""
    if column in _INT_COLUMNS:
        return int(text) if text else None
    if column in _BOOL_COLUMNS:
        if text not in ("true", "false"):
            raise ValueError(column)
        return text == "true"
    if column in _FLOAT_COLUMNS:
        return float(text) if text else None
    return text
