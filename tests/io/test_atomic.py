"""Tests of fleetplan.io.atomic's folders: a scratch folder next to the target, and replacing a
folder by rename (old or new, never half)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from fleetplan.io.atomic import replace_directory, scratch_directory


def test_scratch_is_next_to_the_target_and_removed_with_its_contents(tmp_path: Path) -> None:
    target = tmp_path / "deep" / "bag"
    with scratch_directory(target) as scratch:
        assert scratch.parent == target.parent and scratch.is_dir()
        assert scratch.name.startswith(".bag.") and scratch.name.endswith(".tmp")
        (scratch / "inner").mkdir()
        (scratch / "inner" / "file").write_text("x", encoding="utf-8")
    assert not scratch.exists() and list(target.parent.iterdir()) == []
    with pytest.raises(RuntimeError), scratch_directory(target) as scratch:
        raise RuntimeError
    assert list(target.parent.iterdir()) == []


def test_replace_directory_new_and_existing(tmp_path: Path) -> None:
    target = tmp_path / "bag"
    for content in ("first", "second"):
        with scratch_directory(target) as scratch:
            (scratch / "new").mkdir()
            (scratch / "new" / "data").write_text(content, encoding="utf-8")
            replace_directory(scratch / "new", target, scratch / "old")
        assert (target / "data").read_text(encoding="utf-8") == content
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


def test_a_failed_second_rename_puts_the_old_folder_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "bag"
    target.mkdir()
    (target / "data").write_text("old", encoding="utf-8")
    real_replace = os.replace
    calls = []

    def second_fails(src: Path, dst: Path) -> None:
        calls.append((src, dst))
        if len(calls) == 2:
            raise OSError("disk gone")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", second_fails)
    with pytest.raises(OSError, match="disk gone"), scratch_directory(target) as scratch:
        (scratch / "new").mkdir()
        replace_directory(scratch / "new", target, scratch / "old")
    assert (target / "data").read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
