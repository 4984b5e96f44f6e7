"""Where a batch's rows go: a CSV file, or an SQLite database when the output's suffix is
``.sqlite``, ``.sqlite3`` or ``.db``; both hold the same columns and resume the same way.

A row's key is (instance, seed, setting, time_limit_s): a batch run again skips every task whose
key is already stored, failed rows included (delete a row to run it again), and a run with
another time limit makes new rows. A row written before fleetplan recorded time limits (no
``fleetplan_version``) stands for its task whatever the time limit, as it did then; a stored
absolute instance path (a batch run without a root folder) also matches the task of that file.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from fleetplan.batch.columns import COLUMNS, Key, row_key, time_limit_unknown
from fleetplan.batch.csvfile import CsvStore, read_csv
from fleetplan.batch.database import DATABASE_SUFFIXES, DatabaseStore, read_database

#: An open store: ``.rows`` (the rows there when it was opened) and ``.write(row)``.
RowStore = CsvStore | DatabaseStore

__all__ = [
    "COLUMNS",
    "DATABASE_SUFFIXES",
    "Key",
    "RowStore",
    "StoredRows",
    "is_database",
    "open_store",
    "read_rows",
    "row_key",
]


def is_database(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names an SQLite database (by its suffix) rather than a CSV file."""
    return Path(path).suffix.lower() in DATABASE_SUFFIXES


def open_store(path: str | os.PathLike[str]) -> RowStore:
    """The store of ``path``, by its suffix; open it with ``with`` (then ``.rows`` holds the
    rows already there, and ``.write(row)`` adds one, on disk at once)."""
    target = Path(path)
    return DatabaseStore(target) if is_database(target) else CsvStore(target)


def read_rows(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a batch CSV or database, with their types back (int, bool, float, None for
    empty or unknown); every row has every column of :data:`COLUMNS`."""
    return read_database(path) if is_database(path) else read_csv(path)


class StoredRows:
    """The rows already stored, found by task key (the last row of a key counts)."""

    def __init__(self, rows: Iterable[Mapping[str, Any]]) -> None:
        self.by_key: dict[Key, Mapping[str, Any]] = {}
        # Rows without a recorded time limit, by (instance, seed, setting).
        self.any_limit: dict[tuple[str, int, str], Mapping[str, Any]] = {}
        for row in rows:
            key = row_key(row)
            self.by_key[key] = row
            if time_limit_unknown(row):
                self.any_limit[key[:3]] = row

    def find(self, *keys: Key) -> Mapping[str, Any] | None:
        """The stored row of the first of ``keys`` (a task's, as recorded and by absolute
        path) that has one, else None."""
        for key in keys:
            row = self.by_key.get(key)
            if row is None:
                row = self.any_limit.get(key[:3])
            if row is not None:
                return row
        return None
