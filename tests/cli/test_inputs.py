"""Output paths checked before any work (:func:`fleetplan.cli.inputs.check_writable`)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from fleetplan.cli.errors import InputError
from fleetplan.cli.inputs import check_writable, same_file


def test_writable_paths_pass(tmp_path: Path) -> None:
    check_writable(str(tmp_path / "r.json"), "--out")
    check_writable(str(tmp_path / "new" / "deeper" / "r.json"), "--out")  # folders are made
    check_writable(str(tmp_path / "figs"), "--plots", directory=True)
    check_writable(str(tmp_path), "--plots", directory=True)
    assert list(tmp_path.iterdir()) == []  # checking writes nothing


@pytest.mark.parametrize(
    ("make", "directory", "reason"),
    [
        (lambda p: str(p / "a\x00b"), False, "NUL character"),
        (lambda p: str(p), False, "is a directory, expected a file path"),
        (lambda p: str(p / "afile"), True, "is a file, expected a directory"),
        (lambda p: str(p / "afile" / "r.json"), False, "is not a directory"),
    ],
)
def test_unwritable_paths_name_the_option(tmp_path: Path, make, directory: bool, reason: str):
    (tmp_path / "afile").write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match=f"^--opt .*{reason}"):
        check_writable(make(tmp_path), "--opt", directory=directory)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_read_only_folder_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(InputError, match="permission denied"):
            check_writable(str(folder / "r.json"), "--out")
    finally:
        folder.chmod(0o700)


def test_same_file_resolves_paths(tmp_path: Path) -> None:
    assert same_file(str(tmp_path / "a.json"), str(tmp_path / "sub" / ".." / "a.json"))
    assert not same_file(str(tmp_path / "a.json"), str(tmp_path / "b.json"))
