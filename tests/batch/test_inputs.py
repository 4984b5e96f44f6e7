"""Tests of fleetplan.batch.inputs: paths, seeds and settings, refused up front when bad."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleetplan.batch.inputs import (
    BatchError,
    check_setting,
    common_root,
    expand_paths,
    natural_key,
    parse_seeds,
    parse_setting,
    setting_string,
)


def test_parse_seeds_and_settings() -> None:
    assert parse_seeds("0-4") == (0, 1, 2, 3, 4)
    assert parse_seeds("3, 0-1,3") == (3, 0, 1)
    for bad in ("", "a", "4-2", "-1", "1.5", "0-100000"):
        with pytest.raises(BatchError, match="--seeds"):
            parse_seeds(bad)
    setting = parse_setting("planner.particles=60,planner.method=joint,planner.time_limit=null")
    assert setting == {
        "planner.particles": 60,
        "planner.method": "joint",
        "planner.time_limit": None,
    }
    assert setting_string(setting) == (
        "planner.method=joint,planner.particles=60,planner.time_limit=null"
    )
    assert parse_setting("default") == {} and setting_string({}) == "default"
    assert parse_setting("planner.c0=0.5") == {"planner.c0": 0.5}


def test_values_keep_their_types_through_the_canonical_string() -> None:
    setting = parse_setting("planner.c1=1e0,planner.timing=off,planner.particles=12")
    assert setting == {"planner.c1": 1.0, "planner.timing": "off", "planner.particles": 12}
    assert type(setting["planner.particles"]) is int
    assert parse_setting(setting_string(setting)) == setting
    assert setting_string({"planner.x": True}) == "planner.x=true"
    # inf is not a finite number: read as text, and then refused as a value.
    with pytest.raises(BatchError, match="--set planner.c0: must be a number"):
        parse_setting("planner.c0=inf")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("planner.bogus=1", "--set planner.bogus: unknown setting; known: planner.c0"),
        ("particles=60", "--set particles: unknown setting"),
        ("limits.v_max=2", "--set limits.v_max: unknown setting"),
        ("planner.seed=3", "--set planner.seed: the seed comes from --seeds"),
        ("planner.particles=1", "--set planner.particles: must be >= 2"),
        ("planner.particles=many", "--set planner.particles: must be an integer"),
        ("planner.method=fast", "--set planner.method: must be one of: auto, joint, prioritized"),
        ("planner.particles", "expected KEY=VALUE"),
        ("planner.c0=1,planner.c0=2", "planner.c0 given twice"),
    ],
)
def test_bad_settings_are_refused_up_front(text: str, message: str) -> None:
    with pytest.raises(BatchError) as info:
        parse_setting(text)
    assert message in str(info.value)


def test_check_setting_copies() -> None:
    given = {"planner.particles": 9}
    checked = check_setting(given)
    assert checked == given and checked is not given


def test_paths_natural_order_hidden_and_excluded(tmp_path: Path) -> None:
    root = tmp_path / "suite"
    for rel in ("agents10/a.yaml", "agents5/b.yml", "agents5/c.JSON", ".hidden/x.yaml"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text("name: x")
    (root / "agents5" / "notes.txt").write_text("not a scenario")
    (root / "results").mkdir()
    (root / "results" / "r.json").write_text("{}")
    found = expand_paths([root, root / "agents5" / "notes.txt"], exclude=root / "results")
    rel = [p.relative_to(root).as_posix() for p in found]
    # Natural order (agents5 before agents10); a file named directly is taken as it is.
    assert rel == ["agents5/b.yml", "agents5/c.JSON", "agents10/a.yaml", "agents5/notes.txt"]
    assert all(p.is_absolute() for p in found)
    assert expand_paths([root / "agents5", root / "agents5" / "b.yml"]) == found[:2]  # once
    assert len(expand_paths([root / ".hidden"])) == 1  # hidden only below the folders given
    with pytest.raises(BatchError, match="no such file or folder"):
        expand_paths([tmp_path / "missing"])


def test_natural_key() -> None:
    names = ["agents10", "agents5", "agents5b", "agents20", "map"]
    assert sorted(names, key=natural_key) == ["agents5", "agents5b", "agents10", "agents20", "map"]


def test_common_root_of_the_paths_given(tmp_path: Path) -> None:
    (tmp_path / "m" / "a5").mkdir(parents=True)
    (tmp_path / "m" / "a10").mkdir()
    scenario = tmp_path / "m" / "a10" / "x.yaml"
    scenario.write_text("name: x")
    assert common_root([tmp_path / "m"]) == (tmp_path / "m").resolve()  # a folder: itself
    assert common_root([scenario]) == (tmp_path / "m" / "a10").resolve()  # a file: its folder
    assert common_root([tmp_path / "m" / "a5", scenario]) == (tmp_path / "m").resolve()
    assert common_root([tmp_path / "m", "/"]) is None  # only the file system's root in common
    assert common_root([]) is None
