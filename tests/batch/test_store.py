"""Tests of fleetplan.batch.store: the output kind by suffix, and which stored row stands for a
task (the time limit is part of the key; rows of an older fleetplan stand for any time limit)."""

from __future__ import annotations

from pathlib import Path

import pytest
from batch.batch_rows import full_row

from fleetplan.batch.columns import row_key
from fleetplan.batch.csvfile import CsvStore
from fleetplan.batch.database import DatabaseStore
from fleetplan.batch.store import StoredRows, is_database, open_store, read_rows


@pytest.mark.parametrize(
    ("name", "database"),
    [("r.csv", False), ("r.sqlite", True), ("r.SQLite3", True), ("r.db", True), ("r", False)],
)
def test_the_suffix_chooses_the_store(tmp_path: Path, name: str, database: bool) -> None:
    path = tmp_path / name
    assert is_database(path) is database
    store = open_store(path)
    assert isinstance(store, DatabaseStore if database else CsvStore) and store.path == path
    with store:
        store.write(full_row(0))
    assert read_rows(path) == [full_row(0)]


def test_the_time_limit_is_part_of_the_key() -> None:
    stored = StoredRows([full_row(0, time_limit_s=5.0), full_row(1, time_limit_s=None)])
    inst, setting = full_row(0)["instance"], full_row(0)["setting"]
    assert row_key(full_row(0, time_limit_s=5.0)) == (inst, 0, setting, 5.0)
    assert stored.find((inst, 0, setting, 5.0))["time_limit_s"] == 5.0
    assert stored.find((inst, 0, setting, 6.0)) is None  # another limit: a new row
    assert stored.find((inst, 0, setting, None)) is None
    assert stored.find((inst, 1, setting, None))["seed"] == 1
    assert stored.find((inst, 1, setting, 5.0)) is None
    assert stored.find((inst, 0, "default", 5.0)) is None


def test_the_last_row_of_a_key_counts_and_keys_are_tried_in_order() -> None:
    first, last = full_row(0, error="lost"), full_row(0, error="")
    stored = StoredRows([first, last, full_row(0, instance="/abs/b.yaml", error="abs")])
    key = row_key(first)
    assert stored.find(key)["error"] == ""
    absolute = ("/abs/b.yaml", *key[1:])
    assert stored.find(("b.yaml", *key[1:]), absolute)["error"] == "abs"  # the absolute path
    assert stored.find(("b.yaml", *key[1:])) is None


def test_rows_of_an_older_fleetplan_stand_for_any_time_limit() -> None:
    old = full_row(0, time_limit_s=None, fleetplan_version=None, error="old")
    stored = StoredRows([old, full_row(0, time_limit_s=5.0, error="new")])
    inst, _, setting, _ = row_key(old)
    assert stored.find((inst, 0, setting, 5.0))["error"] == "new"  # its own row first
    assert stored.find((inst, 0, setting, 9.0))["error"] == "old"
    assert stored.find((inst, 0, setting, None))["error"] == "old"
    assert stored.find((inst, 1, setting, 9.0)) is None
