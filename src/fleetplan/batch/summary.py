"""Summaries of a batch per (set, setting, time limit): success rate, errors, makespan and
plan-time quantiles, as numbers, as a rich table, and as a figure (matplotlib, imported only to
draw). A batch CSV and a batch database read the same (:func:`fleetplan.batch.store.read_rows`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from fleetplan.batch.inputs import DEFAULT_SETTING, BatchError, natural_key
from fleetplan.batch.store import read_rows, row_key
from fleetplan.io.atomic import atomic_path

__all__ = [
    "plot_summary",
    "quantile",
    "save_summary_plot",
    "summarise",
    "summarise_rows",
    "summary_table",
]

Row = Mapping[str, Any]


def summarise(csv_path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """:func:`summarise_rows` of a batch CSV or database."""
    return summarise_rows(read_rows(csv_path))


def summarise_rows(rows: Iterable[Row]) -> list[dict[str, Any]]:
    """Per (set, setting, time_limit_s): ``tasks``, ``succeeded`` (feasible and verified),
    ``success_rate``, ``errors``, and the median and 90th percentile of ``makespan`` (s,
    successful tasks) and ``plan_time`` (s, tasks that planned); NaN where there is nothing to
    take them of.

    A key listed more than once counts once (its last row). Sets come in natural order
    (agents5 before agents10), then settings, then time limits (none or unknown first).
    """
    groups: dict[tuple[str, str, float | None], list[Row]] = {}
    for row in _latest(rows):
        groups.setdefault(_group_of(row), []).append(row)
    ordered = sorted(groups.items(), key=lambda kv: _group_order(kv[0]))
    return [_group_summary(group, members) for group, members in ordered]


def _group_of(row: Row) -> tuple[str, str, float | None]:
    limit = row.get("time_limit_s")
    return (str(row["set"]), str(row["setting"]), None if limit is None else float(limit))


def _group_order(group: tuple[str, str, float | None]) -> tuple[Any, ...]:
    set_name, setting, limit = group
    return (natural_key(set_name), setting, limit is not None, limit or 0.0)


def _latest(rows: Iterable[Row]) -> list[Row]:
    """One row per key: the last one listed."""
    return list({row_key(r): r for r in rows}.values())


def _succeeded(row: Row) -> bool:
    return bool(row["feasible"] and row["verified"])


def _group_summary(group: tuple[str, str, float | None], members: Sequence[Row]) -> dict[str, Any]:
    good = [r for r in members if _succeeded(r)]
    makespans = [float(r["makespan"]) for r in good if r["makespan"] is not None]
    times = [float(r["plan_time_s"]) for r in members if r["plan_time_s"] is not None]
    set_name, setting, limit = group
    return {
        "set": set_name,
        "setting": setting,
        "time_limit_s": limit,
        "tasks": len(members),
        "succeeded": len(good),
        "success_rate": len(good) / len(members),
        "errors": sum(1 for r in members if r["error"]),
        "makespan_median": quantile(makespans, 0.5),
        "makespan_p90": quantile(makespans, 0.9),
        "plan_time_median": quantile(times, 0.5),
        "plan_time_p90": quantile(times, 0.9),
    }


def summary_table(summary: Sequence[Mapping[str, Any]], title: str | None = None) -> Any:
    """A rich Table of :func:`summarise_rows` output; the setting and time limit columns only
    when they vary.

    Medians and 90th percentiles share a cell (``median / p90``) so the table fits 80 columns.
    """
    from rich.table import Table

    show_setting = len({s["setting"] for s in summary}) > 1
    show_limit = len({s.get("time_limit_s") for s in summary}) > 1
    table = Table(title=title, caption="success: feasible and verified")
    table.add_column("set", overflow="fold")
    if show_setting:
        table.add_column("setting", overflow="fold")
    if show_limit:
        table.add_column("time limit s", justify="right", no_wrap=True)
    for name in (
        "tasks",
        "success",
        "errors",
        "makespan s\nmedian / p90",
        "plan time s\nmedian / p90",
    ):
        table.add_column(name, justify="right", no_wrap=True)
    for s in summary:
        cells = [str(s["set"])] + ([str(s["setting"])] if show_setting else [])
        cells += [_limit_text(s.get("time_limit_s"))] if show_limit else []
        cells += [
            str(s["tasks"]),
            f"{s['success_rate']:.0%} ({s['succeeded']})",
            str(s["errors"]),
            f"{_num(s['makespan_median'])} / {_num(s['makespan_p90'])}",
            f"{_num(s['plan_time_median'])} / {_num(s['plan_time_p90'])}",
        ]
        table.add_row(*cells)
    return table


def plot_summary(rows: Sequence[Row], axes: Sequence[Any] | None = None) -> Sequence[Any]:
    """Draw a batch on three matplotlib axes: success rate (bars), makespan and plan time (box
    plots) per set; returns the axes. Without ``axes`` a new 1 x 3 figure is made."""
    summary = summarise_rows(rows)
    if axes is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(max(9.0, 1.2 * len(summary) * 3), 4.5), layout="constrained")
        axes = fig.subplots(1, 3)
    ax_rate, ax_make, ax_time = axes
    positions = list(range(1, len(summary) + 1))
    ax_rate.bar(positions, [100 * s["success_rate"] for s in summary], color="tab:green")
    ax_rate.set_ylim(0, 100)
    ax_rate.set_ylabel("feasible and verified (%)")
    ax_rate.set_title("success rate")
    latest = _latest(rows)
    for ax, column, only_good, label in (
        (ax_make, "makespan", True, "makespan of successful tasks (s)"),
        (ax_time, "plan_time_s", False, "plan time (s)"),
    ):
        data = [_values(latest, s, column, only_good) for s in summary]
        kept = [(p, d) for p, d in zip(positions, data) if d]  # boxplot refuses empty groups
        if kept:
            ax.boxplot([d for _, d in kept], positions=[p for p, _ in kept], widths=0.6)
            ax.ticklabel_format(axis="y", style="plain", useOffset=False)
        ax.set_ylabel(label)
        ax.set_title(label.split(" (")[0].removesuffix(" of successful tasks"))
    labels = _labels(summary)
    for ax in axes:
        ax.set_xticks(positions, labels, rotation=45, ha="right", fontsize="small")
        ax.set_xlim(0.4, len(summary) + 0.6)
    return axes


def _labels(summary: Sequence[Mapping[str, Any]]) -> list[str]:
    """One tick label per group: the set, and the setting and time limit when they say more."""
    show_limit = len({s.get("time_limit_s") for s in summary}) > 1
    labels = []
    for s in summary:
        lines = [str(s["set"])]
        if s["setting"] != DEFAULT_SETTING:
            lines.append(str(s["setting"]))
        if show_limit:
            lines.append(f"limit {_limit_text(s.get('time_limit_s'))} s")
        labels.append("\n".join(lines))
    return labels


def _values(rows: Iterable[Row], group: Mapping[str, Any], column: str, only_good: bool) -> list:
    """The finite values of ``column`` in one (set, setting, time limit) group (successful rows
    only)."""
    key = (group["set"], group["setting"], group.get("time_limit_s"))
    return [
        float(r[column])
        for r in rows
        if _group_of(r) == key
        and r[column] is not None
        and math.isfinite(float(r[column]))
        and (not only_good or _succeeded(r))
    ]


def save_summary_plot(csv_path: str | os.PathLike[str], png: str | os.PathLike[str]) -> Path:
    """:func:`plot_summary` of a batch CSV or database, saved as a PNG (atomically); returns
    the path."""
    rows = read_rows(csv_path)
    if not rows:
        raise BatchError(f"{csv_path}: no rows to plot")
    axes = plot_summary(rows)
    target = Path(png)
    with atomic_path(target) as tmp:
        axes[0].figure.savefig(tmp, dpi=120, format="png")
    return target


def quantile(values: Sequence[float], q: float) -> float:
    """The ``q`` quantile of the finite ``values``, interpolating linearly between order
    statistics (numpy's default method); NaN when there are none."""
    finite = sorted(v for v in values if math.isfinite(v))
    if not finite:
        return math.nan
    pos = q * (len(finite) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(finite) - 1)
    return finite[lo] + (finite[hi] - finite[lo]) * (pos - lo)


def _limit_text(limit: float | None) -> str:
    """A time limit in a table: ``"-"`` for none (the scenarios' own) or unknown."""
    return "-" if limit is None else f"{limit:g}"


def _num(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.2f}"
