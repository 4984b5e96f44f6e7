"""The batch database: the rows of the batch CSV in an SQLite file (standard-library sqlite3).

One table, ``batch_rows``, one row per task, with the columns of
:data:`~fleetplan.batch.columns.COLUMNS` (INTEGER, REAL, TEXT; booleans as 0/1, unknown values
NULL), in the order the tasks finished. Each row is committed as it is written, so a kill loses
at most the row then being written, and another program may read the file while a batch runs.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

from fleetplan.batch.columns import COLUMNS, from_sql, sql_type, to_sql
from fleetplan.batch.inputs import BatchError

__all__ = ["DATABASE_SUFFIXES", "TABLE", "DatabaseStore", "read_database"]

DATABASE_SUFFIXES = (".sqlite", ".sqlite3", ".db")
TABLE = "batch_rows"
_NOT_NULL = frozenset({"instance", "set", "seed", "setting", "feasible", "verified", "error"})
_QUOTED = ", ".join(f'"{c}"' for c in COLUMNS)


class DatabaseStore:
    """A batch database opened for a batch: created with its table, or checked; ``rows`` are
    the rows it held then. Use as a context manager; :meth:`write` commits one row."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: list[dict[str, Any]] = []
        self.connection: sqlite3.Connection | None = None

    def __enter__(self) -> Self:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.connection = sqlite3.connect(self.path)
        try:
            if not _table_columns(self.connection, self.path):
                with self.connection:
                    self.connection.execute(_create_statement())
            self.rows = _select(self.connection, self.path)
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        if self.connection is not None:
            self.connection.close()
            self.connection = None

    def write(self, row: Mapping[str, Any]) -> None:
        if self.connection is None:
            raise RuntimeError("the database is not open")
        marks = ", ".join("?" for _ in COLUMNS)
        with self.connection:  # commits on leaving: the row is on disk
            self.connection.execute(
                f"INSERT INTO {TABLE} ({_QUOTED}) VALUES ({marks})",
                [to_sql(row.get(c)) for c in COLUMNS],
            )


def read_database(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a batch database with their types back (int, bool, float, None)."""
    target = Path(path)
    if not target.is_file():
        raise BatchError(f"{target}: no such file")
    # Read-only: reading never creates or changes the file (nor its journal).
    connection = sqlite3.connect(f"{target.resolve().as_uri()}?mode=ro", uri=True)
    try:
        if not _table_columns(connection, target):
            raise BatchError(f"{target}: not a fleetplan batch database (no table {TABLE})")
        return _select(connection, target)
    finally:
        connection.close()


def _create_statement() -> str:
    cells = ", ".join(
        f'"{c}" {sql_type(c)}' + (" NOT NULL" if c in _NOT_NULL else "") for c in COLUMNS
    )
    return f"CREATE TABLE {TABLE} ({cells})"


def _table_columns(connection: sqlite3.Connection, path: Path) -> tuple[str, ...]:
    """The columns of the batch table, () when the file has no tables at all; a
    :class:`BatchError` for a file that is not SQLite or holds some other database."""
    try:
        tables = [r[0] for r in connection.execute("SELECT name FROM sqlite_master")]
        if TABLE not in tables:
            if tables:
                raise BatchError(f"{path}: not a fleetplan batch database (no table {TABLE})")
            return ()
        columns = tuple(r[1] for r in connection.execute(f"PRAGMA table_info({TABLE})"))
    except sqlite3.DatabaseError as exc:
        raise BatchError(f"{path}: not an SQLite database ({exc})") from None
    if columns != COLUMNS:
        raise BatchError(
            f"{path}: not a fleetplan batch database (expected columns {', '.join(COLUMNS)})"
        )
    return columns


def _select(connection: sqlite3.Connection, path: Path) -> list[dict[str, Any]]:
    """Every row, in the order written, with its types back."""
    rows = []
    cursor = connection.execute(f"SELECT rowid, {_QUOTED} FROM {TABLE} ORDER BY rowid")
    for rowid, *values in cursor:
        try:
            rows.append({c: from_sql(c, v) for c, v in zip(COLUMNS, values)})
        except (TypeError, ValueError):
            raise BatchError(f"{path}: row {rowid}: malformed row") from None
    return rows
