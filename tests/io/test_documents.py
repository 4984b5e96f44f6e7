"""Tests of fleetplan.io.documents and fleetplan.io.atomic: safe YAML/JSON reading, the size
limit, one-line errors naming the file, and atomic writes that never leave half a file."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml

from fleetplan.io.atomic import atomic_path, atomic_write_text
from fleetplan.io.documents import (
    MAX_DOCUMENT_BYTES,
    load_document,
    parse_document,
    source_name,
    type_name,
)
from fleetplan.io.errors import ScenarioError
from fleetplan.model.scenario import Scenario


def _file_error(path: Path | str) -> ScenarioError:
    """The reader's error for ``path``; the public loader raises the very same message."""
    with pytest.raises(ScenarioError) as info:
        load_document(path)
    with pytest.raises(ScenarioError) as public:
        Scenario.from_file(path)
    assert str(public.value) == str(info.value)
    assert "\n" not in str(info.value)
    return info.value


def test_file_problems(tmp_path: Path) -> None:
    missing = tmp_path / "missing.yaml"
    err = _file_error(missing)
    assert err.field == str(missing) and err.reason == "no such file"

    assert "directory" in _file_error(tmp_path).reason

    big = tmp_path / "big.yaml"
    with big.open("wb") as fh:  # sparse: no 21 MB actually written
        fh.truncate(21 * 1024 * 1024)
    assert "larger than 20 MB" in _file_error(big).reason

    latin1 = tmp_path / "latin1.yaml"
    latin1.write_bytes("name: Gr\u00fcn\n".encode("latin-1"))
    assert _file_error(latin1).reason == "not valid UTF-8 text"

    broken = tmp_path / "broken.yaml"
    broken.write_text("name: x\nlimits: {v_max: 2\nvehicles: []\n")
    reason = _file_error(broken).reason
    assert reason.startswith("invalid YAML at line 3, column 9"), reason

    tabs = tmp_path / "tabs.yaml"
    tabs.write_text("name: x\nlimits:\n\tv_max: 2\n")
    assert "line 3" in _file_error(tabs).reason

    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 20000 + "]" * 20000)
    assert "nesting too deep" in _file_error(deep).reason

    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    assert _file_error(top).reason == "top level must be a mapping, got a list"

    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    assert _file_error(empty).reason == "empty document"

    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(bytes(range(256)) * 4)
    assert _file_error(garbage).field == str(garbage)

    control = tmp_path / "control.yaml"
    control.write_text("name: \x07bell\n")
    assert _file_error(control).reason.startswith("invalid YAML")

    twice = tmp_path / "two-docs.yaml"
    twice.write_text("name: a\n---\nname: b\n")
    assert _file_error(twice).reason.startswith("invalid YAML")

    bad_date = tmp_path / "date.yaml"
    bad_date.write_text("name: 2024-13-45\n")
    assert _file_error(bad_date).reason.startswith("invalid YAML")

    unsafe = tmp_path / "unsafe.yaml"
    unsafe.write_text("name: !!python/object/apply:os.system ['true']\n")
    assert _file_error(unsafe).reason.startswith("invalid YAML")

    assert _file_error(str(tmp_path / "nul\x00.yaml")).reason.startswith("cannot read file")
    with pytest.raises(ScenarioError):
        load_document(42)  # type: ignore[arg-type]


def test_text_problems() -> None:
    with pytest.raises(ScenarioError, match=r"^<text>: invalid YAML at line \d+, column \d+: "):
        parse_document("name: [")
    with pytest.raises(ScenarioError, match=r"^<text>: must be a str"):
        parse_document(b"name: x")  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match=r"^<text>: empty document$"):
        parse_document("")
    with pytest.raises(ScenarioError, match=r"^<text>: top level must be a mapping, got a list$"):
        parse_document("[1, 2]")


def test_json_and_yaml_read_the_same(tmp_path: Path) -> None:
    doc = {"name": "x", "n": [1, 2.5, -3e-3], "flag": True, "none": None, "text": "a: b"}
    (tmp_path / "d.json").write_text(json.dumps(doc), encoding="utf-8")
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    assert load_document(tmp_path / "d.json") == doc == load_document(str(tmp_path / "d.yaml"))
    # A byte-order mark, and JSON's surrogate-pair escapes (which YAML itself refuses).
    (tmp_path / "bom.yaml").write_bytes(b"\xef\xbb\xbfname: x\n")
    assert load_document(tmp_path / "bom.yaml") == {"name": "x"}
    assert parse_document(json.dumps({"name": "\U0001f680"})) == {"name": "\U0001f680"}


def test_exponent_floats_are_floats_and_constants_are_refused() -> None:
    # YAML 1.1 reads 1e-3 (no dot) as a string; JSON writers emit it. Both forms are numbers.
    data = parse_document("a: 1e-3\nb: 2E+2\nc: 1.5e1\nd: 1e\n")
    assert data == {"a": 1e-3, "b": 200.0, "c": 15.0, "d": "1e"}
    assert type(data["b"]) is float
    # NaN is not JSON: the text goes on to YAML, which reads it as a plain string.
    assert parse_document('{"a": NaN}') == {"a": "NaN"}


def test_no_arbitrary_objects_are_built(tmp_path: Path) -> None:
    marker = tmp_path / "touched"
    text = f"name: !!python/object/apply:os.system ['touch {marker}']\n"
    with pytest.raises(ScenarioError, match=r"^<text>: invalid YAML"):
        parse_document(text)
    assert not marker.exists()


def test_size_limit_on_text_and_files(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"^<text>: longer than 20 MB$"):
        parse_document(" " * (MAX_DOCUMENT_BYTES + 1))
    at_limit = tmp_path / "limit.yaml"
    at_limit.write_bytes(b"name: x\n" + b" " * (MAX_DOCUMENT_BYTES - 8))
    assert at_limit.stat().st_size == MAX_DOCUMENT_BYTES
    assert load_document(at_limit) == {"name": "x"}  # exactly the limit: read
    with at_limit.open("ab") as fh:
        fh.write(b" ")
    reason = _file_error(at_limit).reason
    assert reason == f"file is larger than 20 MB ({MAX_DOCUMENT_BYTES + 1} bytes)"


def test_names_in_messages() -> None:
    assert source_name("a/b.yaml") == "a/b.yaml" and source_name(Path("c.json")) == "c.json"
    assert source_name(b"x.yaml") == "x.yaml"
    words = [type_name(v) for v in (None, [1], (1,), "s", True, 1, 1.5, {"a": 1})]
    assert words == [
        "null",
        "a list",
        "a list",
        "a string",
        "a boolean",
        "a number",
        "a number",
        "dict",
    ]


# --------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------


def _siblings(path: Path) -> list[str]:
    return sorted(p.name for p in path.parent.iterdir())


def test_atomic_write_creates_folders_and_an_ordinary_file(tmp_path: Path) -> None:
    target = tmp_path / "new" / "deeper" / "out.json"
    assert atomic_write_text(target, "{}\n") == target
    assert target.read_text(encoding="utf-8") == "{}\n"
    # mkstemp makes a private file; results and figures are ordinary ones (chmod, not umask).
    assert target.stat().st_mode & 0o777 == 0o644
    assert _siblings(target) == ["out.json"]  # no temporary file left next to it


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "plan.json"
    target.write_text("old", encoding="utf-8")
    with pytest.raises(RuntimeError, match="disk on fire"), atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp.suffix == ".json"  # ffmpeg picks by suffix
        tmp.write_text("half of the new", encoding="utf-8")
        raise RuntimeError("disk on fire")
    assert target.read_text(encoding="utf-8") == "old"
    assert _siblings(target) == ["plan.json"]


def test_an_interrupted_write_is_cleaned_up_too(tmp_path: Path) -> None:
    target = tmp_path / "anim.mp4"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_bytes(b"\x00" * 100)
        raise KeyboardInterrupt
    assert not target.exists() and _siblings(target) == []


def test_a_failed_rename_keeps_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "r.csv"
    target.write_text("old", encoding="utf-8")

    def refuse(src: object, dst: object) -> None:
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(PermissionError):
        atomic_write_text(target, "new")
    assert target.read_text(encoding="utf-8") == "old" and _siblings(target) == ["r.csv"]


def test_readers_see_old_or_new_never_half(tmp_path: Path) -> None:
    """While the new text is being written, the target still holds the complete old text."""
    target = tmp_path / "big.txt"
    old, new = "a" * 100_000, "b" * 200_000
    atomic_write_text(target, old)
    with atomic_path(target) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(new[:1000])
            fh.flush()
            assert target.read_text(encoding="utf-8") == old
            fh.write(new[1000:])
        assert target.read_text(encoding="utf-8") == old
    assert target.read_text(encoding="utf-8") == new
