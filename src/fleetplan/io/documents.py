"""Reading YAML and JSON documents safely: size limits, no arbitrary objects, one-line errors.

Every problem with a file or its text raises one :class:`~fleetplan.io.errors.ScenarioError`
whose field is the file name (``<text>`` for text given directly), e.g. ``s.yaml: invalid YAML
at line 3, column 9: ...``. What the mapping must hold is the model's business, not this
module's.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from fleetplan.io.errors import ScenarioError

__all__ = [
    "MAX_DOCUMENT_BYTES",
    "load_document",
    "parse_document",
    "source_name",
    "type_name",
]

MAX_DOCUMENT_BYTES = 20 * 1024 * 1024  # 20 MB: far above any real scenario, bounds memory and time


class SafeLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """``yaml.safe_load`` plus YAML 1.2 exponent floats (``1e-3``), which JSON writers emit.

    libyaml (CSafeLoader) also caps nesting depth, so deep documents fail cleanly instead of
    exhausting the stack; the pure-Python fallback raises RecursionError, which we convert.
    """


SafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_document(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and parse a YAML/JSON file into a mapping; every I/O or parse problem raises
    :class:`ScenarioError` whose field is the file name."""
    if not isinstance(path, (str, os.PathLike)):
        raise ScenarioError("<file>", f"path must be a str or os.PathLike, got {type_name(path)}")
    source = source_name(path)
    raw = _read_bytes(Path(path), source)
    if len(raw) > MAX_DOCUMENT_BYTES:
        raise ScenarioError(source, _too_large(len(raw)))
    if b"\x00" in raw:
        raise ScenarioError(source, "binary data, not YAML or JSON text (contains NUL bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError(source, "not valid UTF-8 text") from None
    return parse_document(text, source)


def _read_bytes(file: Path, source: str) -> bytes:
    """The file's bytes, at most one more than the limit (to notice a file that grew meanwhile)."""
    try:
        info = file.stat()
        if stat.S_ISDIR(info.st_mode):
            raise ScenarioError(source, "is a directory, not a scenario file")
        if not stat.S_ISREG(info.st_mode):
            raise ScenarioError(source, "is not a regular file")
        if info.st_size > MAX_DOCUMENT_BYTES:
            raise ScenarioError(source, _too_large(info.st_size))
        with file.open("rb") as fh:
            return fh.read(MAX_DOCUMENT_BYTES + 1)
    except ScenarioError:
        raise
    except FileNotFoundError:
        raise ScenarioError(source, "no such file") from None
    except (OSError, ValueError) as exc:  # permissions, a NUL in the path, ...
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ScenarioError(source, f"cannot read file: {reason}") from None


def parse_document(text: str, source: str = "<text>") -> dict[str, Any]:
    """Parse YAML or JSON ``text`` into a mapping; ``source`` names it in error messages."""
    if not isinstance(text, str):
        raise ScenarioError(source, f"must be a str, got {type(text).__name__}")
    if len(text) > MAX_DOCUMENT_BYTES:
        raise ScenarioError(source, f"longer than {MAX_DOCUMENT_BYTES // 2**20} MB")
    data = _parse_yaml(text, source)
    if data is None:
        raise ScenarioError(source, "empty document")
    if not isinstance(data, dict):
        raise ScenarioError(source, f"top level must be a mapping, got {type_name(data)}")
    return data


def _parse_yaml(text: str, source: str) -> Any:
    if text.lstrip().startswith("{"):
        # JSON is YAML, except that YAML rejects JSON's UTF-16 surrogate-pair escapes
        # ("\ud83d\ude80", what json.dumps writes for an emoji): JSON goes to json first.
        try:
            return json.loads(text, parse_constant=_reject_constant)
        except (ValueError, RecursionError):
            pass  # not strict JSON: let YAML read it and report
    try:
        return yaml.load(text, Loader=SafeLoader)  # a SafeLoader: no arbitrary objects
    except yaml.MarkedYAMLError as exc:
        raise ScenarioError(source, _marked_reason(exc)) from None
    except yaml.reader.ReaderError as exc:
        raise ScenarioError(
            source, f"invalid YAML at character {exc.position}: {exc.reason}"
        ) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, f"invalid YAML: {exc}") from None
    except RecursionError:
        raise ScenarioError(source, "YAML nesting too deep") from None
    except Exception as exc:  # e.g. a date 2024-13-45 or an int with 10^5 digits
        raise ScenarioError(source, f"invalid YAML: {exc}") from exc


def _marked_reason(exc: yaml.MarkedYAMLError) -> str:
    """What went wrong and where (1-based line and column)."""
    mark = exc.problem_mark or exc.context_mark
    what = " ".join(p for p in (exc.problem, exc.context) if p) or "syntax error"
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    if "nesting depth" in what:
        return f"YAML nesting too deep{where}"
    return f"invalid YAML{where}: {what}"


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a finite number")


def source_name(path: str | os.PathLike[str]) -> str:
    """How error messages name the file at ``path``."""
    try:
        return os.fsdecode(path)
    except (TypeError, ValueError):
        return "<file>"


def _too_large(size: int) -> str:
    return f"file is larger than {MAX_DOCUMENT_BYTES // 2**20} MB ({size} bytes)"


def type_name(value: Any) -> str:
    """What a parsed YAML value is, in the words of the file (``null``, ``a list``, ...)."""
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    return type(value).__name__
