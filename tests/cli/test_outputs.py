"""The result JSON and the samples CSV replaced as a pair (:mod:`fleetplan.cli.outputs`): a
failure or a kill between the two renames leaves both old or both new, never a mix."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
from cli.cli_checks import ENV, assert_verified, no_stray_files

from fleetplan.cli import outputs
from fleetplan.io.export import plan_csv
from fleetplan.model.result import load_result


def old_pair(folder: Path) -> tuple[Path, Path]:
    out, csv = folder / "r.json", folder / "r.csv"
    out.write_text('{"old": "json"}', encoding="utf-8")
    csv.write_text("old,csv\n", encoding="utf-8")
    return out, csv


def is_old(out: Path, csv: Path) -> bool:
    return (out.read_text(encoding="utf-8"), csv.read_text(encoding="utf-8")) == (
        '{"old": "json"}',
        "old,csv\n",
    )


def is_new_pair(out: Path, csv: Path) -> bool:
    """Both new, and of one plan: the CSV is exactly the CSV of the JSON's plan."""
    return plan_csv(load_result(out)) == csv.read_text(encoding="utf-8")


def test_the_pair_is_written_together(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    out, csv = old_pair(tmp_path)
    res = run_cli("plan", tiny_scenario_file, "--out", out, "--csv", csv)
    assert res.code == 0, res.err
    assert is_new_pair(out, csv)
    assert assert_verified(tiny_scenario_file, out).ok
    no_stray_files(tmp_path, {"tiny.yaml", "r.json", "r.csv"})


@pytest.mark.parametrize("fail_at", [1, 2])
def test_a_failed_rename_leaves_both_old(
    tiny_scenario_file: Path,
    run_cli: Any,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    fail_at: int,
) -> None:
    """The first rename (the CSV) or the second (the JSON) fails: the CSV already renamed is
    put back, so the pair is the old one, with no temporary, copy or journal left."""
    out, csv = old_pair(tmp_path)
    real = outputs.commit_move
    calls = []

    def failing(move: outputs.Move) -> None:
        calls.append(move.target.name)
        if len(calls) == fail_at:
            raise PermissionError(13, "Permission denied", str(move.target))
        real(move)

    monkeypatch.setattr(outputs, "commit_move", failing)
    res = run_cli("plan", tiny_scenario_file, "--out", out, "--csv", csv)
    assert res.code == 2 and "Permission denied" in res.err
    assert calls == ["r.csv", "r.json"][:fail_at]
    assert is_old(out, csv)
    no_stray_files(tmp_path, {"tiny.yaml", "r.json", "r.csv"})


def test_a_pair_without_old_files_is_removed_on_failure(
    tiny_scenario_file: Path, run_cli: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = outputs.commit_move

    def second_fails(move: outputs.Move) -> None:
        if move.target.name == "r.json":
            raise OSError(28, "No space left on device", str(move.target))
        real(move)

    monkeypatch.setattr(outputs, "commit_move", second_fails)
    res = run_cli(
        "plan", tiny_scenario_file, "--out", tmp_path / "r.json", "--csv", tmp_path / "r.csv"
    )
    assert res.code == 2
    no_stray_files(tmp_path, {"tiny.yaml"})  # neither: the CSV renamed first was taken back


KILLED_BETWEEN_RENAMES = """
import os, sys
from fleetplan.cli import outputs
from fleetplan.cli.app import main

real = outputs.commit_move

def commit_then_die(move):
    real(move)
    if move.target.name == "r.csv":
        os._exit(137)  # as SIGKILL: no cleanup, no finally

outputs.commit_move = commit_then_die
sys.exit(main(sys.argv[1:]))
"""


def test_a_kill_between_the_renames_is_completed_by_the_next_command(
    tiny_scenario_file: Path, tmp_path: Path, run_cli: Any
) -> None:
    out, csv = old_pair(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(KILLED_BETWEEN_RENAMES)]
        + ["plan", str(tiny_scenario_file), "--out", str(out), "--csv", str(csv), "-q"],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 137, proc.stderr
    # Killed after the commit point: the CSV is new, the JSON still old, the journal says so.
    journal = outputs.journal_path(out)
    assert json.loads(journal.read_text(encoding="utf-8"))["moves"]
    assert out.read_text(encoding="utf-8") == '{"old": "json"}'
    # The next command that reads the result finishes the pair first: both new, one plan.
    res = run_cli("verify", tiny_scenario_file, out)
    assert res.code == 0, res.err
    assert is_new_pair(out, csv)
    no_stray_files(tmp_path, {"tiny.yaml", "r.json", "r.csv"})


def test_finish_pending_without_a_journal_does_nothing(tmp_path: Path) -> None:
    out, csv = old_pair(tmp_path)
    assert outputs.finish_pending(out) is False
    assert is_old(out, csv)


def test_a_damaged_journal_is_bad_input(tmp_path: Path) -> None:
    from fleetplan.cli.errors import InputError

    out, _ = old_pair(tmp_path)
    outputs.journal_path(out).write_text("{", encoding="utf-8")
    with pytest.raises(InputError, match="pair journal"):
        outputs.finish_pending(out)
