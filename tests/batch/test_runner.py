"""Tests of fleetplan.batch.runner on real Dask clusters (loopback only): rows, resume, failures,
timeouts, the --scheduler path and the batch commands."""

from __future__ import annotations

import csv
import hashlib
import logging
import os
import shutil
import socket
import sqlite3
import sys
import time
from collections.abc import Iterator
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import pytest

import fleetplan
from fleetplan.batch import runner
from fleetplan.batch.columns import LEGACY_COLUMNS
from fleetplan.batch.csvfile import CsvStore
from fleetplan.batch.database import TABLE
from fleetplan.batch.inputs import BatchError, common_root
from fleetplan.batch.lock import BatchLock, lock_path
from fleetplan.batch.runner import default_timeout, run_batch
from fleetplan.batch.store import COLUMNS, read_rows
from fleetplan.batch.summary import summarise, summarise_rows
from fleetplan.batch.tasks import Task, make_tasks
from fleetplan.cli import main as cli_main
from fleetplan.model.result import Plan

distributed = pytest.importorskip("distributed")

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
CLCBS = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"


def main(argv: list[str]) -> int:
    """``fleetplan`` in-process, as an exit code."""
    try:
        return cli_main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """Two single-threaded worker processes on 127.0.0.1, shared by the --scheduler tests."""
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as lc:
        yield lc


def keys(rows: list[dict[str, Any]]) -> list[tuple[str, int, str, float | None]]:
    return [(r["instance"], r["seed"], r["setting"], r["time_limit_s"]) for r in rows]


def csv_lines(path: Path) -> list[list[str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.reader(fh))


# -- running on a LocalCluster started by run_batch -----------------------------------------------
def test_batch_on_its_own_local_cluster(suite: Path, tmp_path: Path) -> None:
    """Tiny scenarios x 2 seeds plus a CL-CBS instance with a short limit, on 2 workers."""
    out = tmp_path / "results.csv"
    results = tmp_path / "plans"
    clcbs = tmp_path / "clcbs" / CLCBS.name
    clcbs.parent.mkdir()
    clcbs.write_bytes(CLCBS.read_bytes())
    rows = run_batch(
        [suite, clcbs],
        out,
        seeds=(0, 1),
        workers=2,
        time_limit=3.0,
        results_dir=results,
        progress=False,
    )
    assert len(rows) == 4 * 2 and len(set(keys(rows))) == 8
    assert sorted(keys(rows)) == sorted(keys(read_rows(out)))  # every row reached the CSV
    assert csv_lines(out)[0] == list(COLUMNS)
    for row in rows:
        assert list(row) == list(COLUMNS)
        assert isinstance(row["feasible"], bool) and isinstance(row["verified"], bool)
        # What ran it, from the worker: limit (s), version, kernels, host, finish time (UTC).
        assert row["time_limit_s"] == 3.0 and row["fleetplan_version"] == fleetplan.__version__
        assert isinstance(row["kernels_compiled"], bool) and row["host"] == socket.gethostname()
        assert datetime.fromisoformat(row["finished_at"]).utcoffset() == timedelta(0)
        assert row["error"] == "", row
        assert row["makespan"] > 0 and row["plan_time_s"] > 0
        assert row["sum_of_finish_times"] >= row["makespan"]
        stem = Path(row["instance"]).stem
        plan = Plan.from_json(results / f"{stem}.seed{row['seed']}.{_digest('default')}.json")
        assert plan.makespan == pytest.approx(row["makespan"])
        if stem == CLCBS.stem:
            # Mechanics only: the instance may be infeasible within 3 s at this stage.
            assert row["agents"] == 5 and row["set"] == "clcbs"
            assert row["plan_time_s"] < 3 * 3.0 + 30
        else:
            # Straight parallel lanes: feasible, verified, and at the trapezoid's time.
            assert row["feasible"] and row["verified"], row
            assert row["makespan"] == pytest.approx(8.0, abs=1e-3)  # 7 m, v 1, a 1: 7 + 1 s
            lanes = 1 if stem == "one" else 2
            assert row["agents"] == lanes
            assert row["set"] == f"suite/lanes{lanes}"
            assert row["sum_of_finish_times"] == pytest.approx(8.0 * lanes, abs=1e-3)
            if lanes == 2:
                assert row["closest_approach"] == pytest.approx(4.0, abs=1e-6)
            else:
                assert row["closest_approach"] is None


def _digest(setting: str) -> str:
    return hashlib.sha1(setting.encode()).hexdigest()[:8]


# -- the --scheduler path: an existing cluster ----------------------------------------------------
def test_resume_skips_done_rows_and_reruns_missing_ones(
    suite: Path, tmp_path: Path, cluster: Any, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    address = cluster.scheduler_address
    assert address.startswith("tcp://127.0.0.1:")
    # A first, partial run: one instance only (as if the batch had been killed early).
    first = run_batch([suite / "lanes1"], out, seeds=(0, 1), scheduler=address, progress=False)
    assert len(first) == 2
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
    with caplog.at_level(logging.INFO, logger="fleetplan"):
        full = run_batch([suite], out, seeds=(0, 1), scheduler=address, progress=False)
    # Kept rows are said (at INFO: the key holds the time limit, so nothing is silently stale).
    kept = [r for r in caplog.records if "2 of 6 tasks already in" in r.getMessage()]
    assert kept and kept[0].levelno == logging.INFO
    assert len(full) == 6 and len(set(keys(full))) == 6
    on_disk = read_rows(out)
    assert len(on_disk) == 6 and set(keys(on_disk)) == set(keys(full))
    # The first run's rows were kept, not recomputed.
    by_key = dict(zip(keys(on_disk), on_disk))
    assert [by_key[k] for k in keys(first)] == first
    # Delete two rows and cut the last one in half, as a kill in mid-write would.
    lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
    kept = lines[:2] + lines[4:-1]
    out.write_text("".join(kept) + lines[-1][: len(lines[-1]) // 2], encoding="utf-8")
    again = run_batch([suite], out, seeds=(0, 1), scheduler=address, progress=False)
    final = read_rows(out)
    assert len(final) == 6 and set(keys(final)) == set(keys(full)) == set(keys(again))
    assert sorted(keys(final)) == sorted(set(keys(final)))  # no row twice
    # Nothing left to do: no rows are added, and no cluster is needed at all.
    assert run_batch([suite], out, seeds=(0, 1), scheduler="tcp://127.0.0.1:1", progress=False)
    assert len(read_rows(out)) == 6


def test_failing_tasks_give_failed_rows_and_the_batch_goes_on(
    suite: Path, tmp_path: Path, cluster: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    (suite / "lanes2" / "broken.yaml").write_text("name: broken\nvehicles: []\n")
    (suite / "lanes2" / "garbage.json").write_text("{not json")
    out = tmp_path / "r.csv"
    code = main(
        [
            "batch",
            str(suite),
            "--out",
            str(out),
            "--seeds",
            "0",
            "--scheduler",
            cluster.scheduler_address,
            "--set",
            "planner.particles=6",
        ]
    )
    assert code == 1  # some tasks failed
    printed = capsys.readouterr().out
    assert "2 task(s) failed" in printed and "lanes2" in printed
    rows = {Path(r["instance"]).name: r for r in read_rows(out)}
    assert set(rows) == {"one.yaml", "two.yaml", "twin.yaml", "broken.yaml", "garbage.json"}
    assert rows["broken.yaml"]["error"].startswith("invalid scenario: ")
    assert "limits: required" in rows["broken.yaml"]["error"]
    assert rows["garbage.json"]["error"].startswith("invalid scenario: ")
    for name in ("broken.yaml", "garbage.json"):
        assert rows[name]["feasible"] is False and rows[name]["verified"] is False
        assert rows[name]["makespan"] is None and rows[name]["agents"] is None
    for name in ("one.yaml", "two.yaml", "twin.yaml"):
        assert rows[name]["error"] == "" and rows[name]["feasible"] and rows[name]["verified"]
        assert rows[name]["setting"] == "planner.particles=6"


def test_runaway_task_is_recorded_as_timeout(
    suite: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A task running past its timeout is abandoned; the others still finish."""
    original = runner.run_task

    def sometimes_hangs(task: Task) -> dict[str, Any]:
        if Path(task.instance).stem == "twin":
            time.sleep(3.0)
        return original(task)

    # Threads in this process, so the patched task function is the one the workers run.
    monkeypatch.setattr(runner, "run_task", sometimes_hangs)
    # The first plan in a process loads numba's compiled kernels (about a second): do that
    # before the clock starts, so only the runaway task can pass the 1 s timeout.
    assert original(make_tasks([suite / "lanes1"])[0])["error"] == ""
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp://",  # threads would otherwise talk over inproc://, not an address
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as lc:
        started = time.monotonic()
        rows = run_batch(
            [suite],
            tmp_path / "r.csv",
            scheduler=lc.scheduler_address,
            task_timeout=1.0,
            progress=False,
        )
        elapsed = time.monotonic() - started
    by_name = {Path(r["instance"]).stem: r for r in rows}
    assert by_name["twin"]["error"] == "timeout" and by_name["twin"]["feasible"] is False
    assert by_name["one"]["error"] == "" and by_name["two"]["error"] == ""
    assert elapsed < 3.0  # did not wait for the runaway task
    assert {r["error"] for r in read_rows(tmp_path / "r.csv")} == {"", "timeout"}


def test_default_timeout_from_the_time_limit(suite: Path) -> None:
    task = make_tasks([suite / "lanes1"], time_limit=10)[0]
    assert default_timeout(task) == 3 * 10 + 30
    task = make_tasks([suite / "lanes1"], settings=["planner.time_limit=2"])[0]
    assert default_timeout(task) == 3 * 2 + 30
    assert default_timeout(make_tasks([suite / "lanes1"])[0]) is None


def test_bench_suite_cli_and_bad_input(
    suite: Path, tmp_path: Path, cluster: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bench.csv"
    args = ["bench-suite", str(suite), "--out", str(out), "--time-limit", "5"]
    assert main([*args, "--scheduler", cluster.scheduler_address]) == 0
    printed = capsys.readouterr().out
    assert "lanes1" in printed and "100% (2)" in printed  # lanes2 holds two instances
    rows = read_rows(out)
    assert len(rows) == 3 and {r["seed"] for r in rows} == {0}
    # Bad input: exit 2 before anything runs.
    assert main(["batch", str(suite), "--out", str(out), "--set", "planner.nope=1"]) == 2
    assert "unknown setting" in capsys.readouterr().err
    assert main(["batch", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert main(["batch", str(suite), "--out", str(tmp_path)]) == 2
    assert main(["bench-suite", str(suite / "lanes1" / "one.yaml"), "--out", str(out)]) == 2
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    assert main(["batch", str(suite), "--out", str(tmp_path / "other.csv")]) == 2
    assert "not a fleetplan batch CSV" in capsys.readouterr().err
    assert len(read_rows(out)) == 3


def test_missing_dask_is_a_clear_input_error(
    suite: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(BatchError, match=r"fleetplan\[dask\]"):
        run_batch([suite], tmp_path / "r.csv", progress=False)
    assert main(["batch", str(suite), "--out", str(tmp_path / "r.csv"), "-q"]) == 2
    assert "fleetplan[dask]" in capsys.readouterr().err


def test_cluster_options_are_checked_before_anything_runs(suite: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    for kwargs, message in (
        ({"workers": 2, "scheduler": "tcp://127.0.0.1:1"}, "exclude each other"),
        ({"workers": 0}, "--workers: must be a whole number >= 1"),
        ({"task_timeout": 0}, "task_timeout: must be > 0 s"),
    ):
        with pytest.raises(BatchError, match=message):
            run_batch([suite], out, progress=False, **kwargs)
    assert not out.exists()
    with pytest.raises(BatchError, match="is a folder, expected a CSV or SQLite file"):
        run_batch([suite], tmp_path, progress=False)


# -- results that travel: relative paths, the time-limit key, old files, the lock, SQLite -------
NOWHERE = "tcp://127.0.0.1:1"  # a scheduler that is not there: a run that needs none is done


def succeeded(rows: list[dict[str, Any]]) -> bool:
    """Every row planned, and the independent verifier agreed (run_task verifies each plan)."""
    return all(r["error"] == "" and r["feasible"] and r["verified"] for r in rows)


def test_paths_relative_to_the_root_travel_with_the_results(
    suite: Path, tmp_path: Path, cluster: Any
) -> None:
    out = tmp_path / "results.csv"
    address = cluster.scheduler_address
    rows = run_batch([suite], out, root=suite, time_limit=5, scheduler=address, progress=False)
    instances = ["lanes1/one.yaml", "lanes2/twin.yaml", "lanes2/two.yaml"]
    assert [r["instance"] for r in rows] == instances and succeeded(rows)
    assert str(tmp_path) not in out.read_text(encoding="utf-8")  # no absolute path at all
    # Move the instances and the results somewhere else, together.
    moved = tmp_path / "elsewhere" / "copy"
    moved.mkdir(parents=True)
    shutil.move(suite, moved / "suite")
    shutil.move(out, moved / "results.csv")
    out, suite = moved / "results.csv", moved / "suite"
    text = out.read_text(encoding="utf-8")
    again = run_batch([suite], out, root=suite, time_limit=5, scheduler=NOWHERE, progress=False)
    assert again == rows and out.read_text(encoding="utf-8") == text  # all found, none re-run
    # Drop one row: only that task runs again, from the instance's new place.
    lines = text.splitlines(keepends=True)
    out.write_text("".join(x for x in lines if not x.startswith("lanes2/twin.yaml,")))
    third = run_batch([suite], out, root=suite, time_limit=5, scheduler=address, progress=False)
    assert [r["instance"] for r in third] == instances and succeeded(third)
    assert [third[0], third[2]] == [rows[0], rows[2]] and third[1] != rows[1]
    assert len(read_rows(out)) == 3


def test_another_time_limit_makes_new_rows(
    suite: Path, tmp_path: Path, cluster: Any, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    kwargs: dict[str, Any] = {"root": suite, "scheduler": cluster.scheduler_address}
    five = run_batch([suite / "lanes1"], out, time_limit=5, progress=False, **kwargs)
    six = run_batch([suite / "lanes1"], out, time_limit=6, progress=False, **kwargs)
    scenario = run_batch([suite / "lanes1"], out, progress=False, **kwargs)  # the scenario's own
    assert [r["time_limit_s"] for r in five + six + scenario] == [5.0, 6.0, None]
    assert succeeded(five + six + scenario)
    assert len(read_rows(out)) == 3 and len(set(keys(read_rows(out)))) == 3
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
    # The same limit again: the stored row, nothing run.
    again = run_batch([suite / "lanes1"], out, time_limit=6.0, root=suite, scheduler=NOWHERE)
    assert again == six and len(read_rows(out)) == 3


def test_an_older_csv_still_resumes(
    suite: Path, tmp_path: Path, cluster: Any, caplog: pytest.LogCaptureFixture
) -> None:
    """A CSV of an older fleetplan: absolute paths, no time limit, no provenance columns."""
    address = cluster.scheduler_address
    new = run_batch([suite / "lanes1"], tmp_path / "new.csv", scheduler=address, progress=False)
    old = tmp_path / "old.csv"
    with old.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(LEGACY_COLUMNS)
        writer.writerows(
            line[: len(LEGACY_COLUMNS)] for line in csv_lines(tmp_path / "new.csv")[1:]
        )
    (kept,) = read_rows(old)
    assert kept["instance"] == new[0]["instance"] and kept["time_limit_s"] is None
    assert kept["fleetplan_version"] is None and kept["host"] is None  # unknown
    rows = run_batch([suite], old, root=suite, time_limit=5, scheduler=address, progress=False)
    # The old row stands for its task (by absolute path, whatever the limit), with a warning.
    assert rows[0] == kept and succeeded(rows)
    assert "1 rows of" in caplog.text and "recorded no time limit" in caplog.text
    assert [r["instance"] for r in rows[1:]] == ["lanes2/twin.yaml", "lanes2/two.yaml"]
    assert [r["time_limit_s"] for r in rows[1:]] == [5.0, 5.0]
    assert csv_lines(old)[0] == list(COLUMNS)  # brought up to date, its old row kept
    assert sorted(read_rows(old), key=lambda r: r["instance"]) == rows  # in the order finished


def test_a_second_batch_on_the_same_output_is_refused_at_once(suite: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    with BatchLock(out) as first:
        since = first.holder.since
        started = time.monotonic()
        with pytest.raises(BatchError) as info:
            run_batch([suite], out, scheduler=NOWHERE, progress=False)
        assert time.monotonic() - started < 2.0
    message = str(info.value)
    assert f"{out}: another batch is writing to it: pid {os.getpid()}" in message
    assert f"on {socket.gethostname()} since {since}" in message
    assert not out.exists()  # the refused batch touched nothing


def test_the_lock_is_removed_after_a_failure(
    suite: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "r.sqlite"

    class Interrupted:
        """A cluster connection that fails as Ctrl-C would, while the lock is held."""

        def __init__(self, *args: Any) -> None:
            pass

        def __enter__(self) -> Any:
            assert lock_path(out).exists()
            raise KeyboardInterrupt

        def __exit__(self, *exc: object) -> None:
            pass

    monkeypatch.setattr(runner, "Connection", Interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_batch([suite], out, scheduler=NOWHERE, progress=False)
    assert not lock_path(out).exists() and read_rows(out) == []
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(BatchError, match=r"fleetplan\[dask\]"):
        run_batch([suite], out, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.sqlite", "suite"]  # no lock left


def test_sqlite_output_round_trip_resume_and_summary(
    suite: Path, tmp_path: Path, cluster: Any
) -> None:
    out = tmp_path / "r.sqlite"
    address = cluster.scheduler_address
    kwargs: dict[str, Any] = {"seeds": (0, 1), "root": suite, "time_limit": 5, "progress": False}
    rows = run_batch([suite], out, scheduler=address, **kwargs)
    assert len(rows) == 6 and succeeded(rows)
    assert sorted(read_rows(out), key=lambda r: keys([r])) == sorted(rows, key=lambda r: keys([r]))
    # The same rows through a CSV come back equal, bit for bit.
    with CsvStore(tmp_path / "r.csv") as csv_store:
        for row in read_rows(out):
            csv_store.write(row)
    assert read_rows(tmp_path / "r.csv") == read_rows(out)
    assert summarise(out) == summarise(tmp_path / "r.csv") == summarise_rows(rows)
    assert summarise(out)[0]["set"] == "lanes1" and summarise(out)[0]["succeeded"] == 2
    # Resume: nothing to do; then one row deleted runs again, and only that one.
    assert run_batch([suite], out, scheduler=NOWHERE, **kwargs) == rows
    with sqlite3.connect(out) as db:
        db.execute(f"DELETE FROM {TABLE} WHERE instance = 'lanes2/two.yaml' AND seed = 1")
    again = run_batch([suite], out, scheduler=address, **kwargs)
    assert keys(again) == keys(rows) and succeeded(again)
    assert again[:5] == rows[:5] and again[5]["finished_at"] > rows[5]["finished_at"]
    assert len(read_rows(out)) == 6 and not lock_path(out).exists()


def test_cli_batch_into_sqlite_and_its_summary(
    suite: Path, tmp_path: Path, cluster: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.db"
    args = ["batch", str(suite), "--out", str(out), "--scheduler", cluster.scheduler_address]
    assert main([*args, "--time-limit", "5"]) == 0
    rows = read_rows(out)
    assert len(rows) == 3 and succeeded(rows) and {r["time_limit_s"] for r in rows} == {5.0}
    capsys.readouterr()
    assert main(["summary", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "lanes1" in printed and "100% (2)" in printed


def test_cli_batch_records_paths_relative_to_the_folder_given(
    suite: Path, tmp_path: Path, cluster: Any
) -> None:
    out = tmp_path / "results.csv"
    args = ["--out", str(out), "--scheduler", cluster.scheduler_address, "--time-limit", "5"]
    assert main(["batch", str(suite), *args, "-q"]) == 0
    instances = {"lanes1/one.yaml", "lanes2/twin.yaml", "lanes2/two.yaml"}
    assert {r["instance"] for r in read_rows(out)} == instances
    assert common_root([suite]) == suite.resolve()
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.move(suite, moved / "suite")
    shutil.move(out, moved / "results.csv")
    text = (moved / "results.csv").read_text(encoding="utf-8")
    args = ["--out", str(moved / "results.csv"), "--scheduler", NOWHERE, "--time-limit", "5"]
    assert main(["batch", str(moved / "suite"), *args, "-q"]) == 0  # all kept: no cluster needed
    assert main(["bench-suite", str(moved / "suite"), *args, "-q"]) == 0
    assert (moved / "results.csv").read_text(encoding="utf-8") == text
