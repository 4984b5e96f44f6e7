"""The Dask driver: run every task of a batch not yet in its output (a CSV file or an SQLite
database, see :mod:`~fleetplan.batch.store`), stream rows there as they finish, holding the
output's lock (see :mod:`~fleetplan.batch.lock`) all the while.

Tasks run on a ``distributed.LocalCluster`` (one single-threaded worker process per core by
default) or on an existing scheduler. Dask is an optional dependency (``fleetplan[dask]``),
imported only when a batch actually runs. At most as many tasks are submitted as there are
worker threads, so a submitted task starts at once and its run time can be watched: a task still
running ``3 x time_limit + 30 s`` after submission is abandoned as ``timeout`` (and, on a cluster
this module started, its worker process is restarted so the runaway thread stops).
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fleetplan.batch.columns import Key
from fleetplan.batch.inputs import BatchError
from fleetplan.batch.lock import BatchLock
from fleetplan.batch.progress import ProgressBar
from fleetplan.batch.store import RowStore, StoredRows, open_store
from fleetplan.batch.tasks import Task, failed_row, make_tasks, run_task

log = logging.getLogger(__name__)

__all__ = ["TIMEOUT_FACTOR", "TIMEOUT_GRACE_S", "default_timeout", "run_batch"]

TIMEOUT_FACTOR = 3.0
TIMEOUT_GRACE_S = 30.0
WORKER_WAIT_S = 60.0  # how long an external scheduler may have no workers before we give up
POLL_S = 1.0  # longest wait between checks for timeouts, new workers and Ctrl-C

#: Tasks on the cluster: future -> (task, deadline on the monotonic clock, s).
Running = dict[Any, tuple[Task, float]]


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
    root: str | os.PathLike[str] | None = None,
    clcbs_options: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Run every (instance, seed, setting) not yet in ``out_csv``; returns the rows of all the
    batch's tasks (those already stored, read back, and the new ones), in task order.

    ``out_csv`` is a CSV file, or an SQLite database when its suffix is ``.sqlite``,
    ``.sqlite3`` or ``.db``. ``settings`` are mappings ``{"planner.particles": 60}`` or strings
    ``"planner.particles=60,planner.method=joint"``. ``workers`` (default ``os.cpu_count()``)
    sizes a local cluster of single-threaded processes; ``scheduler`` (``tcp://host:port``)
    uses a running cluster instead. ``time_limit`` (s) is passed to the planner and is part of
    each row's key. ``task_timeout`` (s) abandons a task running that long (default
    ``3 x time limit + 30 s`` when a time limit is known, else never). ``root`` (a folder
    holding every instance) makes rows record instances relative to it, so the output can be
    moved with them. ``progress`` shows a bar when stdout is a terminal. ``clcbs_options``
    (:func:`fleetplan.io.clcbs.clcbs_conversion`'s keywords) convert every CL-CBS instance; they
    are part of each row's setting (``clcbs.clcbs_rule=true``), and a fleetplan scenario given
    with them fails its row, as ``fleetplan plan`` refuses it.

    Bad input raises :class:`BatchError` before anything runs, and so does an output that
    another batch is writing (its lock names that process).
    """
    _check_cluster_options(workers, scheduler, task_timeout)
    tasks = make_tasks(
        paths,
        seeds=seeds,
        settings=settings,
        time_limit=time_limit,
        results_dir=results_dir,
        root=root,
        clcbs_options=clcbs_options,
    )
    out = Path(out_csv)
    if out.is_dir():
        raise BatchError(f"--out {out}: is a folder, expected a CSV or SQLite file")
    new_rows: dict[Key, dict[str, Any]] = {}
    with BatchLock(out), open_store(out) as sink:
        stored = StoredRows(sink.rows)
        todo = [t for t in tasks if stored.find(*t.keys) is None]
        _say_kept(out, tasks, todo, stored)
        if todo:
            distributed_module()  # a clear error before any cluster starts
            with Connection(workers, scheduler) as (client, owned):
                _run_on(client, owned, todo, sink, new_rows, progress, task_timeout)
    rows = [new_rows.get(t.key) or stored.find(*t.keys) for t in tasks]
    return [dict(r) for r in rows if r is not None]


def _say_kept(out: Path, tasks: list[Task], todo: list[Task], stored: StoredRows) -> None:
    """Log the tasks kept from an earlier run; warn of those kept without a known time limit."""
    if len(todo) == len(tasks):
        return
    log.info(
        "%d of %d tasks already in %s are kept, not run again (delete their rows, or use "
        "another --out, to run them again); running %d",
        len(tasks) - len(todo),
        len(tasks),
        out,
        len(todo),
    )
    unknown = sum(
        1 for t in tasks if all(k not in stored.by_key for k in t.keys) and stored.find(*t.keys)
    )
    if unknown:
        log.warning(
            "%d rows of %s were written by an older fleetplan, which recorded no time limit; "
            "they are kept for this batch's time limit (%s) too (delete them to run again)",
            unknown,
            out,
            "the scenarios' own" if tasks[0].time_limit is None else f"{tasks[0].time_limit:g} s",
        )


def _check_cluster_options(
    workers: int | None, scheduler: str | None, task_timeout: float | None
) -> None:
    if workers is not None and scheduler is not None:
        raise BatchError("--workers and --scheduler exclude each other")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise BatchError(f"--workers: must be a whole number >= 1, got {workers!r}")
    if task_timeout is not None and not task_timeout > 0:
        raise BatchError(f"task_timeout: must be > 0 s, got {task_timeout!r}")


def distributed_module() -> Any:
    """Dask's ``distributed``, or a :class:`BatchError` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise BatchError(
            f"batch runs need Dask's distributed scheduler ({exc}); install it with "
            "pip install 'fleetplan[dask]'"
        ) from None
    return distributed


class Connection:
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
            distributed = distributed_module()
            if self.scheduler is not None:
                return self._join(distributed), False
            return self._start(distributed), True
        except BaseException:
            self.__exit__()
            raise

    def _join(self, distributed: Any) -> Any:
        """A client of the running scheduler, once it has a worker."""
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
        return self.client

    def _start(self, distributed: Any) -> Any:
        """A client of a new local cluster of single-threaded worker processes."""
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
        return self.client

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
    sink: RowStore,
    rows: dict[Key, dict[str, Any]],
    progress: bool,
    task_timeout: float | None,
) -> None:
    """Submit ``todo`` at most one per worker thread, stream rows to ``sink`` as they finish."""
    distributed = distributed_module()
    queue = list(reversed(todo))  # pop() from the end keeps task order
    running: Running = {}
    with ProgressBar(len(todo), progress) as bar:

        def record(task: Task, row: dict[str, Any]) -> None:
            rows[task.key] = row
            sink.write(row)  # flushed or committed: a kill loses no finished row
            bar.advance(bool(row["error"]))

        while queue or running:
            _submit(client, queue, running, task_timeout)
            for task, row in _finished(distributed, running):
                record(task, row)
            for task in _expired(client, running, owned):
                record(task, failed_row(task, "timeout"))


def _submit(client: Any, queue: list[Task], running: Running, task_timeout: float | None) -> None:
    """Fill every free worker thread from the end of ``queue``."""
    capacity = max(1, sum(client.nthreads().values()))
    while queue and len(running) < capacity:
        task = queue.pop()
        # run_task is looked up here, at submission, so a patched one is the one that runs.
        future = client.submit(run_task, task, pure=False, key=_task_key(task))
        limit = task_timeout if task_timeout is not None else default_timeout(task)
        running[future] = (task, time.monotonic() + limit if limit is not None else math.inf)


def _finished(distributed: Any, running: Running) -> list[tuple[Task, dict[str, Any]]]:
    """Wait for the first task to finish (at most until the soonest deadline or the poll
    period); the finished tasks with their rows, taken out of ``running``."""
    soonest = min(deadline for _, deadline in running.values())
    wait_s = max(0.0, min(POLL_S, soonest - time.monotonic()))
    try:
        done, _ = distributed.wait(list(running), timeout=wait_s, return_when="FIRST_COMPLETED")
    except TimeoutError:
        done = set()
    out = []
    for future in done:
        task, _ = running.pop(future)
        try:
            row = future.result()
        except Exception as exc:  # noqa: BLE001 - the worker died, the task was lost, ...
            row = failed_row(task, f"{type(exc).__name__}: {exc}")
        out.append((task, row))
    return out


def _expired(client: Any, running: Running, owned: bool) -> list[Task]:
    """Abandon every task past its deadline; the abandoned tasks, taken out of ``running``."""
    now = time.monotonic()
    expired = []
    for future, (task, deadline) in list(running.items()):
        if now > deadline:
            running.pop(future)
            abandon(client, future, owned)
            log.warning(
                "%s seed %d (%s): timed out, abandoned", task.instance, task.seed, task.setting
            )
            expired.append(task)
    return expired


def default_timeout(task: Task) -> float | None:
    """``3 x time limit + 30 s`` when the task's time limit is known, else None (never)."""
    limit = task.known_time_limit
    return None if limit is None else TIMEOUT_FACTOR * limit + TIMEOUT_GRACE_S


def _task_key(task: Task) -> str:
    digest = hashlib.sha1(repr(task.key).encode("utf-8")).hexdigest()[:12]
    return f"fleetplan-{Path(task.instance).stem}-{digest}-{time.monotonic_ns()}"


def abandon(client: Any, future: Any, owned: bool) -> None:
    """Cancel a runaway task; restart its worker process when the cluster is ours.

    Cancelling only forgets the future: the thread keeps computing. On our own cluster the
    worker process is restarted (its nanny starts a fresh one); on someone else's we leave the
    workers alone.
    """
    worker = None
    if owned:
        try:
            worker = client.run_on_scheduler(processing_on, key=future.key)
        except Exception:  # noqa: BLE001 - the task may have finished meanwhile
            worker = None
    future.cancel()
    if worker is not None:
        try:
            client.restart_workers([worker], timeout=60, raise_for_error=False)
        except Exception as exc:  # noqa: BLE001 - best effort; the row is recorded anyway
            log.warning("could not restart worker %s: %s", worker, exc)


def processing_on(dask_scheduler: Any, key: str) -> str | None:
    """(Runs on the scheduler.) The address of the worker running task ``key``, if any."""
    state = dask_scheduler.tasks.get(key)
    worker = getattr(state, "processing_on", None)
    return None if worker is None else worker.address
