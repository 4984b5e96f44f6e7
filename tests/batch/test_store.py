"""Tests of fleetplan.batch.store: rows survive the CSV with their types, a cut-off last row is
dropped on resume, and a foreign CSV is refused."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import pytest

from fleetplan.batch.inputs import BatchError
from fleetplan.batch.store import COLUMNS, CsvAppender, prepare_csv, read_rows, row_key


def full_row(seed: int, **extra: Any) -> dict[str, Any]:
    return {
        "instance": "/x/set/a, with comma.yaml",
        "set": "set",
        "seed": seed,
        "setting": "planner.c0=0.5,planner.particles=9",
        "agents": 3,
        "feasible": True,
        "verified": False,
        "makespan": 0.1 + 0.2,  # 0.30000000000000004: repr keeps every bit
        "sum_of_finish_times": 1e-300,
        "plan_time_s": 12.5,
        "closest_approach": None,
        "error": 'said "no"\nthen stopped',
        **extra,
    }


def test_rows_round_trip_bit_for_bit(tmp_path: Path) -> None:
    path = tmp_path / "deep" / "r.csv"
    assert prepare_csv(path) == set()
    rows = [full_row(0), full_row(1, agents=None, makespan=None, feasible=False)]
    with CsvAppender(path) as sink:
        for row in rows:
            sink.write(row)
    back = read_rows(path)
    assert back == rows
    assert back[0]["makespan"] == 0.1 + 0.2 and type(back[0]["seed"]) is int
    with path.open(newline="", encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == list(COLUMNS)
    assert prepare_csv(path) == {row_key(r) for r in rows}


def test_every_row_is_on_disk_as_soon_as_it_is_written(tmp_path: Path) -> None:
    path = tmp_path / "r.csv"
    prepare_csv(path)
    with CsvAppender(path) as sink:
        sink.write(full_row(0))
        assert len(read_rows(path)) == 1  # flushed, while the file is still open
        sink.write(full_row(1))
        assert [r["seed"] for r in read_rows(path)] == [0, 1]


def test_a_row_cut_off_by_a_kill_is_dropped(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "r.csv"
    prepare_csv(path)
    with CsvAppender(path) as sink:
        sink.write(full_row(0, error=""))
        sink.write(full_row(1, error=""))
    text = path.read_text(encoding="utf-8")
    path.write_text(text[: len(text) - 10], encoding="utf-8")  # half of the last line
    assert prepare_csv(path) == {row_key(full_row(0))}
    assert "removed an incomplete last row" in caplog.text
    assert path.read_text(encoding="utf-8").endswith("\n") and len(read_rows(path)) == 1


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
        prepare_csv(path)
    assert str(info.value).startswith(f"{path}: {message}")


@pytest.mark.parametrize(
    "change",
    [{"seed": "x"}, {"seed": ""}, {"feasible": "yes"}, {"makespan": "fast"}, {"agents": "2.5"}],
)
def test_malformed_rows_name_their_line(tmp_path: Path, change: dict[str, str]) -> None:
    path = tmp_path / "r.csv"
    prepare_csv(path)
    with CsvAppender(path) as sink:
        sink.write(full_row(0, error=""))
    with path.open("a", newline="", encoding="utf-8") as fh:
        row = {c: "" for c in COLUMNS} | {"seed": "1", "feasible": "true", "verified": "true"}
        csv.writer(fh, lineterminator="\n").writerow([(row | change)[c] for c in COLUMNS])
    with pytest.raises(BatchError, match=r": line 3: malformed row$"):
        read_rows(path)  # the header, a good row, the bad one


def test_missing_and_non_utf8_files(tmp_path: Path) -> None:
    with pytest.raises(BatchError, match="no such file"):
        read_rows(tmp_path / "none.csv")
    path = tmp_path / "latin.csv"
    path.write_bytes(",".join(COLUMNS).encode() + b"\n\xe9\n")
    with pytest.raises(BatchError, match="not UTF-8 text"):
        read_rows(path)
    assert math.isfinite(full_row(0)["plan_time_s"])
