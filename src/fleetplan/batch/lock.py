"""One batch per output file: a lock file beside it (``results.csv.lock``) while a batch runs.

The lock file is created atomically (``O_CREAT | O_EXCL``: of two batches starting at once,
exactly one creates it) and holds the owner's pid, host and start time as JSON. A second batch
on the same output fails at once with a :class:`~fleetplan.batch.inputs.BatchError` naming the
holder. The lock is removed when the batch ends, also on an error or Ctrl-C. A lock left by a
process that is gone (same host, no such pid) is stale: it is taken over with a warning. A lock
from another host cannot be checked and is always respected.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import time
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Self

from fleetplan.batch.inputs import BatchError

log = logging.getLogger(__name__)

__all__ = ["BatchLock", "LockHolder", "lock_path", "pid_alive"]

_READ_TRIES = 5  # a lock read empty may be one being written this instant: look again
_READ_PAUSE_S = 0.05
_TAKE_TRIES = 3


@dataclass(frozen=True)
class LockHolder:
    """Who holds a lock: process id, host name, and since when (UTC, ISO 8601)."""

    pid: int
    host: str
    since: str

    @classmethod
    def this_process(cls) -> LockHolder:
        since = datetime.now(UTC).isoformat(timespec="seconds")
        return cls(pid=os.getpid(), host=socket.gethostname(), since=since)

    def text(self) -> str:
        return json.dumps(asdict(self)) + "\n"

    def describe(self) -> str:
        return f"pid {self.pid} on {self.host} since {self.since}"

    def is_stale(self) -> bool:
        """True when the holder ran on this host and its process is gone."""
        return self.host == socket.gethostname() and not pid_alive(self.pid)


def lock_path(out: str | os.PathLike[str]) -> Path:
    """The lock file of an output file: its name with ``.lock`` added."""
    target = Path(out)
    return target.with_name(target.name + ".lock")


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this host (True when that cannot be told)."""
    if pid <= 0 or os.name == "nt":  # on Windows os.kill would end the process, not probe it
        return pid > 0
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. PermissionError: it exists, under another user
        return True
    return True


class BatchLock:
    """The lock of one output file, held inside ``with`` (see the module docstring)."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.out = Path(out)
        self.path = lock_path(out)
        self.holder: LockHolder | None = None

    def __enter__(self) -> Self:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def acquire(self) -> None:
        """Take the lock, or raise :class:`BatchError` naming the process that holds it."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        mine = LockHolder.this_process()
        for _ in range(_TAKE_TRIES):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                other = read_holder(self.path)
                if other is None or not other.is_stale():
                    raise BatchError(self._busy(other)) from None
                log.warning(
                    "%s: taking over the stale lock of %s (that process is gone)",
                    self.path,
                    other.describe(),
                )
                _take_over(self.path, other)
                continue
            try:
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(mine.text())
            except BaseException:  # Ctrl-C or a full disk: leave no empty lock behind
                self.path.unlink(missing_ok=True)
                raise
            self.holder = mine
            return
        raise BatchError(self._busy(read_holder(self.path)))

    def _busy(self, other: LockHolder | None) -> str:
        who = other.describe() if other is not None else "an unknown process (unreadable lock)"
        return (
            f"{self.out}: another batch is writing to it: {who} (lock file {self.path}; "
            "delete it if that batch is no longer running)"
        )

    def release(self) -> None:
        """Remove the lock file if it is still ours."""
        if self.holder is None:
            return
        try:
            if read_holder(self.path) == self.holder:
                self.path.unlink()
            else:
                log.warning("%s: the lock was no longer ours; left it", self.path)
        except FileNotFoundError:
            log.warning("%s: the lock file had gone", self.path)
        finally:
            self.holder = None


def read_holder(path: Path) -> LockHolder | None:
    """The holder named in a lock file; None when it cannot be read as one.

    ``FileNotFoundError`` when there is no lock file.
    """
    for attempt in range(_READ_TRIES):
        text = path.read_text(encoding="utf-8", errors="replace")
        try:
            data = json.loads(text)
            return LockHolder(
                pid=int(data["pid"]), host=str(data["host"]), since=str(data["since"])
            )
        except (ValueError, TypeError, KeyError):
            if attempt + 1 < _READ_TRIES:
                time.sleep(_READ_PAUSE_S)
    return None


def _take_over(path: Path, stale: LockHolder) -> None:
    """Remove a stale lock, unless another batch replaced it meanwhile.

    The lock is first renamed aside (one atomic step, so two batches taking over at once
    cannot both remove it); if what was moved is not the stale lock read before, it is a live
    one and is put back.
    """
    aside = path.with_name(f"{path.name}.{os.getpid()}.stale")
    try:
        os.replace(path, aside)
    except FileNotFoundError:
        return  # another batch removed it first
    try:
        moved = read_holder(aside)
        if moved != stale:
            try:
                os.link(aside, path)  # put the live lock back, unless a newer one is there
            except FileExistsError:
                pass
    finally:
        aside.unlink(missing_ok=True)
