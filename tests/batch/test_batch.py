"""Tests of fleetplan.batch.runner on real Dask clusters (loopback only): rows, resume, failures,
timeouts, the --scheduler path, summaries and the CLI."""

from __future__ import annotations

import csv
import logging
import math
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from fleetplan.batch import runner as batch
from fleetplan.batch.runner import (
    COLUMNS,
    BatchError,
    make_tasks,
    parse_seeds,
    parse_setting,
    read_rows,
    run_batch,
    setting_string,
    summarise,
    summarise_rows,
)
from fleetplan.cli import app as cli
from fleetplan.model.result import Plan

distributed = pytest.importorskip("distributed")

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
CLCBS = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"


def main(argv: list[str]) -> int:
    """``fleetplan`` in-process, as an exit code; see tests/test_clcbs.py for the details."""
    cli._EXTRA_COMMANDS.clear()
    try:
        return cli.main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


def straight(name: str, lanes: int) -> dict[str, Any]:
    """``lanes`` vehicles on parallel straight lines 4 m apart: plans in well under a second."""
    return {
        "name": name,
        "workspace": [0, 0, 10, 10],
        "limits": {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0},
        "vehicles": [
            {"id": f"v{k}", "start": [1, 2 + 4 * k, 0], "goal": [8, 2 + 4 * k, 0], "radius": 0.3}
            for k in range(lanes)
        ],
        "planner": {"particles": 8, "iterations": 5},
    }


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    """suite/lanes1/one.yaml, suite/lanes2/{two,twin}.yaml."""
    root = tmp_path / "suite"
    for folder, name, lanes in (("lanes1", "one", 1), ("lanes2", "two", 2), ("lanes2", "twin", 2)):
        (root / folder).mkdir(parents=True, exist_ok=True)
        (root / folder / f"{name}.yaml").write_text(yaml.safe_dump(straight(name, lanes)))
    return root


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


def keys(rows: list[dict[str, Any]]) -> list[tuple[str, int, str]]:
    return [(r["instance"], r["seed"], r["setting"]) for r in rows]


def csv_lines(path: Path) -> list[list[str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.reader(fh))


# -- inputs ---------------------------------------------------------------------------------------
def test_parse_seeds_and_settings() -> None:
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("3, 0-1,3") == (3, 0, 1)
    for bad in ("", "a", "4-2", "-1", "1.5"):
        with pytest.raises(BatchError, match="--seeds"):
            parse_seeds(bad)
    setting = parse_setting("planner.particles=60,planner.method=joint,planner.time_limit=null")
    assert setting == {
        "planner.particles": 60,
        "planner.method": "joint",
        "planner.time_limit": None,
    }
    assert setting_string(setting) == (
        "planner.method=joint,planner.particles=60,planner.time_limit=null"
    )
    assert parse_setting("default") == {} and setting_string({}) == "default"
    assert parse_setting("planner.c0=0.5") == {"planner.c0": 0.5}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("planner.bogus=1", "--set planner.bogus: unknown setting; known: planner.c0"),
        ("particles=60", "--set particles: unknown setting"),
        ("limits.v_max=2", "--set limits.v_max: unknown setting"),
        ("planner.seed=3", "--set planner.seed: the seed comes from --seeds"),
        ("planner.particles=1", "--set planner.particles: must be >= 2"),
        ("planner.particles=many", "--set planner.particles: must be an integer"),
        ("planner.method=fast", "--set planner.method: must be one of: auto, joint, prioritized"),
        ("planner.particles", "expected KEY=VALUE"),
        ("planner.c0=1,planner.c0=2", "planner.c0 given twice"),
    ],
)
def test_bad_settings_are_refused_up_front(text: str, message: str) -> None:
    with pytest.raises(BatchError) as info:
        parse_setting(text)
    assert message in str(info.value)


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
    with pytest.raises(BatchError, match="no such file or folder"):
        make_tasks([tmp_path / "missing"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match="no scenario files"):
        make_tasks([tmp_path / "empty"])
    assert len(make_tasks([suite / ".hidden"])) == 1  # hidden only below the folders given
    with pytest.raises(BatchError, match="--time-limit"):
        make_tasks([suite], time_limit=0)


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
    import hashlib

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
    with caplog.at_level(logging.WARNING, logger="fleetplan"):
        full = run_batch([suite], out, seeds=(0, 1), scheduler=address, progress=False)
    # Kept rows are said aloud: the key holds no time limit, so a user must not miss them.
    assert any("2 of 6 tasks already in" in r.getMessage() for r in caplog.records)
    assert len(full) == 6 and len(set(keys(full))) == 6
    on_disk = read_rows(out)
    assert len(on_disk) == 6 and set(keys(on_disk)) == set(keys(full))
    # The first run's rows were kept, not recomputed.
    by_key = {(r["instance"], r["seed"], r["setting"]): r for r in on_disk}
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
    original = batch.run_task

    def sometimes_hangs(task: batch.Task) -> dict[str, Any]:
        if Path(task.instance).stem == "twin":
            time.sleep(3.0)
        return original(task)

    # Threads in this process, so the patched task function is the one the workers run.
    monkeypatch.setattr(batch, "run_task", sometimes_hangs)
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
    assert batch._default_timeout(task) == 3 * 10 + 30
    task = make_tasks([suite / "lanes1"], settings=["planner.time_limit=2"])[0]
    assert batch._default_timeout(task) == 3 * 2 + 30
    assert batch._default_timeout(make_tasks([suite / "lanes1"])[0]) is None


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


# -- summaries ------------------------------------------------------------------------------------
def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def row(
    set_name: str, seed: int, ok: bool, makespan: float, plan_time: float, **extra: Any
) -> dict[str, Any]:
    return {
        "instance": f"/x/{set_name}/i{seed}.yaml",
        "set": set_name,
        "seed": seed,
        "setting": "default",
        "agents": 2,
        "feasible": "true" if ok else "false",
        "verified": "true" if ok else "false",
        "makespan": makespan,
        "sum_of_finish_times": 2 * makespan,
        "plan_time_s": plan_time,
        "closest_approach": "",
        "error": "",
        **extra,
    }


def test_summary_statistics(tmp_path: Path) -> None:
    rows = [row("agents10", k, True, float(k + 1), 10.0 * (k + 1)) for k in range(5)]
    rows += [row("agents10", 5, False, 100.0, 60.0)]  # infeasible: no makespan, but a plan time
    rows += [row("agents5", 0, True, 7.0, 1.0), row("agents5", 1, False, "", "", error="timeout")]
    rows += [row("agents5", 0, True, 9.0, 2.0)]  # the same key again: the last row counts
    path = tmp_path / "s.csv"
    write_csv(path, rows)
    summary = summarise(path)
    assert [s["set"] for s in summary] == ["agents5", "agents10"]  # natural order
    small, large = summary
    assert (small["tasks"], small["succeeded"], small["errors"]) == (2, 1, 1)
    assert small["success_rate"] == 0.5 and small["makespan_median"] == 9.0
    assert (large["tasks"], large["succeeded"], large["success_rate"]) == (6, 5, 5 / 6)
    assert large["makespan_median"] == 3.0 and large["makespan_p90"] == pytest.approx(4.6)
    # plan time over every task that planned: 10, 20, 30, 40, 50, 60.
    assert large["plan_time_median"] == 35.0 and large["plan_time_p90"] == pytest.approx(55.0)
    empty = summarise_rows([dict(read_rows(path)[-2])])
    assert math.isnan(empty[0]["makespan_median"]) and math.isnan(empty[0]["plan_time_p90"])


def test_summary_cli_with_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    path = tmp_path / "s.csv"
    write_csv(
        path,
        [row("a", k, k % 2 == 0, 5.0 + k, 1.0 + k) for k in range(4)]
        + [row("b", 0, False, "", "")],
    )
    png = tmp_path / "plots" / "summary.png"
    assert main(["summary", str(path), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "50% (2)" in printed and "0% (0)" in printed
    assert main(["summary", str(tmp_path / "none.csv")]) == 2
