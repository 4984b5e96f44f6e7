"""Where ``fleetplan plan`` puts its result: a file, stdout (``--out -``), or the result JSON
and the samples CSV replaced together (``--out r.json --csv r.csv``).

The pair is replaced by a small two-phase commit, so that a reader never pairs a new JSON with
an old CSV (issue 19, item 12):

1. Both new files are written in full (and fsync'd) to hidden temporaries beside their targets.
   A failure or a kill here leaves both old files untouched.
2. The old files are kept as hard links (copies where links are impossible), then a journal
   ``.<json name>.pair`` listing the renames is written atomically beside the JSON: **the
   commit point**. SIGINT, SIGTERM and SIGHUP are held from here to the end, so only a SIGKILL
   or a crash can stop the renames halfway.
3. Each temporary is renamed onto its target (the CSV first), the journal removed, then the
   old copies.

So: when :func:`write_pair` returns, both files are new; when it raises, both are old (a rename
that fails is undone from the kept copies). A process killed before the journal exists leaves
both old (and perhaps a hidden temporary); one killed after it may leave one file renamed and
one not, but the journal says the pair is committed, and :func:`finish_pending` (run by every
``fleetplan`` command before it reads or writes that result) completes the renames first, so
every reader going through ``fleetplan`` sees both new.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fleetplan.cli.errors import InputError
from fleetplan.io.atomic import atomic_write_text
from fleetplan.io.export import write_csv
from fleetplan.io.results import json_text
from fleetplan.model.result import Plan

__all__ = [
    "STDOUT",
    "Move",
    "commit_move",
    "finish_pending",
    "journal_path",
    "result_text",
    "signals_held",
    "write_pair",
    "write_result",
]

#: ``--out -``: the result goes to stdout.
STDOUT = "-"

#: What :func:`signals_held` holds: the signals a user or a service manager sends to stop us.
HELD_SIGNALS = {signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM)}


@dataclass(frozen=True)
class Move:
    """One file of a pair: the finished temporary, its target, and where the old target is
    kept while the pair is replaced (``keep``; nothing is kept when there is no old target)."""

    tmp: Path
    target: Path
    keep: Path

    @classmethod
    def beside(cls, target: str | os.PathLike[str], token: str) -> Move:
        """Hidden names next to ``target`` that end in its whole name (``.json.gz`` stays)."""
        t = Path(target).absolute()
        return cls(t.with_name(f".{token}.new.{t.name}"), t, t.with_name(f".{token}.old.{t.name}"))

    def to_list(self) -> list[str]:
        return [str(self.tmp), str(self.target), str(self.keep)]


def result_text(result: Plan) -> str:
    """The result document as compact standard JSON (no NaN or Infinity), one line; a large
    plan's samples packed as :meth:`Plan.to_json` packs them (``samples="auto"``)."""
    return json_text(result.to_dict(samples="auto")) + "\n"


def write_result(result: Plan, out: str, csv: str | None) -> str:
    """Write the result to ``out`` (a file, or stdout for ``-``) and the samples to ``csv`` if
    given (as a pair with a file ``out``, see the module docstring); returns where the result
    went, for the ``wrote ...`` line."""
    if out == STDOUT:
        if csv is not None:
            write_csv(result, csv)
        sys.stdout.write(result_text(result))
        sys.stdout.flush()
        return "the result to stdout"
    if csv is None:
        finish_pending(out)
        return str(result.to_json(out))
    write_pair(result, out, csv)
    return str(Path(out))


def journal_path(json_path: str | os.PathLike[str]) -> Path:
    """The journal of a pair being replaced, beside its JSON."""
    p = Path(json_path)
    return p.with_name(f".{p.name}.pair")


def write_pair(result: Plan, json_path: str, csv_path: str) -> None:
    """Replace ``json_path`` and ``csv_path`` by the result's JSON and CSV, both or neither
    (see the module docstring for the exact guarantee)."""
    finish_pending(json_path)
    token = secrets.token_hex(4)
    moves = [Move.beside(csv_path, token), Move.beside(json_path, token)]
    journal = journal_path(moves[1].target)
    done: list[Move] = []
    try:
        result.to_json(moves[1].tmp)
        write_csv(result, moves[0].tmp)
        with signals_held():
            for m in moves:
                _keep_old(m)
            atomic_write_text(journal, json.dumps({"moves": [m.to_list() for m in moves]}))
            _sync_folders(moves)
            for m in moves:
                commit_move(m)
                done.append(m)
            _sync_folders(moves)
            journal.unlink()
    except BaseException:
        _undo(done)
        journal.unlink(missing_ok=True)
        raise
    finally:
        for m in moves:
            m.tmp.unlink(missing_ok=True)
            m.keep.unlink(missing_ok=True)


def commit_move(move: Move) -> None:
    """Rename one finished temporary onto its target (one atomic rename)."""
    os.replace(move.tmp, move.target)


def _keep_old(move: Move) -> None:
    """Keep the old target (if any) under ``move.keep``, so a failed pair can be put back."""
    if not move.target.exists():
        return
    try:
        os.link(move.target, move.keep)
    except OSError:  # a file system without hard links
        shutil.copy2(move.target, move.keep)


def _undo(done: list[Move]) -> None:
    """Put back the old targets of the renames made (in reverse order); a target that did not
    exist before is removed again."""
    for m in reversed(done):
        if m.keep.exists():
            os.replace(m.keep, m.target)
        else:
            m.target.unlink(missing_ok=True)


def _sync_folders(moves: list[Move]) -> None:
    """fsync the folders of the targets: the journal and the renames survive a power cut in
    the order they were made."""
    for folder in {m.target.parent for m in moves}:
        try:
            fd = os.open(folder, os.O_RDONLY)
        except OSError:
            continue
        try:
            os.fsync(fd)
        except OSError:
            pass
        finally:
            os.close(fd)


def finish_pending(json_path: str | os.PathLike[str]) -> bool:
    """Complete a pair whose writer was killed after its commit point (its journal is still
    there): rename the temporaries that remain, then drop the old copies and the journal.
    Returns whether there was one. Rolling forward is always possible: the temporaries were
    complete before the journal was written."""
    journal = journal_path(json_path)
    try:
        moves = [Move(*map(Path, m)) for m in _read_journal(journal)]
    except FileNotFoundError:
        return False
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{journal}: not a fleetplan pair journal ({exc}); remove it") from None
    with signals_held():
        for m in moves:
            if m.tmp.exists():
                commit_move(m)
        _sync_folders(moves)
        journal.unlink(missing_ok=True)
        for m in moves:
            m.keep.unlink(missing_ok=True)
    return True


def _read_journal(journal: Path) -> list[Any]:
    moves = json.loads(journal.read_text(encoding="utf-8"))["moves"]
    if not all(isinstance(m, list) and len(m) == 3 for m in moves):
        raise ValueError("each move must be [temporary, target, old copy]")
    return list(moves)


@contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP (they are delivered when the block ends): a few renames
    must not be cut in two by a Ctrl-C. Does nothing where signal masks do not exist."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
