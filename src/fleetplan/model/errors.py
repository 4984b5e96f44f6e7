"""Scenario errors in one line: pydantic's validation errors phrased as ``field: reason``.

:class:`ScenarioError` itself is defined in :mod:`fleetplan.io.errors` (the reader raises it
too) and re-exported here. Validators call :func:`fail`; :func:`scenario_error` turns the
``ValidationError`` pydantic collects into the one-line error the loaders raise.
"""

from __future__ import annotations

import json
import re
from typing import Any, NoReturn

from pydantic import ValidationError
from pydantic_core import ErrorDetails, PydanticCustomError

from fleetplan.io.errors import ScenarioError

__all__ = ["ScenarioError", "fail", "fmt", "fmt_apart", "scenario_error", "short"]

_PLAIN_KEY = re.compile(r"[A-Za-z0-9_-]{1,40}")

_SIMPLE_REASONS = {
    "missing": "required",
    "extra_forbidden": "unknown key",
    "invalid_key": "keys must be strings",
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "finite_number": "must be a finite number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be a string",
    "string_too_short": "must not be empty",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
    "dict_type": "must be a mapping",
    "tuple_type": "must be a list",
    "list_type": "must be a list",
}

#: pydantic's bound errors: (context key, comparison written in the message).
_BOUND_REASONS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}


def scenario_error(exc: ValidationError, prefix: tuple[str | int, ...] = ()) -> ScenarioError:
    """The first of pydantic's errors in our one-line form, counting the others.

    ``prefix`` is the location of the validated value in the document (``("planner",)``).
    """
    errors = exc.errors(include_url=False, include_input=False)
    if not errors:  # pragma: no cover - pydantic never raises an empty ValidationError
        return ScenarioError("<document>", "invalid")
    first = errors[0]
    ctx = first.get("ctx") or {}
    field = format_loc(prefix + tuple(first["loc"]))
    extra = ctx.get("field")
    if extra:
        field = f"{field}.{extra}" if field else str(extra)
    reason = reason_text(first)
    more = len(errors) - 1 + int(ctx.get("more", 0))
    if more:
        reason += f" (and {more} more problem{'s' if more > 1 else ''})"
    return ScenarioError(field or "<document>", reason)


def format_loc(loc: tuple[str | int, ...]) -> str:
    """``('vehicles', 1, 'limits', 'v_max')`` -> ``vehicles[1].limits.v_max``."""
    out = ""
    previous: str | int | None = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part == "vertices" and previous == "polygon":
            # The file writes ``polygon: [[x, y], ...]``; ``vertices`` is only the model's name.
            pass
        elif _PLAIN_KEY.fullmatch(str(part)):
            out += f".{part}" if out else str(part)
        else:  # an odd key (blank, spaces, dots, very long): quote it so the path stays readable
            out += f"[{json.dumps(short(str(part)))}]"
        previous = part
    return out


def reason_text(err: ErrorDetails) -> str:
    """Short English for one pydantic error."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    if "reason" in ctx:  # our own PydanticCustomError
        return str(ctx["reason"])
    if kind in _SIMPLE_REASONS:
        return _SIMPLE_REASONS[kind]
    if kind in _BOUND_REASONS:
        key, sign = _BOUND_REASONS[kind]
        return f"must be {sign} {fmt(ctx[key])}"
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
        return "must be one of: " + ", ".join(choices)
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length')} entries"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length')} entries"
    message = str(err.get("msg", kind)).removeprefix("Value error, ")
    return message[:1].lower() + message[1:]


def fail(reason: str, field: str | None = None, more: int = 0) -> NoReturn:
    """Raise inside a validator; ``field`` is relative to the validated value's location and
    ``more`` counts further problems found by the same check."""
    ctx: dict[str, Any] = {"reason": reason}
    if field:
        ctx["field"] = field
    if more:
        ctx["more"] = more
    raise PydanticCustomError("scenario", "{reason}", ctx)


def fmt(x: float) -> str:
    """A number for messages: ``10.0`` -> ``10``, ``0.1200000001`` -> ``0.12``."""
    return f"{x:.6g}"


def short(text: str, limit: int = 40) -> str:
    """Keep messages one readable line even when a key or id is a megabyte long."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fmt_apart(a: float, b: float) -> tuple[str, str]:
    """Format two different numbers with enough digits that they do not print the same."""
    for digits in range(3, 18):
        left, right = f"{a:.{digits}g}", f"{b:.{digits}g}"
        if left != right or a == b:
            return left, right
    return repr(a), repr(b)
