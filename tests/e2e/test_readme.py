"""The README's walkthrough runs as written: every shell command exits 0, the Python block runs.

The commands run in a scratch folder that links ``examples`` and ``.venv`` from the repository,
so that the README's relative paths work and nothing is written into the repository.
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


def _walkthrough() -> str:
    text = README.read_text(encoding="utf-8")
    match = re.search(r"^## Walkthrough\n(.*?)(?=^## )", text, flags=re.MULTILINE | re.DOTALL)
    return match.group(1) if match else ""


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


def test_fleetplan_verify_is_the_function_after_importing_the_submodule() -> None:
    code = (
        "import fleetplan.verification.judge\nimport fleetplan\nprint(callable(fleetplan.verify))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.stdout.strip() == "True", proc.stdout + proc.stderr
