"""The layout's rules that neither ruff nor import-linter states: short functions, no private
names across modules, and fleetplan imports at module level only.

The numba kernels are exempt from the length rule (flat loops are the point of them).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src" / "fleetplan"
MAX_LINES = 60
MODULES = sorted(SRC.rglob("*.py"))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_no_function_is_longer_than_sixty_lines() -> None:
    long = [
        f"{p.relative_to(SRC)}:{f.lineno} {f.name} ({f.end_lineno - f.lineno + 1} lines)"
        for p in MODULES
        if p.parent.name != "kernels"
        for f in _functions(_tree(p))
        if f.end_lineno - f.lineno + 1 > MAX_LINES
    ]
    assert not long, "\n".join(long)


def test_no_private_name_is_imported_from_another_module() -> None:
    found = []
    for p in MODULES:
        for node in ast.walk(_tree(p)):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("fleetplan"):
                private = [
                    a.name for a in node.names if a.name.startswith("_") and a.name != "__version__"
                ]
                if private:
                    found.append(f"{p.relative_to(SRC)}:{node.lineno} {node.module} {private}")
    assert not found, "\n".join(found)


def test_fleetplan_imports_sit_at_module_level() -> None:
    inner = []
    for p in MODULES:
        for f in _functions(_tree(p)):
            for node in ast.walk(f):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("fleetplan"):
                    inner.append(f"{p.relative_to(SRC)}:{node.lineno} {node.module}")
                elif isinstance(node, ast.Import):
                    inner += [
                        f"{p.relative_to(SRC)}:{node.lineno} {a.name}"
                        for a in node.names
                        if a.name.startswith("fleetplan")
                    ]
    assert not inner, "\n".join(inner)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_every_module_has_a_docstring(path: Path) -> None:
    assert ast.get_docstring(_tree(path)) or path.stat().st_size == 0, _module_name(path)
