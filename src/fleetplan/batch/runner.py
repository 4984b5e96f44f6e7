"""Batches of planning runs on Dask: benchmark suites, seed sweeps, setting sweeps.

One *task* is one (instance, seed, setting): load the scenario (a CL-CBS instance is converted,
see :mod:`fleetplan.io.clcbs`), apply the setting's ``planner.*`` overrides, :func:`fleetplan.plan`
it with the seed and time limit, :func:`fleetplan.verification.judge` the plan, and return one row::

    instance             absolute path of the scenario file
    set                  its folder relative to the common root of all instances
                         (e.g. map50by50/agents10/empty)
    seed                 planner seed
    setting              canonical override string, e.g. planner.particles=60, or "default"
    agents               number of vehicles
    feasible, verified   the planner's own verdict; the independent verifier's verdict
    makespan             s
    sum_of_finish_times  s
    plan_time_s          wall time of plan(), s
    closest_approach     least centre distance of any pair over the plan, m
    error                why the task failed ("" when it ran), e.g. "timeout"

Rows are appended to a CSV as tasks finish (flushed row by row), so a killed batch loses at most
the tasks then running; running the same batch again skips every (instance, seed, setting)
already in the CSV, failed rows included, with a warning that says so (the key holds no time
limit or code version; delete a row to run it again).

Tasks run on a ``distributed.LocalCluster`` (one single-threaded worker process per core by
default) or on an existing scheduler. Dask is an optional dependency (``fleetplan[dask]``),
imported only when a batch actually runs. At most as many tasks are submitted as there are
worker threads, so a submitted task starts at once and its run time can be watched: a task still
running ``3 x time_limit + 30 s`` after submission is abandoned as ``timeout`` (and, on a cluster
this module started, its worker process is restarted so the runaway thread stops).

Result files, when a results folder is given, are written by the workers themselves, so the
folder must be visible to every worker (always true for the local cluster).
"""

from __future__ import annotations

import csv
import hashlib
import logging
import math
import os
import re
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

log = logging.getLogger(__name__)

__all__ = [
    "COLUMNS",
    "BatchError",
    "Task",
    "expand_paths",
    "make_tasks",
    "parse_seeds",
    "parse_setting",
    "plot_summary",
    "read_rows",
    "run_batch",
    "run_task",
    "setting_string",
    "summarise",
    "summarise_rows",
    "summary_table",
]

COLUMNS: tuple[str, ...] = (
    "instance",
    "set",
    "seed",
    "setting",
    "agents",
    "feasible",
    "verified",
    "makespan",
    "sum_of_finish_times",
    "plan_time_s",
    "closest_approach",
    "error",
)
SCENARIO_SUFFIXES = (".yaml", ".yml", ".json")
DEFAULT_SETTING = "default"
TIMEOUT_FACTOR = 3.0
TIMEOUT_GRACE_S = 30.0
WORKER_WAIT_S = 60.0  # how long an external scheduler may have no workers before we give up
_POLL_S = 1.0  # longest wait between checks for timeouts, new workers and Ctrl-C

Key = tuple[str, int, str]  # (instance, seed, setting)


class BatchError(ValueError):
    """Bad batch input (paths, seeds, settings, CSV); ``str()`` is one line naming the input."""


# --------------------------------------------------------------------------------------------
# Inputs: paths, seeds, settings
# --------------------------------------------------------------------------------------------


def expand_paths(
    paths: Iterable[str | os.PathLike[str]], *, exclude: str | os.PathLike[str] | None = None
) -> list[Path]:
    """Scenario files from files and folders; folders are searched recursively for
    ``*.yaml``, ``*.yml`` and ``*.json`` (hidden files and folders skipped, sorted naturally).

    Files named directly are taken whatever their suffix; every result is absolute and listed
    once. Anything under ``exclude`` (the results folder) is left out.
    """
    found: list[Path] = []
    skip = Path(exclude).resolve() if exclude is not None else None
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            children = [
                p
                for p in path.rglob("*")
                if p.suffix.lower() in SCENARIO_SUFFIXES
                and p.is_file()
                and not any(part.startswith(".") for part in p.relative_to(path).parts)
            ]
            found.extend(sorted(children, key=lambda p: _natural(str(p))))
        elif path.is_file():
            found.append(path)
        elif path.exists():
            raise BatchError(f"{path}: not a file or folder")
        else:
            raise BatchError(f"{path}: no such file or folder")
    out: list[Path] = []
    seen: set[Path] = set()
    for p in found:
        resolved = p.resolve()
        if resolved in seen or (skip is not None and resolved.is_relative_to(skip)):
            continue
        seen.add(resolved)
        out.append(resolved)
    return out


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-4"`` -> (0, 1, 2, 3, 4); ``"0,3,7-8"`` -> (0, 3, 7, 8); duplicates dropped."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        match = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not match:
            raise BatchError(f"--seeds {text!r}: expected numbers and ranges like 0-4,7")
        lo = int(match.group(1))
        hi = int(match.group(2)) if match.group(2) is not None else lo
        if hi < lo:
            raise BatchError(f"--seeds {text!r}: range {part} runs backwards")
        if hi - lo >= 100_000:
            raise BatchError(f"--seeds {text!r}: range {part} is too long")
        seeds.extend(range(lo, hi + 1))
    return tuple(dict.fromkeys(seeds))


def parse_setting(text: str) -> dict[str, Any]:
    """``"planner.particles=60,planner.method=joint"`` -> ``{"planner.particles": 60, ...}``.

    Values read as null, true/false, integers, finite floats, or else strings. The result is
    checked by :func:`check_setting`.
    """
    setting: dict[str, Any] = {}
    if not str(text).strip() or str(text).strip() == DEFAULT_SETTING:
        return setting
    for item in str(text).split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise BatchError(f"--set {text!r}: expected KEY=VALUE[,KEY=VALUE...], got {item!r}")
        if key in setting:
            raise BatchError(f"--set {text!r}: {key} given twice")
        setting[key] = _parse_value(value.strip())
    return check_setting(setting)


def check_setting(setting: Mapping[str, Any]) -> dict[str, Any]:
    """Refuse unknown keys and invalid values up front; returns a plain dict copy.

    Keys are ``planner.<field>`` of :class:`fleetplan.model.scenario.PlannerConfig`, except
    ``planner.seed`` (the seeds of the batch set it).
    """
    from fleetplan.model.scenario import PlannerConfig, ScenarioError

    known = sorted(f for f in PlannerConfig.model_fields if f != "seed")
    fields: dict[str, Any] = {}
    for key, value in setting.items():
        group, _, name = str(key).partition(".")
        if key == "planner.seed":
            raise BatchError("--set planner.seed: the seed comes from --seeds")
        if group != "planner" or name not in known:
            raise BatchError(
                f"--set {key}: unknown setting; known: " + ", ".join(f"planner.{k}" for k in known)
            )
        fields[name] = value
    try:
        PlannerConfig(**fields)
    except ScenarioError as exc:
        raise BatchError(f"--set planner.{exc.field}: {exc.reason}") from None
    return dict(setting)


def setting_string(setting: Mapping[str, Any]) -> str:
    """The canonical text of a setting (sorted keys), or ``"default"`` for no overrides."""
    if not setting:
        return DEFAULT_SETTING
    return ",".join(f"{k}={_value_text(setting[k])}" for k in sorted(setting))


def _parse_value(text: str) -> Any:
    low = text.lower()
    if low in ("null", "none", "~"):
        return None
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        number = float(text)
    except ValueError:
        return text
    return number if math.isfinite(number) else text


def _value_text(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


# --------------------------------------------------------------------------------------------
# Tasks
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """One planning run. ``overrides`` are :class:`PlannerConfig` field names and values."""

    instance: str  # absolute path
    set: str
    seed: int
    setting: str
    overrides: tuple[tuple[str, Any], ...] = ()
    time_limit: float | None = None  # s; None: the scenario's planner.time_limit
    results_dir: str | None = None

    @property
    def key(self) -> Key:
        return (self.instance, self.seed, self.setting)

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
) -> list[Task]:
    """Every (instance, setting, seed) of the batch, instance-major; inputs are checked here."""
    if time_limit is not None and not (
        isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0
    ):
        raise BatchError(f"--time-limit: must be a positive number of seconds, got {time_limit!r}")
    seed_list = list(dict.fromkeys(int(s) for s in seeds))
    if not seed_list or any(s < 0 for s in seed_list):
        raise BatchError(f"--seeds: need at least one seed, all >= 0, got {list(seeds)!r}")
    parsed = [parse_setting(s) if isinstance(s, str) else check_setting(s) for s in settings]
    if not parsed:
        parsed = [{}]
    by_string = {setting_string(s): s for s in parsed}  # the same setting twice runs once
    instances = expand_paths(paths, exclude=results_dir)
    if not instances:
        raise BatchError(
            "no scenario files (*.yaml, *.yml, *.json) in " + ", ".join(map(str, paths))
        )
    sets = set_names(instances)
    out_dir = None if results_dir is None else str(Path(results_dir).resolve())
    return [
        Task(
            instance=str(path),
            set=sets[path],
            seed=seed,
            setting=text,
            overrides=tuple((k.partition(".")[2], v) for k, v in sorted(setting.items())),
            time_limit=None if time_limit is None else float(time_limit),
            results_dir=out_dir,
        )
        for path in instances
        for text, setting in by_string.items()
        for seed in seed_list
    ]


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
    row = _empty_row(task)
    try:
        from fleetplan.io.clcbs import load_scenario
        from fleetplan.model.scenario import ScenarioError
        from fleetplan.planner import plan

        try:
            scenario = load_scenario(task.instance)
            if task.overrides:
                scenario = scenario.with_planner(**dict(task.overrides))
        except ScenarioError as exc:
            row["error"] = f"invalid scenario: {exc}"
            return row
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
            from fleetplan.verification.judge import verify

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
    except Exception as exc:  # noqa: BLE001 - one broken task must not stop the batch
        row["error"] = _one_line(f"{type(exc).__name__}: {exc}")
    return row


def _empty_row(task: Task) -> dict[str, Any]:
    return {
        "instance": task.instance,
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
    }


def _failed_row(task: Task, reason: str) -> dict[str, Any]:
    row = _empty_row(task)
    row["error"] = _one_line(reason)
    return row


# --------------------------------------------------------------------------------------------
# Running a batch
# --------------------------------------------------------------------------------------------


def run_batch(
    paths: Sequence[str | os.PathLike[str]],
    out_csv: str | os.PathLike[str],
    *,
    seeds: Sequence[int] = (0,),
    settings: Sequence[Mapping[str, Any] | str] = ({},),
    workers: int | None = None,
    scheduler: str | None = None,
    time_limit: float | None = None,
    results_dir: str | os.PathLike[str] | None = None,
    progress: bool = True,
    task_timeout: float | None = None,
) -> list[dict[str, Any]]:
    """Run every (instance, seed, setting) not yet in ``out_csv``; returns the rows of all the
    batch's tasks (those already in the CSV, read back, and the new ones), in task order.

    ``settings`` are mappings ``{"planner.particles": 60}`` or strings
    ``"planner.particles=60,planner.method=joint"``. ``workers`` (default ``os.cpu_count()``)
    sizes a local cluster of single-threaded processes; ``scheduler`` (``tcp://host:port``)
    uses a running cluster instead. ``time_limit`` (s) is passed to the planner.
    ``task_timeout`` (s) abandons a task running that long (default ``3 x time limit + 30 s``
    when a time limit is known, else never). ``progress`` shows a bar when stdout is a terminal.
    Bad input raises :class:`BatchError` before anything runs.
    """
    if workers is not None and scheduler is not None:
        raise BatchError("--workers and --scheduler exclude each other")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise BatchError(f"--workers: must be a whole number >= 1, got {workers!r}")
    if task_timeout is not None and not task_timeout > 0:
        raise BatchError(f"task_timeout: must be > 0 s, got {task_timeout!r}")
    tasks = make_tasks(
        paths, seeds=seeds, settings=settings, time_limit=time_limit, results_dir=results_dir
    )
    out = Path(out_csv)
    if out.is_dir():
        raise BatchError(f"--out {out}: is a folder, expected a CSV file")
    done = _prepare_csv(out)
    todo = [t for t in tasks if t.key not in done]
    if len(todo) < len(tasks):
        # A warning, not info: the key is (instance, seed, setting) only, so a run with another
        # --time-limit or code version would otherwise reuse old rows without a word.
        log.warning(
            "%d of %d tasks already in %s are kept, not run again (delete their rows, or use "
            "another --out, to run them again); running %d",
            len(tasks) - len(todo),
            len(tasks),
            out,
            len(todo),
        )
    new_rows: dict[Key, dict[str, Any]] = {}
    if todo:
        _distributed()  # a clear error before any cluster starts
        with _Connection(workers, scheduler) as (client, owned):
            _run_on(client, owned, todo, out, new_rows, progress, task_timeout)
    old = {_row_key(r): r for r in read_rows(out)} if len(todo) < len(tasks) else {}
    return [new_rows.get(t.key) or old[t.key] for t in tasks if t.key in new_rows or t.key in old]


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise BatchError(
            f"batch runs need Dask's distributed scheduler ({exc}); install it with "
            "pip install 'fleetplan[dask]'"
        ) from None
    return distributed


class _Connection:
    """Context manager: a Client on a fresh LocalCluster (owned) or on ``scheduler``."""

    def __init__(self, workers: int | None, scheduler: str | None) -> None:
        self.workers, self.scheduler = workers, scheduler
        self.cluster: Any = None
        self.client: Any = None
        self.dask_log = logging.getLogger("distributed")
        self.dask_level = self.dask_log.level

    def __enter__(self) -> tuple[Any, bool]:
        # The scheduler of a local cluster runs in this process and logs every worker at INFO;
        # show that only when fleetplan's own INFO messages are wanted (``-v``).
        if not log.isEnabledFor(logging.INFO):
            self.dask_log.setLevel(max(logging.WARNING, self.dask_log.getEffectiveLevel()))
        try:
            return self._connect(_distributed())
        except BaseException:
            self.__exit__()
            raise

    def _connect(self, distributed: Any) -> tuple[Any, bool]:
        if self.scheduler is not None:
            try:
                self.client = distributed.Client(self.scheduler, timeout=15)
            except (OSError, TimeoutError, ValueError) as exc:
                raise BatchError(f"--scheduler {self.scheduler}: cannot connect ({exc})") from None
            try:
                self.client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise BatchError(
                    f"--scheduler {self.scheduler}: no workers joined within {WORKER_WAIT_S:.0f} s"
                ) from None
            return self.client, False
        n = self.workers or os.cpu_count() or 1
        # Single-threaded processes: the planner is numpy-bound and holds the GIL between
        # array operations, so threads would not run tasks in parallel. Loopback only, so a
        # batch opens no port to the network.
        self.cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # The scheduler always serves HTTP; a random loopback port never clashes with
            # another batch (the default is 8787).
            dashboard_address="127.0.0.1:0",
        )
        self.client = distributed.Client(self.cluster)
        return self.client, True

    def __exit__(self, *exc: object) -> None:
        try:
            if self.client is not None:
                self.client.close()
            if self.cluster is not None:
                self.cluster.close()
        finally:
            self.client = self.cluster = None
            self.dask_log.setLevel(self.dask_level)


def _run_on(
    client: Any,
    owned: bool,
    todo: list[Task],
    out: Path,
    rows: dict[Key, dict[str, Any]],
    progress: bool,
    task_timeout: float | None,
) -> None:
    """Submit ``todo`` at most one per worker thread, stream rows to ``out`` as they finish."""
    distributed = _distributed()
    queue = list(reversed(todo))  # pop() from the end keeps task order
    running: dict[Any, tuple[Task, float]] = {}  # future -> (task, deadline on monotonic clock)
    bar = _Bar(len(todo), progress)
    with bar, _CsvAppender(out) as sink:

        def record(task: Task, row: dict[str, Any]) -> None:
            rows[task.key] = row
            sink.write(row)
            bar.advance(bool(row["error"]))

        while queue or running:
            capacity = max(1, sum(client.nthreads().values()))
            while queue and len(running) < capacity:
                task = queue.pop()
                future = client.submit(run_task, task, pure=False, key=_task_key(task))
                limit = task_timeout if task_timeout is not None else _default_timeout(task)
                running[future] = (
                    task,
                    time.monotonic() + limit if limit is not None else math.inf,
                )
            soonest = min(deadline for _, deadline in running.values())
            wait_s = max(0.0, min(_POLL_S, soonest - time.monotonic()))
            try:
                finished, _ = distributed.wait(
                    list(running), timeout=wait_s, return_when="FIRST_COMPLETED"
                )
            except TimeoutError:
                finished = set()
            for future in finished:
                task, _ = running.pop(future)
                try:
                    row = future.result()
                except Exception as exc:  # noqa: BLE001 - the worker died, the task was lost, ...
                    row = _failed_row(task, f"{type(exc).__name__}: {exc}")
                record(task, row)
            now = time.monotonic()
            for future, (task, deadline) in list(running.items()):
                if now > deadline:
                    running.pop(future)
                    _abandon(client, future, owned)
                    log.warning(
                        "%s seed %d (%s): timed out, abandoned",
                        task.instance,
                        task.seed,
                        task.setting,
                    )
                    record(task, _failed_row(task, "timeout"))


def _default_timeout(task: Task) -> float | None:
    limit = task.known_time_limit
    return None if limit is None else TIMEOUT_FACTOR * limit + TIMEOUT_GRACE_S


def _task_key(task: Task) -> str:
    digest = hashlib.sha1(repr(task.key).encode("utf-8")).hexdigest()[:12]
    return f"fleetplan-{Path(task.instance).stem}-{digest}-{time.monotonic_ns()}"


def _abandon(client: Any, future: Any, owned: bool) -> None:
    """Cancel a runaway task; restart its worker process when the cluster is ours.

    Cancelling only forgets the future: the thread keeps computing. On our own cluster the
    worker process is restarted (its nanny starts a fresh one); on someone else's we leave the
    workers alone.
    """
    worker = None
    if owned:
        try:
            worker = client.run_on_scheduler(_processing_on, key=future.key)
        except Exception:  # noqa: BLE001 - the task may have finished meanwhile
            worker = None
    future.cancel()
    if worker is not None:
        try:
            client.restart_workers([worker], timeout=60, raise_for_error=False)
        except Exception as exc:  # noqa: BLE001 - best effort; the row is recorded anyway
            log.warning("could not restart worker %s: %s", worker, exc)


def _processing_on(dask_scheduler: Any, key: str) -> str | None:
    """(Runs on the scheduler.) The address of the worker running task ``key``, if any."""
    state = dask_scheduler.tasks.get(key)
    worker = getattr(state, "processing_on", None)
    return None if worker is None else worker.address


class _Bar:
    """A rich progress bar over tasks, or nothing when off or stdout is not a terminal."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.progress: Any = None
        self.failed = 0
        if not enabled:
            return
        from rich.console import Console

        console = Console()
        if not console.is_terminal:
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn("[bold]batch"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[failed]} failed"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=console,
            transient=True,
        )
        self.task = self.progress.add_task("batch", total=total, failed=0)

    def __enter__(self) -> Self:
        if self.progress is not None:
            self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.stop()

    def advance(self, failed: bool) -> None:
        self.failed += int(failed)
        if self.progress is not None:
            self.progress.update(self.task, advance=1, failed=self.failed)


# --------------------------------------------------------------------------------------------
# The CSV
# --------------------------------------------------------------------------------------------


def _prepare_csv(path: Path) -> set[Key]:
    """Create ``path`` with the header, or check an existing one; returns the keys it holds.

    A last line without its newline is a row cut off by a kill: it is removed, and its task
    runs again.
    """
    if not path.exists() or path.stat().st_size == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="", encoding="utf-8") as fh:
            csv.writer(fh, lineterminator="\n").writerow(COLUMNS)
        return set()
    with path.open("rb+") as fh:
        data = fh.read()
        if not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            if cut == 0:
                raise BatchError(f"{path}: not a fleetplan batch CSV (no complete header line)")
            fh.truncate(cut)
            log.warning("%s: removed an incomplete last row", path)
    return {_row_key(row) for row in read_rows(path)}


class _CsvAppender:
    """Appends rows to the batch CSV, flushing each so that a kill loses nothing written."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __enter__(self) -> Self:
        self.fh = self.path.open("a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.fh, lineterminator="\n")
        return self

    def __exit__(self, *exc: object) -> None:
        self.fh.close()

    def write(self, row: Mapping[str, Any]) -> None:
        self.writer.writerow([_cell(row.get(c)) for c in COLUMNS])
        self.fh.flush()


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


_INT_COLUMNS = ("seed", "agents")
_BOOL_COLUMNS = ("feasible", "verified")
_FLOAT_COLUMNS = ("makespan", "sum_of_finish_times", "plan_time_s", "closest_approach")


def read_rows(csv_path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a batch CSV with their types back (int, bool, float, None for empty)."""
    path = Path(csv_path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            if tuple(reader.fieldnames or ()) != COLUMNS:
                raise BatchError(
                    f"{path}: not a fleetplan batch CSV (expected columns {', '.join(COLUMNS)})"
                )
            rows = []
            for line, raw in enumerate(reader, start=2):
                try:
                    rows.append(_typed(raw))
                except (TypeError, ValueError):
                    raise BatchError(f"{path}: line {line}: malformed row") from None
            return rows
    except FileNotFoundError:
        raise BatchError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise BatchError(f"{path}: not UTF-8 text") from None


def _typed(raw: Mapping[str, str | None]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for column in COLUMNS:
        text = raw.get(column)
        if text is None:
            raise ValueError(column)
        if column in _INT_COLUMNS:
            row[column] = int(text) if text else None
        elif column in _BOOL_COLUMNS:
            if text not in ("true", "false"):
                raise ValueError(column)
            row[column] = text == "true"
        elif column in _FLOAT_COLUMNS:
            row[column] = float(text) if text else None
        else:
            row[column] = text
    if row["seed"] is None:
        raise ValueError("seed")
    return row


def _row_key(row: Mapping[str, Any]) -> Key:
    return (str(row["instance"]), int(row["seed"]), str(row["setting"]))


# --------------------------------------------------------------------------------------------
# Summaries
# --------------------------------------------------------------------------------------------


def summarise(csv_path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """:func:`summarise_rows` of a batch CSV."""
    return summarise_rows(read_rows(csv_path))


def summarise_rows(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (set, setting): ``tasks``, ``succeeded`` (feasible and verified), ``success_rate``,
    ``errors``, and the median and 90th percentile of ``makespan`` (s, successful tasks) and
    ``plan_time`` (s, tasks that planned); NaN where there is nothing to take them of.

    A key listed more than once counts once (its last row). Sets come in natural order
    (agents5 before agents10).
    """
    latest = {_row_key(r): r for r in rows}
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in latest.values():
        groups.setdefault((str(row["set"]), str(row["setting"])), []).append(row)
    out = []
    for (set_name, setting), members in sorted(
        groups.items(), key=lambda kv: (_natural(kv[0][0]), kv[0][1])
    ):
        good = [r for r in members if r["feasible"] and r["verified"]]
        makespans = [float(r["makespan"]) for r in good if r["makespan"] is not None]
        times = [float(r["plan_time_s"]) for r in members if r["plan_time_s"] is not None]
        out.append(
            {
                "set": set_name,
                "setting": setting,
                "tasks": len(members),
                "succeeded": len(good),
                "success_rate": len(good) / len(members),
                "errors": sum(1 for r in members if r["error"]),
                "makespan_median": _quantile(makespans, 0.5),
                "makespan_p90": _quantile(makespans, 0.9),
                "plan_time_median": _quantile(times, 0.5),
                "plan_time_p90": _quantile(times, 0.9),
            }
        )
    return out


def summary_table(summary: Sequence[Mapping[str, Any]], title: str | None = None) -> Any:
    """A rich Table of :func:`summarise_rows` output; the setting column only when it varies.

    Medians and 90th percentiles share a cell (``median / p90``) so the table fits 80 columns.
    """
    from rich.table import Table

    show_setting = len({s["setting"] for s in summary}) > 1
    table = Table(title=title, caption="success: feasible and verified")
    table.add_column("set", overflow="fold")
    if show_setting:
        table.add_column("setting", overflow="fold")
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
        cells += [
            str(s["tasks"]),
            f"{s['success_rate']:.0%} ({s['succeeded']})",
            str(s["errors"]),
            f"{_num(s['makespan_median'])} / {_num(s['makespan_p90'])}",
            f"{_num(s['plan_time_median'])} / {_num(s['plan_time_p90'])}",
        ]
        table.add_row(*cells)
    return table


def plot_summary(
    rows: Sequence[Mapping[str, Any]], axes: Sequence[Any] | None = None
) -> Sequence[Any]:
    """Draw a batch on three matplotlib axes: success rate (bars), makespan and plan time (box
    plots) per set; returns the axes. Without ``axes`` a new 1 x 3 figure is made."""
    from matplotlib.figure import Figure

    summary = summarise_rows(rows)
    latest = {_row_key(r): r for r in rows}.values()
    labels = [
        s["set"] if s["setting"] == DEFAULT_SETTING else f"{s['set']}\n{s['setting']}"
        for s in summary
    ]
    if axes is None:
        fig = Figure(figsize=(max(9.0, 1.2 * len(summary) * 3), 4.5), layout="constrained")
        axes = fig.subplots(1, 3)
    ax_rate, ax_make, ax_time = axes
    positions = list(range(1, len(summary) + 1))
    ax_rate.bar(positions, [100 * s["success_rate"] for s in summary], color="tab:green")
    ax_rate.set_ylim(0, 100)
    ax_rate.set_ylabel("feasible and verified (%)")
    ax_rate.set_title("success rate")

    def values(s: Mapping[str, Any], column: str, only_good: bool) -> list[float]:
        return [
            float(r[column])
            for r in latest
            if r["set"] == s["set"]
            and r["setting"] == s["setting"]
            and r[column] is not None
            and math.isfinite(float(r[column]))
            and (not only_good or (r["feasible"] and r["verified"]))
        ]

    for ax, column, good, label in (
        (ax_make, "makespan", True, "makespan of successful tasks (s)"),
        (ax_time, "plan_time_s", False, "plan time (s)"),
    ):
        data = [values(s, column, good) for s in summary]
        kept = [(p, d) for p, d in zip(positions, data) if d]  # boxplot refuses empty groups
        if kept:
            ax.boxplot([d for _, d in kept], positions=[p for p, _ in kept], widths=0.6)
            ax.ticklabel_format(axis="y", style="plain", useOffset=False)
        ax.set_ylabel(label)
        ax.set_title(label.split(" (")[0].removesuffix(" of successful tasks"))
    for ax in axes:
        ax.set_xticks(positions, labels, rotation=45, ha="right", fontsize="small")
        ax.set_xlim(0.4, len(summary) + 0.6)
    return axes


def save_summary_plot(csv_path: str | os.PathLike[str], png: str | os.PathLike[str]) -> Path:
    """:func:`plot_summary` of a batch CSV, saved as a PNG (atomically); returns the path."""
    from fleetplan.model.result import atomic_path

    rows = read_rows(csv_path)
    if not rows:
        raise BatchError(f"{csv_path}: no rows to plot")
    axes = plot_summary(rows)
    target = Path(png)
    with atomic_path(target) as tmp:
        axes[0].figure.savefig(tmp, dpi=120, format="png")
    return target


# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def _quantile(values: Sequence[float], q: float) -> float:
    finite = sorted(v for v in values if math.isfinite(v))
    if not finite:
        return math.nan
    # Linear interpolation between order statistics (numpy's default method).
    pos = q * (len(finite) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(finite) - 1)
    return finite[lo] + (finite[hi] - finite[lo]) * (pos - lo)


def _num(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.2f}"


def _natural(text: str) -> list[Any]:
    """Sort key that orders embedded numbers by value: agents5 < agents10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def _finite_or_none(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def _one_line(text: str, limit: int = 500) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= limit else line[: limit - 3] + "..."
