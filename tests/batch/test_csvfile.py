"""Tests of fleetplan.batch.csvfile: rows survive the CSV with their types, a cut-off last row is
dropped on resume, a foreign CSV is refused, and a file of an older fleetplan still reads and is
brought up to date when resumed."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import pytest
from batch.batch_rows import full_row

from fleetplan.batch.columns import COLUMNS, LEGACY_COLUMNS
from fleetplan.batch.csvfile import CsvStore, read_csv
from fleetplan.batch.inputs import BatchError


def prepare(path: Path) -> list[dict[str, Any]]:
    """Open ``path`` as a batch would (create or check it); the rows it held."""
    with CsvStore(path) as store:
        return store.rows


def write(path: Path, rows: list[dict[str, Any]]) -> None:
    with CsvStore(path) as store:
        for row in rows:
            store.write(row)


def test_rows_round_trip_bit_for_bit(tmp_path: Path) -> None:
    path = tmp_path / "deep" / "r.csv"
    assert prepare(path) == []
    rows = [
        full_row(0),
        full_row(1, agents=None, makespan=None, feasible=False, time_limit_s=None),
        full_row(2, kernels_compiled=None, host=None, finished_at=None, kernels=False),
    ]
    write(path, rows)
    back = read_csv(path)
    assert back == [{c: r[c] for c in COLUMNS} for r in rows]  # unknown keys are not columns
    assert back[0]["makespan"] == 0.1 + 0.2 and type(back[0]["seed"]) is int
    with path.open(newline="", encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == list(COLUMNS)
    assert prepare(path) == back


def test_every_row_is_on_disk_as_soon_as_it_is_written(tmp_path: Path) -> None:
    path = tmp_path / "r.csv"
    with CsvStore(path) as store:
        store.write(full_row(0))
        assert len(read_csv(path)) == 1  # flushed, while the file is still open
        store.write(full_row(1))
        assert [r["seed"] for r in read_csv(path)] == [0, 1]


def test_a_row_cut_off_by_a_kill_is_dropped(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "r.csv"
    write(path, [full_row(0, error=""), full_row(1, error="")])
    text = path.read_text(encoding="utf-8")
    path.write_text(text[: len(text) - 10], encoding="utf-8")  # half of the last line
    assert prepare(path) == [full_row(0, error="")]
    assert "removed an incomplete last row" in caplog.text
    assert path.read_text(encoding="utf-8").endswith("\n") and len(read_csv(path)) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a,b\n1,2\n", "not a fleetplan batch CSV (expected columns instance, set"),
        ("instance,set", "not a fleetplan batch CSV (no complete header line)"),
    ],
)
def test_foreign_files_are_refused(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "other.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(BatchError) as info:
        prepare(path)
    assert str(info.value).startswith(f"{path}: {message}")


@pytest.mark.parametrize(
    "change",
    [
        {"seed": "x"},
        {"seed": ""},
        {"feasible": "yes"},
        {"makespan": "fast"},
        {"agents": "2.5"},
        {"time_limit_s": "long"},
        {"kernels_compiled": "maybe"},
        {"extra": "a cell more than the header names"},
    ],
)
def test_malformed_rows_name_their_line(tmp_path: Path, change: dict[str, str]) -> None:
    path = tmp_path / "r.csv"
    write(path, [full_row(0, error="")])
    with path.open("a", newline="", encoding="utf-8") as fh:
        row = {c: "" for c in COLUMNS} | {"seed": "1", "feasible": "true", "verified": "true"}
        csv.writer(fh, lineterminator="\n").writerow(list((row | change).values()))
    with pytest.raises(BatchError, match=r": line 3: malformed row$"):
        read_csv(path)  # the header, a good row, the bad one


def test_missing_and_non_utf8_files(tmp_path: Path) -> None:
    with pytest.raises(BatchError, match="no such file"):
        read_csv(tmp_path / "none.csv")
    path = tmp_path / "latin.csv"
    path.write_bytes(",".join(COLUMNS).encode() + b"\n\xe9\n")
    with pytest.raises(BatchError, match="not UTF-8 text"):
        read_csv(path)
    assert math.isfinite(full_row(0)["plan_time_s"])


def legacy_file(path: Path, rows: list[dict[str, Any]]) -> str:
    """A CSV as fleetplan wrote it before time limits and provenance were recorded."""
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(LEGACY_COLUMNS)
        for row in rows:
            writer.writerow([old_cell(row[c]) for c in LEGACY_COLUMNS])
    return path.read_text(encoding="utf-8")


def old_cell(value: Any) -> Any:
    if isinstance(value, bool):
        return "true" if value else "false"
    return "" if value is None else value


def test_an_older_file_reads_with_the_new_columns_unknown(tmp_path: Path) -> None:
    path = tmp_path / "old.csv"
    old = full_row(0, instance="/abs/set/a.yaml", verified=True, closest_approach=1.5, error="")
    text = legacy_file(path, [old])
    (back,) = read_csv(path)
    assert list(back) == list(COLUMNS)
    assert {c: back[c] for c in LEGACY_COLUMNS} == {c: old[c] for c in LEGACY_COLUMNS}
    assert all(back[c] is None for c in COLUMNS[len(LEGACY_COLUMNS) :])
    assert path.read_text(encoding="utf-8") == text  # reading never changes the file


def test_resuming_an_older_file_rewrites_its_header_and_keeps_its_rows(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "old.csv"
    legacy_file(path, [full_row(0, error=""), full_row(1, error="lost")])
    before = read_csv(path)
    with CsvStore(path) as store:
        assert store.rows == before
        store.write(full_row(2))
    assert "written by an older fleetplan; rewrote it with the columns time_limit_s" in caplog.text
    with path.open(newline="", encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == list(COLUMNS)
    assert read_csv(path) == [*before, full_row(2)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv"]  # no temporary left
