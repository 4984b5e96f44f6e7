"""Tests of fleetplan.batch.database: the SQLite store holds exactly the rows the CSV holds,
commits each row as it is written, reads without changing the file, and refuses other files."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path
from typing import Any

import pytest
from batch.batch_rows import full_row

from fleetplan.batch.columns import COLUMNS
from fleetplan.batch.csvfile import CsvStore, read_csv
from fleetplan.batch.database import TABLE, DatabaseStore, read_database
from fleetplan.batch.inputs import BatchError


def some_rows() -> list[dict[str, Any]]:
    return [
        full_row(0),
        full_row(1, agents=None, makespan=None, feasible=False, time_limit_s=None, error=""),
        full_row(2, kernels_compiled=False, host=None, finished_at=None, closest_approach=4.0),
        full_row(3, kernels_compiled=None, fleetplan_version=None, set="", setting="default"),
    ]


def test_round_trip_equals_the_csv_rows(tmp_path: Path) -> None:
    rows = some_rows()
    for store in (CsvStore(tmp_path / "r.csv"), DatabaseStore(tmp_path / "deep" / "r.sqlite")):
        with store:
            assert store.rows == []
            for row in rows:
                store.write(row)
    from_db = read_database(tmp_path / "deep" / "r.sqlite")
    assert from_db == read_csv(tmp_path / "r.csv") == rows
    # Types, not just equal values: 0.1 + 0.2 keeps every bit, booleans are booleans again.
    assert from_db[0]["makespan"] == 0.1 + 0.2 and type(from_db[0]["seed"]) is int
    assert from_db[0]["kernels_compiled"] is True and from_db[2]["kernels_compiled"] is False
    assert from_db[1]["feasible"] is False and from_db[3]["kernels_compiled"] is None
    with DatabaseStore(tmp_path / "deep" / "r.sqlite") as again:  # resume: the rows it holds
        assert again.rows == rows


def test_each_row_is_committed_as_it_is_written(tmp_path: Path) -> None:
    path = tmp_path / "r.db"
    with DatabaseStore(path) as store:
        store.write(full_row(0))
        # Another connection (another process, or a kill now) sees the row already.
        assert [r["seed"] for r in read_database(path)] == [0]
        store.write(full_row(1))
        assert [r["seed"] for r in read_database(path)] == [0, 1]
    with sqlite3.connect(path) as db:
        types = dict(db.execute(f"SELECT name, type FROM pragma_table_info('{TABLE}')").fetchall())
    assert types["seed"] == "INTEGER" and types["makespan"] == "REAL"
    assert types["feasible"] == "INTEGER" and types["host"] == "TEXT"
    assert tuple(types) == COLUMNS


def test_reading_changes_nothing(tmp_path: Path) -> None:
    with pytest.raises(BatchError, match="no such file"):
        read_database(tmp_path / "none.sqlite")
    assert not (tmp_path / "none.sqlite").exists()
    path = tmp_path / "r.sqlite"
    with DatabaseStore(path) as store:
        store.write(full_row(0))
    before = path.read_bytes()
    assert len(read_database(path)) == 1
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.sqlite"]  # no journal left


def test_foreign_files_are_refused(tmp_path: Path) -> None:
    text = tmp_path / "text.sqlite"
    text.write_text("instance,set\n", encoding="utf-8")
    other = tmp_path / "other.db"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE people (name TEXT)")
    odd = tmp_path / "odd.db"
    with sqlite3.connect(odd) as db:
        db.execute(f"CREATE TABLE {TABLE} (instance TEXT)")
    for path, message in (
        (text, "not an SQLite database"),
        (other, f"not a fleetplan batch database (no table {TABLE})"),
        (odd, "not a fleetplan batch database (expected columns instance, set"),
    ):
        with pytest.raises(BatchError) as info:
            read_database(path)
        assert str(info.value).startswith(f"{path}: {message}")
        with pytest.raises(BatchError, match=re.escape(message)), DatabaseStore(path):
            pass
    assert text.read_text(encoding="utf-8") == "instance,set\n"


def test_malformed_rows_name_their_row(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    with DatabaseStore(path) as store:
        store.write(full_row(0))
        store.write(full_row(1))
    with sqlite3.connect(path) as db:
        db.execute(f"UPDATE {TABLE} SET feasible = 7 WHERE seed = 1")
    with pytest.raises(BatchError, match=r"r.sqlite: row 2: malformed row$"):
        read_database(path)
