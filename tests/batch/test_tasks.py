"""Tests of fleetplan.batch.tasks: the task list, and one task run in this process (no Dask)."""

from __future__ import annotations

import hashlib
import socket
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest

import fleetplan
from fleetplan.batch.inputs import BatchError
from fleetplan.batch.store import COLUMNS
from fleetplan.batch.tasks import (
    Task,
    empty_row,
    failed_row,
    make_tasks,
    one_line,
    run_task,
    set_names,
)
from fleetplan.kernels import compiled
from fleetplan.model.result import load_result
from fleetplan.model.scenario import Scenario


def test_tasks_sets_and_paths(suite: Path, tmp_path: Path) -> None:
    (suite / "lanes1" / "notes.txt").write_text("not a scenario")
    (suite / ".hidden").mkdir()
    (suite / ".hidden" / "x.yaml").write_text("name: hidden")
    results = suite / "results"  # a results folder inside the suite is not an input
    results.mkdir()
    (results / "one.seed0.json").write_text("{}")
    tasks = make_tasks(
        [suite, suite / "lanes1" / "one.yaml"],
        seeds=(0, 1),
        settings=({}, "planner.particles=9", {"planner.particles": 9}),
        results_dir=results,
    )
    instances = sorted({Path(t.instance).name for t in tasks})
    assert instances == ["one.yaml", "twin.yaml", "two.yaml"]
    assert len(tasks) == 3 * 2 * 2  # the same setting given twice runs once
    assert {t.set for t in tasks} == {"lanes1", "lanes2"}
    assert {t.setting for t in tasks} == {"default", "planner.particles=9"}
    assert all(Path(t.instance).is_absolute() for t in tasks)
    names = {t.result_path.name for t in tasks if t.result_path is not None}
    assert len(names) == len(tasks) and all(
        n.startswith(("one.seed", "two.seed", "twin.seed")) for n in names
    )
    single = make_tasks([suite / "lanes2"])
    assert {t.set for t in single} == {"lanes2"}  # one folder: its own name
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match="no scenario files"):
        make_tasks([tmp_path / "empty"])
    with pytest.raises(BatchError, match="--time-limit"):
        make_tasks([suite], time_limit=0)
    with pytest.raises(BatchError, match="--seeds"):
        make_tasks([suite], seeds=())


def test_task_order_keys_and_time_limits(suite: Path) -> None:
    tasks = make_tasks([suite / "lanes2"], seeds=(1, 0), settings=["planner.time_limit=2"])
    # Instance-major (names sorted: twin before two), then setting, then seed as given.
    assert [(Path(t.instance).stem, t.seed) for t in tasks] == [
        ("twin", 1),
        ("twin", 0),
        ("two", 1),
        ("two", 0),
    ]
    assert tasks[0].key == (tasks[0].instance, 1, "planner.time_limit=2", None)
    assert tasks[0].overrides == (("time_limit", 2),) and tasks[0].known_time_limit == 2.0
    limited = make_tasks([suite / "lanes2"], time_limit=5)[0]
    assert limited.known_time_limit == 5.0 and limited.time_limit == 5.0
    assert limited.key == (limited.instance, 0, "default", 5.0)  # the batch's limit is in the key
    assert make_tasks([suite / "lanes2"])[0].known_time_limit is None


def test_instances_are_recorded_relative_to_the_root(suite: Path, tmp_path: Path) -> None:
    tasks = make_tasks([suite], root=suite, time_limit=4)
    assert [t.recorded_instance for t in tasks] == [
        "lanes1/one.yaml",
        "lanes2/twin.yaml",
        "lanes2/two.yaml",
    ]
    assert all(Path(t.instance).is_absolute() for t in tasks)  # the worker still finds it
    assert tasks[0].key == ("lanes1/one.yaml", 0, "default", 4.0)
    # A row of a run without a root (absolute path) is found as well.
    assert tasks[0].keys == (tasks[0].key, (tasks[0].instance, 0, "default", 4.0))
    assert empty_row(tasks[0])["instance"] == "lanes1/one.yaml"
    absolute = make_tasks([suite / "lanes1"])[0]
    assert absolute.recorded_instance == absolute.instance and absolute.keys == (absolute.key,)
    everywhere = make_tasks([suite / "lanes1"], root="/")[0]  # nothing shared but "/"
    assert everywhere.recorded_instance == everywhere.instance
    with pytest.raises(BatchError, match="is not inside it"):
        make_tasks([suite], root=suite / "lanes1")
    with pytest.raises(BatchError, match="not a folder"):
        make_tasks([suite], root=suite / "lanes1" / "one.yaml")


def test_set_names_relative_to_the_common_root(tmp_path: Path) -> None:
    paths = [tmp_path / "m" / "a5" / "x.yaml", tmp_path / "m" / "a10" / "e" / "y.yaml"]
    assert set_names(paths) == {paths[0]: "a5", paths[1]: "a10/e"}


def test_result_path_hashes_the_setting(tmp_path: Path) -> None:
    task = Task("/x/one.yaml", "s", 3, "planner.particles=9", results_dir=str(tmp_path))
    digest = hashlib.sha1(b"planner.particles=9").hexdigest()[:8]
    assert task.result_path == tmp_path / f"one.seed3.{digest}.json"
    assert Task("/x/one.yaml", "s", 3, "default").result_path is None


def finished_utc(row: dict[str, Any]) -> datetime:
    """The row's finish time, checked to be ISO 8601 in UTC."""
    when = datetime.fromisoformat(row["finished_at"])
    assert when.utcoffset() == timedelta(0), row["finished_at"]
    return when


def test_run_task_plans_verifies_and_writes(suite: Path, tmp_path: Path) -> None:
    task = make_tasks(
        [suite / "lanes2" / "two.yaml"], results_dir=tmp_path / "plans", time_limit=20
    )[0]
    before = datetime.now(UTC)
    row = run_task(task)
    assert list(row) == list(COLUMNS)
    # What ran it, with its types: the limit in s, the version, the kernels, host and time.
    assert row["time_limit_s"] == 20.0 and type(row["time_limit_s"]) is float
    assert row["fleetplan_version"] == fleetplan.__version__
    assert row["kernels_compiled"] is (compiled() is not None)
    assert row["host"] == socket.gethostname()
    assert before <= finished_utc(row) <= datetime.now(UTC)
    assert row["error"] == "" and row["feasible"] and row["verified"], row
    assert row["agents"] == 2 and row["plan_time_s"] > 0
    # Both lanes are the 8 s trapezoid (see conftest), 4 m apart all the way.
    assert row["makespan"] == pytest.approx(8.0, abs=1e-3)
    assert row["sum_of_finish_times"] == pytest.approx(16.0, abs=2e-3)
    assert row["closest_approach"] == pytest.approx(4.0, abs=1e-6)
    plan = load_result(task.result_path)
    assert plan.makespan == row["makespan"]
    # The independent judge agrees on the plan read back from disk.
    assert fleetplan.verify(Scenario.from_file(task.instance), plan).ok


def test_failing_tasks_are_rows_not_exceptions(suite: Path, tmp_path: Path) -> None:
    broken = suite / "lanes1" / "broken.yaml"
    broken.write_text("name: broken\nvehicles: []\n")
    row = run_task(make_tasks([broken])[0])
    assert row["error"].startswith("invalid scenario: ") and "limits: required" in row["error"]
    assert row["feasible"] is False and row["agents"] is None and row["makespan"] is None
    # A setting the scenario refuses is an invalid scenario too (checked when it is applied).
    odd = Task(str(suite / "lanes1" / "one.yaml"), "s", 0, "x", overrides=(("particles", 1),))
    odd_row = run_task(odd)
    assert odd_row["error"] == "invalid scenario: planner.particles: must be >= 2"
    assert odd_row["host"] == socket.gethostname() and odd_row["time_limit_s"] is None
    assert isinstance(odd_row["kernels_compiled"], bool) and finished_utc(odd_row)
    # An unwritable result folder loses the file, not the row.
    blocker = tmp_path / "file"
    blocker.write_text("")
    task = make_tasks([suite / "lanes1" / "one.yaml"], results_dir=blocker)[0]
    row = run_task(task)
    assert row["feasible"] and row["verified"] and row["error"].startswith("cannot write ")


def test_failed_rows_are_one_short_line() -> None:
    task = Task("/x/a.yaml", "s", 0, "default")
    row = failed_row(task, "lost\n" + "x" * 1000)
    assert row["error"] == one_line("lost\n" + "x" * 1000)
    assert "\n" not in row["error"] and len(row["error"]) == 500 and row["error"].endswith("...")
    assert row["instance"] == "/x/a.yaml" and row["feasible"] is False
    # Lost or timed out: the worker is unknown; the version is the driver's.
    assert row["host"] is None and row["kernels_compiled"] is None
    assert row["fleetplan_version"] == fleetplan.__version__ and finished_utc(row)
