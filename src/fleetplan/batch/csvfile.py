"""The batch CSV: one row per task, appended and flushed as tasks finish, read back with types.

A last line without its newline is a row cut off by a kill: it is removed when the batch is
resumed, and its task runs again. A file with the header of an older fleetplan
(:data:`~fleetplan.batch.columns.LEGACY_COLUMNS`) reads with the newer columns ``None``; a batch
that resumes it first rewrites it with today's header (atomically, its rows unchanged, the new
cells empty), so that the file keeps one layout.
"""

from __future__ import annotations

import csv
import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from fleetplan.batch.columns import COLUMNS, LEGACY_COLUMNS, from_text, to_text
from fleetplan.batch.inputs import BatchError
from fleetplan.io.atomic import atomic_path

log = logging.getLogger(__name__)

__all__ = ["CsvStore", "read_csv"]


class CsvStore:
    """A batch CSV opened for a batch: created with the header, or checked (a cut-off last row
    removed, an older header brought up to date); ``rows`` are the rows it held then.

    Use as a context manager; :meth:`write` appends and flushes one row, so a kill loses no
    row written.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: list[dict[str, Any]] = []

    def __enter__(self) -> Self:
        self.rows = _prepare(self.path)
        self.fh = self.path.open("a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        return self

    def __exit__(self, *exc: object) -> None:
        self.fh.close()

    def write(self, row: Mapping[str, Any]) -> None:
        self.writer.writerow([to_text(row.get(c)) for c in COLUMNS])
        self.fh.flush()


def _prepare(path: Path) -> list[dict[str, Any]]:
    """Create ``path`` with the header, or check and mend an existing one; its rows."""
    if not path.exists() or path.stat().st_size == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="", encoding="utf-8") as fh:
            csv.writer(fh, lineterminator="\n").writerow(COLUMNS)
        return []
    with path.open("rb+") as fh:
        data = fh.read()
        if not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            if cut == 0:
                raise BatchError(f"{path}: not a fleetplan batch CSV (no complete header line)")
            fh.truncate(cut)
            log.warning("%s: removed an incomplete last row", path)
    rows, columns = _read(path)
    if columns == LEGACY_COLUMNS:
        _rewrite(path, rows)
        log.warning(
            "%s: written by an older fleetplan; rewrote it with the columns %s (empty in its "
            "%d old rows)",
            path,
            ", ".join(COLUMNS[len(LEGACY_COLUMNS) :]),
            len(rows),
        )
    return rows


def _rewrite(path: Path, rows: list[dict[str, Any]]) -> None:
    """``rows`` under today's header, replacing ``path`` atomically."""
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(COLUMNS)
        writer.writerows([to_text(row.get(c)) for c in COLUMNS] for row in rows)
        fh.flush()
        os.fsync(fh.fileno())


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a batch CSV with their types back (int, bool, float, None for empty).

    A file with an older header reads with the newer columns None (unknown).
    """
    return _read(Path(path))[0]


def _read(path: Path) -> tuple[list[dict[str, Any]], tuple[str, ...]]:
    """The typed rows of ``path`` and the columns its header names."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            columns = tuple(reader.fieldnames or ())
            if columns not in (COLUMNS, LEGACY_COLUMNS):
                raise BatchError(
                    f"{path}: not a fleetplan batch CSV (expected columns {', '.join(COLUMNS)})"
                )
            rows = []
            for line, raw in enumerate(reader, start=2):
                try:
                    rows.append(_typed(raw, columns))
                except (TypeError, ValueError):
                    raise BatchError(f"{path}: line {line}: malformed row") from None
            return rows, columns
    except FileNotFoundError:
        raise BatchError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise BatchError(f"{path}: not UTF-8 text") from None


def _typed(raw: Mapping[str, str | None], columns: tuple[str, ...]) -> dict[str, Any]:
    """One row with its types back; the columns the file lacks are None."""
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    for column in columns:
        text = raw.get(column)
        if text is None:  # a short line
            raise ValueError(column)
        row[column] = from_text(column, text)
    if None in raw:  # a long line: more cells than the header names
        raise ValueError("extra cells")
    if row["seed"] is None:
        raise ValueError("seed")
    return row
