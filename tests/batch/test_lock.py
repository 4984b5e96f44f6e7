"""Tests of fleetplan.batch.lock: one batch per output file; the second is refused at once and
told who holds the lock; a stale lock is taken over; the lock goes whatever ends the batch."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import pytest

from fleetplan.batch import lock as lock_module
from fleetplan.batch.inputs import BatchError
from fleetplan.batch.lock import BatchLock, LockHolder, lock_path, pid_alive, read_holder


def dead_pid() -> int:
    """The pid of a process that has just exited (not reused this soon)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_the_lock_names_its_holder_and_goes_at_the_end(tmp_path: Path) -> None:
    out = tmp_path / "deep" / "results.csv"
    assert lock_path(out) == tmp_path / "deep" / "results.csv.lock"
    before = datetime.now(UTC).replace(microsecond=0)
    with BatchLock(out) as lock:
        held = json.loads(lock.path.read_text(encoding="utf-8"))
        assert held["pid"] == os.getpid() and held["host"] == socket.gethostname()
        since = datetime.fromisoformat(held["since"])
        assert since.utcoffset().total_seconds() == 0 and before <= since <= datetime.now(UTC)
        assert read_holder(lock.path) == lock.holder
    assert not lock_path(out).exists() and not out.exists()  # the lock never makes the output


def test_a_second_writer_is_refused_at_once_with_the_holder_named(tmp_path: Path) -> None:
    out = tmp_path / "results.sqlite"
    with BatchLock(out) as first:
        started = time.monotonic()
        with pytest.raises(BatchError) as info, BatchLock(out):
            pass
        assert time.monotonic() - started < 1.0  # no waiting for the first to finish
        message = str(info.value)
        assert message.startswith(f"{out}: another batch is writing to it: ")
        assert f"pid {os.getpid()} on {socket.gethostname()} since {first.holder.since}" in message
        assert f"lock file {lock_path(out)}" in message
        assert lock_path(out).exists()  # the refused one left the holder's lock alone
    assert not lock_path(out).exists()


def test_a_lock_from_another_host_or_unreadable_is_respected(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    far = LockHolder(pid=dead_pid(), host=socket.gethostname() + "-elsewhere", since="then")
    lock_path(out).write_text(far.text(), encoding="utf-8")
    with pytest.raises(BatchError, match=f"pid {far.pid} on {far.host} since then"):
        BatchLock(out).acquire()
    lock_path(out).write_text("", encoding="utf-8")  # e.g. a disk that filled up
    with pytest.raises(BatchError, match="an unknown process"):
        BatchLock(out).acquire()
    assert lock_path(out).read_text(encoding="utf-8") == ""


def test_a_stale_lock_is_taken_over_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    gone = LockHolder(pid=dead_pid(), host=socket.gethostname(), since="2026-01-01T00:00:00+00:00")
    assert not pid_alive(gone.pid) and pid_alive(os.getpid()) and gone.is_stale()
    lock_path(out).write_text(gone.text(), encoding="utf-8")
    with BatchLock(out) as lock:
        assert read_holder(lock.path) == lock.holder and lock.holder.pid == os.getpid()
    assert f"taking over the stale lock of pid {gone.pid}" in caplog.text
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing set aside is left


def test_the_lock_goes_on_errors_and_ctrl_c(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    for exc in (RuntimeError("a bug"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), BatchLock(out):
            assert lock_path(out).exists()
            raise exc
        assert not lock_path(out).exists()


def test_a_lock_replaced_meanwhile_is_left_to_its_owner(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "r.csv"
    other = LockHolder(pid=os.getpid(), host="somewhere", since="now")
    with BatchLock(out):
        lock_path(out).write_text(other.text(), encoding="utf-8")  # someone deleted and retook it
    assert read_holder(lock_path(out)) == other
    assert "the lock was no longer ours" in caplog.text


def test_a_live_lock_that_replaced_a_stale_one_is_put_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two batches take over one stale lock: the slower must not remove the faster's lock."""
    out = tmp_path / "r.csv"
    gone = LockHolder(pid=dead_pid(), host=socket.gethostname(), since="then")
    faster = LockHolder(pid=os.getpid(), host=socket.gethostname(), since="just now")
    lock_path(out).write_text(gone.text(), encoding="utf-8")
    real = lock_module.read_holder
    calls = []

    def slow_read(path: Path) -> LockHolder | None:
        calls.append(path.name)
        seen = real(path)
        if len(calls) == 1:  # the other batch takes over right after this one looked
            lock_path(out).write_text(faster.text(), encoding="utf-8")
        return seen

    monkeypatch.setattr(lock_module, "read_holder", slow_read)
    with pytest.raises(BatchError, match="pid .* since just now"):
        BatchLock(out).acquire()
    assert real(lock_path(out)) == faster
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv.lock"]
