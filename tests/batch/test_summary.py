"""Tests of fleetplan.batch.summary: quantiles against numpy, per-set statistics, the table and
the figure, and the ``summary`` command."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fleetplan.batch.inputs import BatchError
from fleetplan.batch.store import COLUMNS, read_rows
from fleetplan.batch.summary import (
    plot_summary,
    quantile,
    save_summary_plot,
    summarise,
    summarise_rows,
    summary_table,
)
from fleetplan.cli import main as cli_main


def main(argv: list[str]) -> int:
    try:
        return cli_main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def row(
    set_name: str, seed: int, ok: bool, makespan: Any, plan_time: Any, **extra: Any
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
        "sum_of_finish_times": 2 * makespan if makespan != "" else "",
        "plan_time_s": plan_time,
        "closest_approach": "",
        "error": "",
        **extra,
    }


@pytest.mark.parametrize("q", [0.0, 0.1, 0.5, 0.9, 1.0])
@pytest.mark.parametrize("n", [1, 2, 5, 10])
def test_quantile_is_numpys_linear_method(q: float, n: int) -> None:
    values = list(np.random.default_rng(n).normal(size=n))
    assert quantile(values, q) == pytest.approx(float(np.quantile(values, q)), abs=1e-12)
    assert quantile(values + [math.nan, math.inf], q) == quantile(values, q)  # finite only
    assert math.isnan(quantile([], q))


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


def test_table_shows_the_setting_only_when_it_varies(tmp_path: Path) -> None:
    rows = [row("a", 0, True, 5.0, 1.0), row("a", 1, True, 7.0, 3.0, setting="planner.c0=1")]
    path = tmp_path / "s.csv"
    write_csv(path, rows)
    summary = summarise(path)
    assert [c.header for c in summary_table(summary).columns][:2] == ["set", "setting"]
    one = summary_table(summary[:1], title="t")
    assert [c.header for c in one.columns][:2] == ["set", "tasks"] and one.title == "t"
    cells = [list(c.cells) for c in one.columns]
    assert cells[2] == ["100% (1)"] and cells[4] == ["5.00 / 5.00"]


def test_plot_draws_one_box_per_set_with_data(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    rows = read_rows_of(
        tmp_path,
        [row("a", k, k % 2 == 0, 5.0 + k, 1.0 + k) for k in range(4)]
        + [row("b", 0, False, "", "")],
    )
    ax_rate, ax_make, ax_time = plot_summary(rows)
    heights = [bar.get_height() for bar in ax_rate.patches]
    assert heights == [50.0, 0.0]
    assert [t.get_text() for t in ax_make.get_xticklabels()] == ["a", "b"]
    assert len(ax_make.lines) > 0 and ax_time.get_ylabel() == "plan time (s)"
    with pytest.raises(BatchError, match="no rows to plot"):
        empty = tmp_path / "empty.csv"
        write_csv(empty, [])
        save_summary_plot(empty, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def read_rows_of(tmp_path: Path, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    path = tmp_path / "rows.csv"
    write_csv(path, rows)
    return read_rows(path)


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


def test_groups_split_by_time_limit(tmp_path: Path) -> None:
    rows = [row("a", k, True, 5.0 + k, 1.0, time_limit_s=10.0) for k in range(3)]
    rows += [row("a", k, k == 0, 4.0, 2.0, time_limit_s=2.5) for k in range(2)]
    rows += [row("a", 0, False, "", "")]  # no limit recorded (none given, or an older file)
    path = tmp_path / "s.csv"
    write_csv(path, rows)
    summary = summarise(path)
    assert [(s["time_limit_s"], s["tasks"], s["succeeded"]) for s in summary] == [
        (None, 1, 0),
        (2.5, 2, 1),
        (10.0, 3, 3),
    ]
    assert summary[2]["makespan_median"] == 6.0
    table = summary_table(summary)
    assert [c.header for c in table.columns][:2] == ["set", "time limit s"]
    assert list(table.columns[1].cells) == ["-", "2.5", "10"]
    assert "time limit s" not in [c.header for c in summary_table(summary[1:2]).columns]


def test_plot_labels_name_the_time_limit_when_it_varies(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    rows = read_rows_of(
        tmp_path,
        [row("a", 0, True, 5.0, 1.0, time_limit_s=2.5), row("a", 0, True, 4.0, 1.0)],
    )
    ax_rate, _, _ = plot_summary(rows)
    labels = [t.get_text() for t in ax_rate.get_xticklabels()]
    assert labels == ["a\nlimit - s", "a\nlimit 2.5 s"]
