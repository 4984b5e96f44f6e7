"""Atomic writes: readers see the old file or the complete new one, never half of it."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "replace_directory",
    "scratch_directory",
]


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path next to ``path`` to write to; renamed onto ``path`` on success.

    Readers see the old file or the complete new one, never half of it; on any failure (an
    exception, Ctrl-C) the temporary file is removed and an existing ``path`` is left as it was.
    The temporary name keeps the suffix (ffmpeg and matplotlib pick the format from it).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=target.suffix or ".tmp", dir=target.parent
    )
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results and figures are ordinary files
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_path`); returns the path."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`); returns the path."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


@contextmanager
def scratch_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A fresh, empty folder next to ``path``, removed afterwards with whatever is left in it.

    Next to the target, so on the same file system: what is built in it reaches ``path`` by one
    rename (:func:`os.replace` or :func:`replace_directory`), never by a copy that could stop
    halfway. For outputs that are folders, or files a library insists on creating itself.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    try:
        yield scratch
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def replace_directory(source: Path, target: Path, trash: Path) -> None:
    """Rename the folder ``source`` onto ``target``; an existing ``target`` folder is first
    renamed to ``trash`` (a path in a :func:`scratch_directory`, which later removes it).

    A folder cannot be swapped by one rename as a file can, so there is an instant with no
    ``target`` at all, but never one with a half-written one; if the second rename fails the
    old folder is put back.
    """
    if not target.is_dir():
        os.replace(source, target)
        return
    os.replace(target, trash)
    try:
        os.replace(source, target)
    except BaseException:
        os.replace(trash, target)
        raise
