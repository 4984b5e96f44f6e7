"""The columns of a batch row, their types, and a row's resume key; shared by the CSV file and
the SQLite database, which hold the same rows.

A row's key is (instance, seed, setting, time_limit_s). Files written before the provenance
columns existed hold only :data:`LEGACY_COLUMNS`; their rows read back with the newer columns
``None`` (unknown), and such a row (no ``fleetplan_version``) stands for its task whatever the
time limit, as every row did then (see :class:`fleetplan.batch.store.StoredRows`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = [
    "COLUMNS",
    "LEGACY_COLUMNS",
    "Key",
    "from_sql",
    "from_text",
    "row_key",
    "sql_type",
    "time_limit_unknown",
    "to_sql",
    "to_text",
]

#: The columns of a file written before fleetplan recorded time limits and provenance.
LEGACY_COLUMNS: tuple[str, ...] = (
    "instance",
    "set",
    "seed",
    "setting",
    "agents",
    "feasible",
    "verified",
    "makespan",
    "sum_of_finish_times",
    "plan_time_s",
    "closest_approach",
    "error",
)
#: Every column, in file order: the older ones first, so a reader by position still finds them.
COLUMNS: tuple[str, ...] = (
    *LEGACY_COLUMNS,
    "time_limit_s",
    "fleetplan_version",
    "kernels_compiled",
    "host",
    "finished_at",
)
_INT = frozenset({"seed", "agents"})
_BOOL = frozenset({"feasible", "verified"})
_OPTIONAL_BOOL = frozenset({"kernels_compiled"})
_FLOAT = frozenset(
    {"makespan", "sum_of_finish_times", "plan_time_s", "closest_approach", "time_limit_s"}
)
#: Text that may be unknown (None); the other text columns are always present ("" at least).
_OPTIONAL_TEXT = frozenset({"fleetplan_version", "host", "finished_at"})

Key = tuple[str, int, str, float | None]  # (instance, seed, setting, time_limit_s)


def row_key(row: Mapping[str, Any]) -> Key:
    """The (instance, seed, setting, time_limit_s) a row belongs to."""
    limit = row.get("time_limit_s")
    return (
        str(row["instance"]),
        int(row["seed"]),
        str(row["setting"]),
        None if limit is None else float(limit),
    )


def time_limit_unknown(row: Mapping[str, Any]) -> bool:
    """True for a row written before fleetplan recorded time limits (no ``fleetplan_version``)."""
    return row.get("fleetplan_version") is None


def to_text(value: Any) -> str:
    """One CSV cell: ``""`` for None, ``true``/``false``, floats by ``repr`` (exact)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return str(value)


def from_text(column: str, text: str) -> Any:
    """One CSV cell with its type back; ``ValueError`` for a cell that is not of its type."""
    if column in _INT:
        return int(text) if text else None
    if column in _BOOL or column in _OPTIONAL_BOOL:
        if column in _OPTIONAL_BOOL and not text:
            return None
        if text not in ("true", "false"):
            raise ValueError(column)
        return text == "true"
    if column in _FLOAT:
        return float(text) if text else None
    if column in _OPTIONAL_TEXT:
        return text or None
    return text


def sql_type(column: str) -> str:
    """The SQLite column type: INTEGER (booleans as 0/1), REAL or TEXT."""
    if column in _INT or column in _BOOL or column in _OPTIONAL_BOOL:
        return "INTEGER"
    return "REAL" if column in _FLOAT else "TEXT"


def to_sql(value: Any) -> Any:
    """One SQLite value: booleans as 0/1, the rest as they are (None is NULL)."""
    return int(value) if isinstance(value, bool) else value


def from_sql(column: str, value: Any) -> Any:
    """One SQLite value with its type back; ``ValueError`` or ``TypeError`` for a value not
    of its type."""
    if value is None:
        if column in _BOOL or column == "seed":
            raise ValueError(column)
        return "" if column in ("instance", "set", "setting", "error") else None
    if column in _INT:
        if not isinstance(value, int):
            raise TypeError(column)
        return value
    if column in _BOOL or column in _OPTIONAL_BOOL:
        if value not in (0, 1):
            raise ValueError(column)
        return bool(value)
    if column in _FLOAT:
        return float(value)
    if not isinstance(value, str):
        raise TypeError(column)
    return value
