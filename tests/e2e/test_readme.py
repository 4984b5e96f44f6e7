"""The README's walkthrough runs as written: every shell command exits 0, the Python block runs.

The commands run in a scratch folder that links ``examples`` and ``.venv`` from the repository,
so that the README's relative paths work and nothing is written into the repository. The README
stays user documentation: short, every file it names exists, its Layout lists every package.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT

README = ROOT / "README.md"
#: The documents a user reads: the README, the method at length, the benchmark history, the
#: changelog.
DOCUMENTS = (
    README,
    ROOT / "docs" / "method.md",
    ROOT / "docs" / "benchmarks.md",
    ROOT / "CHANGELOG.md",
)
MAX_README_LINES = 300


def _section(title: str) -> str:
    text = README.read_text(encoding="utf-8")
    pattern = rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)"
    match = re.search(pattern, text, flags=re.MULTILINE | re.DOTALL)
    return match.group(1) if match else ""


def _walkthrough() -> str:
    return _section("Walkthrough")


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", _walkthrough(), flags=re.MULTILINE | re.DOTALL)


COMMANDS = [
    line.strip()
    for block in _blocks("sh")
    for line in block.splitlines()
    if line.strip() and not line.strip().startswith("#")
]

#: Walkthrough steps that fail today, by a piece of their text.
KNOWN_FAILURES: dict[str, str] = {}  # walkthrough steps known to fail, with the reason


@pytest.fixture(scope="module")
def walkthrough(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Runs the walkthrough's commands in order, once; maps each command to its outcome."""
    folder = tmp_path_factory.mktemp("walkthrough")
    (folder / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    (folder / ".venv").symlink_to(Path(sys.executable).parents[1], target_is_directory=True)
    env = {**os.environ, "COLUMNS": "200"}
    outcomes = {}
    for command in COMMANDS:
        proc = subprocess.run(
            shlex.split(command),
            cwd=folder,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        outcomes[command] = proc
    return {"folder": folder, "outcomes": outcomes}


def _param(index: int, command: str) -> Any:
    marks = [
        pytest.mark.xfail(strict=True, reason=reason)
        for piece, reason in KNOWN_FAILURES.items()
        if piece in command
    ]
    return pytest.param(command, id=f"{index}-{command.split()[1]}", marks=marks)


def test_readme_has_a_walkthrough() -> None:
    assert COMMANDS, "README.md has no ```sh block under ## Walkthrough"
    assert any(" plan " in c for c in COMMANDS)


@pytest.mark.parametrize("command", [_param(i, c) for i, c in enumerate(COMMANDS)])
def test_walkthrough_command(walkthrough: dict[str, Any], command: str) -> None:
    proc = walkthrough["outcomes"][command]
    assert "Traceback" not in proc.stderr
    assert proc.returncode == 0, f"{command}\n{proc.stderr}"


def test_walkthrough_outputs(walkthrough: dict[str, Any]) -> None:
    """What the README says the walkthrough leaves behind (checked for the steps it lists)."""
    folder = walkthrough["folder"]
    for command in COMMANDS:
        words = shlex.split(command)
        for flag in ("--out", "--csv", "-o"):
            if flag in words and walkthrough["outcomes"][command].returncode == 0:
                target = folder / words[words.index(flag) + 1]
                assert target.exists(), (command, target)
        if "--plots" in words and walkthrough["outcomes"][command].returncode == 0:
            assert list((folder / words[words.index("--plots") + 1]).glob("*.png")), command
        if words[1] == "init" and walkthrough["outcomes"][command].returncode == 0:
            assert (folder / words[2]).exists(), command  # init FILE writes FILE


def test_walkthrough_writes_only_under_out() -> None:
    """Every file the walkthrough writes lands in out/, which `make clean` removes."""
    for command in COMMANDS:
        words = shlex.split(command)
        targets = [
            words[words.index(f) + 1] for f in ("--out", "--csv", "-o", "--plots") if f in words
        ]
        if words[1] == "init":
            targets.append(words[2])
        for target in targets:
            assert Path(target).parts[0] == "out", (command, target)


def test_walkthrough_python_block(tmp_path: Path) -> None:
    """The Python block in a fresh interpreter, as a reader would run it."""
    blocks = _blocks("python")
    assert blocks, "README.md has no ```python block under ## Walkthrough"
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    script = tmp_path / "readme_block.py"
    script.write_text("\n".join(blocks), encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    first = proc.stdout.splitlines()[0].split()  # print(plan.makespan, report.ok)
    assert float(first[0]) <= 2.35 and first[1] == "True", proc.stdout


def test_fleetplan_verify_is_the_function_after_importing_the_submodules() -> None:
    """The README calls ``fleetplan.plan`` and ``fleetplan.verify``: no module shadows them."""
    code = (
        "import importlib, pkgutil\n"
        "import fleetplan.planner, fleetplan.verification as v\n"
        "for m in pkgutil.walk_packages(v.__path__, v.__name__ + '.'):\n"
        "    importlib.import_module(m.name)\n"
        "import fleetplan\n"
        "print(callable(fleetplan.verify) and callable(fleetplan.plan))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.stdout.strip() == "True", proc.stdout + proc.stderr


def test_readme_is_short() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_README_LINES, f"README.md has {len(lines)} lines"


def test_documents_hold_no_lab_journal() -> None:
    """User documents speak of dates and versions, never of the working periods that made them."""
    word = "ses" + "sion"  # in two pieces so that this file passes its own check
    named = [p.name for p in (ROOT / "benchmarks").rglob("*")]
    assert not [n for n in named if word in n.lower()]
    for path in DOCUMENTS:
        if path.exists():
            assert word not in path.read_text(encoding="utf-8").lower(), path.name


def _named_files(text: str) -> set[str]:
    """Repository files a document names: paths under docs/, benchmarks/, examples/, tests/."""
    pattern = r"(?<![\w/.-])((?:docs|benchmarks|examples|tests)/[\w./-]*\w)"
    return set(re.findall(pattern, text))


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.name)
def test_named_files_exist(document: Path) -> None:
    """Every repository path and result file a document names is there (renames kept in step)."""
    if not document.exists():
        pytest.skip(f"{document.name} not written")
    # Fenced blocks are commands (the walkthrough tests run them): the files they name are outputs.
    text = re.sub(
        r"^```.*?^```", "", document.read_text(encoding="utf-8"), flags=re.MULTILINE | re.DOTALL
    )
    missing = [name for name in _named_files(text) if not (ROOT / name).exists()]
    results = ROOT / "benchmarks" / "results"
    for name in re.findall(r"(?<![\w/.-])([\w.-]+\.csv)\b", text):  # bare result file names
        if name != "results.csv" and not (results / name).exists():  # results.csv: a CLI example
            missing.append(name)
    assert not missing, missing


def test_result_files_are_named_by_what_and_when() -> None:
    """``<what>_<YYYY-MM-DD>[_<label>].csv``, as docs/benchmarks.md refers to them."""
    pattern = re.compile(r"^[a-z0-9_]+_\d{4}-\d{2}-\d{2}(_[a-z0-9-]+)?\.csv$")
    names = [p.name for p in (ROOT / "benchmarks" / "results").glob("*.csv")]
    assert names
    assert [n for n in names if not pattern.match(n)] == []


def test_layout_names_every_package() -> None:
    """The README's Layout lists each package under src/fleetplan (and nothing that is not)."""
    package = ROOT / "src" / "fleetplan"
    present = {p.name + "/" for p in package.iterdir() if (p / "__init__.py").exists()}
    present |= {p.name for p in package.glob("*.py") if p.name != "__init__.py"}
    listed = set(re.findall(r"^\| `([\w.]+/?)` \|", _section("Layout"), flags=re.MULTILINE))
    assert listed == present, (sorted(present - listed), sorted(listed - present))


def test_layout_gives_the_enforced_layer_order() -> None:
    """The layer order the README states is the one import-linter checks."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    block = re.search(r"layers = \[(.*?)\]", text, flags=re.DOTALL)
    assert block, "no layers contract in pyproject.toml"
    layers = [
        " | ".join(part.strip().removeprefix("fleetplan.") for part in layer.split("|"))
        for layer in re.findall(r'"([^"]+)"', block.group(1))
    ]
    stated = " ".join(_section("Layout").split())
    assert " > ".join(layers) in stated, " > ".join(layers)
