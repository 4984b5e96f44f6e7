"""The two errors of unusable documents: a scenario (or its file) and a result file.

:class:`ScenarioError` is raised by whichever layer finds the problem first: reading the file
(:mod:`fleetplan.io.documents`), converting a CL-CBS instance (:mod:`fleetplan.io.clcbs`) or
validating the schema (:mod:`fleetplan.model`). It lives here, below them all, so that every one
of them raises the same class and a caller needs one ``except``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ResultError", "ScenarioError"]


class ScenarioError(ValueError):
    """A scenario (or its file) is unusable; ``str(err)`` is ``"<field>: <reason>"``, one line.

    ``field`` is the path of the offending value in the document (``vehicles[1].limits.v_max``)
    or, for problems with the file itself, the file name. ``ScenarioError("field: reason")``
    with a single argument splits at the first ``": "``.
    """

    def __init__(self, field: str, reason: str | None = None) -> None:
        if reason is None:
            field, sep, reason = field.partition(": ")
            if not sep:
                field, reason = "", field
        # One line, always: messages from YAML or shapely may carry newlines.
        self.field = " ".join(str(field).split())
        self.reason = " ".join(str(reason).split())
        message = f"{self.field}: {self.reason}" if self.field else self.reason
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.field, self.reason))


class ResultError(ValueError):
    """A result file that cannot be read; ``str()`` names the file and what is wrong."""
