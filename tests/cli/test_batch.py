"""``fleetplan batch``, ``bench-suite`` and ``summary`` as commands: what they refuse before any
task runs (batches themselves are tested in tests/batch/test_batch.py)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from cli.cli_checks import one_error_line
from conftest import PAPER


def test_bench_suite_needs_a_directory(run_cli: Any, tmp_path: Path) -> None:
    res = run_cli("bench-suite", PAPER, "--out", tmp_path / "r.csv")
    assert res.code == 2
    assert "not a directory" in one_error_line(res.err)
    assert list(tmp_path.iterdir()) == []


def test_results_dir_must_not_be_a_file(run_cli: Any, tmp_path: Path) -> None:
    afile = tmp_path / "afile"
    afile.write_text("keep", encoding="utf-8")
    res = run_cli("batch", PAPER, "--out", tmp_path / "r.csv", "--results-dir", afile)
    assert res.code == 2
    assert "--results-dir" in one_error_line(res.err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_summary_of_a_missing_csv(run_cli: Any, tmp_path: Path) -> None:
    res = run_cli("summary", tmp_path / "none.csv")
    assert res.code == 2
    assert "none.csv" in one_error_line(res.err)


def test_workers_and_scheduler_exclude_each_other(run_cli: Any, tmp_path: Path) -> None:
    argv = ("batch", PAPER, "--out", tmp_path / "r.csv", "--workers", "2")
    res = run_cli(*argv, "--scheduler", "tcp://localhost:1")
    assert res.code == 2
    assert "not allowed with argument" in one_error_line(res.err)


def test_a_locked_output_is_refused_naming_its_holder(run_cli: Any, tmp_path: Path) -> None:
    from fleetplan.batch.lock import BatchLock

    out = tmp_path / "r.sqlite"
    with BatchLock(out):  # another batch writing this output: this process, for the test
        res = run_cli("batch", PAPER, "--out", out, "--workers", "1")
    assert res.code == 2
    line = one_error_line(res.err)
    assert f"pid {os.getpid()}" in line
    assert not out.exists()


def test_rows_record_instances_relative_to_the_folder_given(tmp_path: Path) -> None:
    from fleetplan.cli.batch import batch_root

    (tmp_path / "set" / "sub").mkdir(parents=True)
    a, b = tmp_path / "set" / "a.yaml", tmp_path / "set" / "sub" / "b.yaml"
    for p in (a, b):
        p.write_text("x", encoding="utf-8")
    assert batch_root([str(tmp_path / "set")]) == (tmp_path / "set").resolve()
    assert batch_root([str(a)]) == a.parent.resolve()
    assert batch_root([str(a), str(b)]) == a.parent.resolve()
    assert batch_root([str(b), str(tmp_path / "set")]) == (tmp_path / "set").resolve()
