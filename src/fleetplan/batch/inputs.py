"""What a batch is given: scenario paths and folders, seeds, and settings (planner overrides).

Bad input raises :class:`BatchError` before anything runs; its message is one line naming the
input (``--seeds '4-2': range 4-2 runs backwards``).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from fleetplan.io.clcbs import check_clcbs_options
from fleetplan.model.scenario import PlannerConfig, ScenarioError

__all__ = [
    "CLCBS_PREFIX",
    "DEFAULT_SETTING",
    "SCENARIO_SUFFIXES",
    "BatchError",
    "check_clcbs_setting",
    "check_setting",
    "common_root",
    "expand_paths",
    "natural_key",
    "parse_seeds",
    "parse_setting",
    "setting_string",
]

SCENARIO_SUFFIXES = (".yaml", ".yml", ".json")
DEFAULT_SETTING = "default"
#: How a setting's name spells a CL-CBS conversion option: ``clcbs.clcbs_rule=true``.
CLCBS_PREFIX = "clcbs."


class BatchError(ValueError):
    """Bad batch input (paths, seeds, settings, CSV); ``str()`` is one line naming the input."""


def expand_paths(
    paths: Iterable[str | os.PathLike[str]], *, exclude: str | os.PathLike[str] | None = None
) -> list[Path]:
    """Scenario files from files and folders; folders are searched recursively for
    ``*.yaml``, ``*.yml`` and ``*.json`` (hidden files and folders skipped, sorted naturally).

    Files named directly are taken whatever their suffix; every result is absolute and listed
    once. Anything under ``exclude`` (the results folder) is left out.
    """
    found: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            found.extend(_scenario_files(path))
        elif path.is_file():
            found.append(path)
        elif path.exists():
            raise BatchError(f"{path}: not a file or folder")
        else:
            raise BatchError(f"{path}: no such file or folder")
    skip = Path(exclude).resolve() if exclude is not None else None
    out: list[Path] = []
    seen: set[Path] = set()
    for p in found:
        resolved = p.resolve()
        if resolved in seen or (skip is not None and resolved.is_relative_to(skip)):
            continue
        seen.add(resolved)
        out.append(resolved)
    return out


def common_root(paths: Iterable[str | os.PathLike[str]]) -> Path | None:
    """The folder the paths given on a command line share: a folder given counts as itself, a
    file as its folder; None when they share only the file system's root (or nothing).

    A batch records its instances relative to it (``run_batch(..., root=...)``), so a results
    file moves with its instances: ``batch suite/`` records ``lanes1/one.yaml``.
    """
    folders = [str(p.resolve() if p.is_dir() else p.resolve().parent) for p in map(Path, paths)]
    if not folders:
        return None
    try:
        root = Path(os.path.commonpath(folders))
    except ValueError:  # different drives
        return None
    return None if root == Path(root.anchor) else root


def _scenario_files(folder: Path) -> list[Path]:
    """Scenario files below ``folder``, hidden ones (and those in hidden folders) left out."""
    children = [
        p
        for p in folder.rglob("*")
        if p.suffix.lower() in SCENARIO_SUFFIXES
        and p.is_file()
        and not any(part.startswith(".") for part in p.relative_to(folder).parts)
    ]
    return sorted(children, key=lambda p: natural_key(str(p)))


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-4"`` -> (0, 1, 2, 3, 4); ``"0,3,7-8"`` -> (0, 3, 7, 8); duplicates dropped."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        match = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not match:
            raise BatchError(f"--seeds {text!r}: expected numbers and ranges like 0-4,7")
        lo = int(match.group(1))
        hi = int(match.group(2)) if match.group(2) is not None else lo
        if hi < lo:
            raise BatchError(f"--seeds {text!r}: range {part} runs backwards")
        if hi - lo >= 100_000:
            raise BatchError(f"--seeds {text!r}: range {part} is too long")
        seeds.extend(range(lo, hi + 1))
    return tuple(dict.fromkeys(seeds))


def parse_setting(text: str) -> dict[str, Any]:
    """``"planner.particles=60,planner.method=joint"`` -> ``{"planner.particles": 60, ...}``.

    Values read as null, true/false, integers, finite floats, or else strings. The result is
    checked by :func:`check_setting`.
    """
    setting: dict[str, Any] = {}
    if not str(text).strip() or str(text).strip() == DEFAULT_SETTING:
        return setting
    for item in str(text).split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise BatchError(f"--set {text!r}: expected KEY=VALUE[,KEY=VALUE...], got {item!r}")
        if key in setting:
            raise BatchError(f"--set {text!r}: {key} given twice")
        setting[key] = _parse_value(value.strip())
    return check_setting(setting)


def check_setting(setting: Mapping[str, Any]) -> dict[str, Any]:
    """Refuse unknown keys and invalid values up front; returns a plain dict copy.

    Keys are ``planner.<field>`` of :class:`fleetplan.model.scenario.PlannerConfig`, except
    ``planner.seed`` (the seeds of the batch set it).
    """
    known = sorted(f for f in PlannerConfig.model_fields if f != "seed")
    fields: dict[str, Any] = {}
    for key, value in setting.items():
        group, _, name = str(key).partition(".")
        if key == "planner.seed":
            raise BatchError("--set planner.seed: the seed comes from --seeds")
        if group != "planner" or name not in known:
            raise BatchError(
                f"--set {key}: unknown setting; known: " + ", ".join(f"planner.{k}" for k in known)
            )
        fields[name] = value
    try:
        PlannerConfig(**fields)
    except ScenarioError as exc:
        raise BatchError(f"--set planner.{exc.field}: {exc.reason}") from None
    return dict(setting)


def check_clcbs_setting(options: Mapping[str, Any]) -> dict[str, Any]:
    """CL-CBS conversion options (:func:`fleetplan.io.clcbs.clcbs_conversion`'s keywords)
    checked before anything runs; returns a plain dict copy of those given."""
    try:
        check_clcbs_options(**options)
    except (TypeError, ValueError) as exc:
        raise BatchError(f"CL-CBS option {exc}") from None
    return dict(options)


def setting_string(setting: Mapping[str, Any]) -> str:
    """The canonical text of a setting (sorted keys), or ``"default"`` for no overrides."""
    if not setting:
        return DEFAULT_SETTING
    return ",".join(f"{k}={_value_text(setting[k])}" for k in sorted(setting))


def natural_key(text: str) -> list[Any]:
    """Sort key that orders embedded numbers by value: agents5 < agents10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def _parse_value(text: str) -> Any:
    low = text.lower()
    if low in ("null", "none", "~"):
        return None
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        number = float(text)
    except ValueError:
        return text
    return number if math.isfinite(number) else text


def _value_text(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
