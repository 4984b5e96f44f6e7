"""Tasks: one (instance, seed, setting) each, and what running one on a worker returns (a row).

:func:`run_task` never raises: a scenario that does not load, a planner or verifier failure and
an unwritable result file all end up in the row's ``error`` column. Each row also says what ran
it: the time limit of the batch, the fleetplan version, whether the kernels were compiled and
the host (of the worker), and when it finished (UTC, ISO 8601).
"""

from __future__ import annotations

import hashlib
import math
import os
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fleetplan import __version__
from fleetplan.batch.columns import Key
from fleetplan.batch.inputs import (
    CLCBS_PREFIX,
    BatchError,
    check_clcbs_setting,
    check_setting,
    expand_paths,
    parse_setting,
    setting_string,
)
from fleetplan.kernels import compiled
from fleetplan.model.scenario import Scenario, ScenarioError
from fleetplan.planner import plan
from fleetplan.verification.judge import verify

__all__ = [
    "Task",
    "check_root",
    "empty_row",
    "failed_row",
    "make_tasks",
    "run_task",
    "set_names",
    "utc_now",
    "worker_provenance",
]


@dataclass(frozen=True)
class Task:
    """One planning run. ``overrides`` are :class:`PlannerConfig` field names and values;
    ``root`` is the folder the row records ``instance`` relative to (None: absolute)."""

    instance: str  # absolute path
    set: str
    seed: int
    setting: str
    overrides: tuple[tuple[str, Any], ...] = ()
    time_limit: float | None = None  # s; None: the scenario's planner.time_limit
    results_dir: str | None = None
    root: str | None = None
    clcbs: tuple[tuple[str, Any], ...] = ()  # clcbs_conversion's keywords for a CL-CBS instance

    @property
    def recorded_instance(self) -> str:
        """The instance as its row records it: relative to ``root`` (``/``-separated), or the
        absolute path when there is no root."""
        if self.root is None:
            return self.instance
        return Path(self.instance).relative_to(self.root).as_posix()

    @property
    def key(self) -> Key:
        """(recorded instance, seed, setting, time limit): what a stored row is found by."""
        return (self.recorded_instance, self.seed, self.setting, self.time_limit)

    @property
    def keys(self) -> tuple[Key, ...]:
        """:attr:`key`, and the same with the absolute path (rows of a run without a root)."""
        absolute = (self.instance, self.seed, self.setting, self.time_limit)
        return (self.key,) if absolute == self.key else (self.key, absolute)

    @property
    def known_time_limit(self) -> float | None:
        """The time limit (s) the driver knows of: the batch's, else the setting's."""
        if self.time_limit is not None:
            return self.time_limit
        value = dict(self.overrides).get("time_limit")
        return float(value) if value is not None else None

    @property
    def result_path(self) -> Path | None:
        """``<results_dir>/<stem>.seed<k>.<setting hash>.json``, or None."""
        if self.results_dir is None:
            return None
        digest = hashlib.sha1(self.setting.encode("utf-8")).hexdigest()[:8]
        return Path(self.results_dir) / f"{Path(self.instance).stem}.seed{self.seed}.{digest}.json"


def make_tasks(
    paths: Sequence[str | os.PathLike[str]],
    *,
    seeds: Sequence[int] = (0,),
    settings: Sequence[Mapping[str, Any] | str] = ({},),
    time_limit: float | None = None,
    results_dir: str | os.PathLike[str] | None = None,
    root: str | os.PathLike[str] | None = None,
    clcbs_options: Mapping[str, Any] | None = None,
) -> list[Task]:
    """Every (instance, setting, seed) of the batch, instance-major; inputs are checked here.

    With ``root`` (a folder holding every instance, e.g. the folder given on the command line)
    rows record instances relative to it, so a results file moves with its instances.
    ``clcbs_options`` (:func:`fleetplan.io.clcbs.clcbs_conversion`'s keywords) join every
    setting's name as ``clcbs.<keyword>=<value>``.
    """
    clcbs = check_clcbs_setting(clcbs_options or {})
    if time_limit is not None and not (
        isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0
    ):
        raise BatchError(f"--time-limit: must be a positive number of seconds, got {time_limit!r}")
    seed_list = list(dict.fromkeys(int(s) for s in seeds))
    if not seed_list or any(s < 0 for s in seed_list):
        raise BatchError(f"--seeds: need at least one seed, all >= 0, got {list(seeds)!r}")
    parsed = [parse_setting(s) if isinstance(s, str) else check_setting(s) for s in settings]
    named = {f"{CLCBS_PREFIX}{k}": v for k, v in clcbs.items()}
    # The same setting twice runs once.
    by_string = {setting_string({**s, **named}): s for s in parsed or [{}]}
    instances = expand_paths(paths, exclude=results_dir)
    if not instances:
        raise BatchError(
            "no scenario files (*.yaml, *.yml, *.json) in " + ", ".join(map(str, paths))
        )
    sets = set_names(instances)
    out_dir = None if results_dir is None else str(Path(results_dir).resolve())
    root_dir = None if root is None else check_root(root, instances)
    return [
        Task(
            instance=str(path),
            set=sets[path],
            seed=seed,
            setting=text,
            overrides=tuple((k.partition(".")[2], v) for k, v in sorted(setting.items())),
            time_limit=None if time_limit is None else float(time_limit),
            results_dir=out_dir,
            root=None if root_dir is None else str(root_dir),
            clcbs=tuple(sorted(clcbs.items())),
        )
        for path in instances
        for text, setting in by_string.items()
        for seed in seed_list
    ]


def check_root(root: str | os.PathLike[str], instances: Sequence[Path]) -> Path | None:
    """``root`` resolved, once it is known to be a folder holding every instance; None for the
    file system's root (paths that share nothing more are recorded absolute)."""
    folder = Path(root).resolve()
    if not folder.is_dir():
        raise BatchError(f"root {root}: not a folder")
    for path in instances:
        if not path.is_relative_to(folder):
            raise BatchError(
                f"root {root}: {path} is not inside it (a symbolic link out of the folder?)"
            )
    return None if folder == Path(folder.anchor) else folder


def set_names(instances: Sequence[Path]) -> dict[Path, str]:
    """Each instance's folder relative to the common root of all folders (``/``-separated);
    the folder's own name when every instance sits in one folder."""
    parents = [p.parent for p in instances]
    root = Path(os.path.commonpath([str(p) for p in parents]))
    names = {}
    for path, parent in zip(instances, parents):
        rel = parent.relative_to(root).as_posix()
        names[path] = rel if rel != "." else (root.name or str(root))
    return names


def run_task(task: Task) -> dict[str, Any]:
    """Run one task (on a worker); never raises: a failure is a row with ``error`` set."""
    row = empty_row(task)
    try:
        try:
            scenario = Scenario.from_file(task.instance, **dict(task.clcbs))
            if task.overrides:
                scenario = scenario.with_planner(**dict(task.overrides))
        except ScenarioError as exc:
            row["error"] = f"invalid scenario: {exc}"
        else:
            _plan_into(row, task, scenario)
    except Exception as exc:  # noqa: BLE001 - one broken task must not stop the batch
        row["error"] = one_line(f"{type(exc).__name__}: {exc}")
    row.update(worker_provenance())
    return row


def worker_provenance() -> dict[str, Any]:
    """What the worker running a task says about itself: fleetplan version, whether the
    kernels are compiled, host, and the finish time (UTC, ISO 8601)."""
    try:
        kernels = compiled() is not None
    except Exception:  # noqa: BLE001 - numba present but broken: the planner fell back too
        kernels = False
    return {
        "fleetplan_version": __version__,
        "kernels_compiled": kernels,
        "host": socket.gethostname(),
        "finished_at": utc_now(),
    }


def utc_now() -> str:
    """Now, UTC, ISO 8601 to the millisecond: ``2026-12-16T19:47:25.123+00:00``."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _plan_into(row: dict[str, Any], task: Task, scenario: Scenario) -> None:
    """Plan, verify and (when asked) write the result; fill ``row`` as each step finishes."""
    row["agents"] = len(scenario.vehicles)
    started = time.perf_counter()
    result = plan(scenario, seed=task.seed, time_limit=task.time_limit)
    row["plan_time_s"] = time.perf_counter() - started
    row["feasible"] = bool(result.feasible)
    row["makespan"] = float(result.makespan)
    row["sum_of_finish_times"] = float(sum(v.finish_time for v in result.vehicles))
    row["closest_approach"] = _finite_or_none(result.min_separation)
    problems = []
    try:
        report = verify(scenario, result)
        row["verified"] = bool(report.ok)
        closest = report.metrics.get("closest_approach")
        if closest is not None:
            row["closest_approach"] = _finite_or_none(closest)
    except Exception as exc:  # noqa: BLE001 - a verifier bug must not lose the plan
        problems.append(f"verify failed: {type(exc).__name__}: {exc}")
    out = task.result_path
    if out is not None:
        try:
            result.to_json(out)
        except OSError as exc:
            problems.append(f"cannot write {out}: {exc.strerror or exc}")
    row["error"] = "; ".join(problems)


def empty_row(task: Task) -> dict[str, Any]:
    """The row of a task that has not run (yet): its key, nothing planned, no error, nothing
    known of the worker."""
    return {
        "instance": task.recorded_instance,
        "set": task.set,
        "seed": task.seed,
        "setting": task.setting,
        "agents": None,
        "feasible": False,
        "verified": False,
        "makespan": None,
        "sum_of_finish_times": None,
        "plan_time_s": None,
        "closest_approach": None,
        "error": "",
        "time_limit_s": task.time_limit,
        "fleetplan_version": __version__,
        "kernels_compiled": None,
        "host": None,
        "finished_at": None,
    }


def failed_row(task: Task, reason: str) -> dict[str, Any]:
    """The row of a task that failed outside the task itself (lost, timed out): the worker is
    unknown; the version is the driver's, the finish time when the failure was seen."""
    row = empty_row(task)
    row["error"] = one_line(reason)
    row["finished_at"] = utc_now()
    return row


def one_line(text: str, limit: int = 500) -> str:
    """``text`` on one line, at most ``limit`` characters."""
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _finite_or_none(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None
