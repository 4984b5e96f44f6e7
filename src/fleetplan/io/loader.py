"""The one loader of scenario documents: a file or a parsed mapping, whatever its format, becomes
a document in the fleetplan scenario schema, ready for the model to validate.

Two formats are read: fleetplan's own scenario schema (:mod:`fleetplan.model.scenario`), and
CL-CBS benchmark instances (top-level ``agents`` and ``map``, no ``vehicles``), which are
converted by :func:`fleetplan.io.clcbs.clcbs_conversion`. The dispatch happens here and nowhere
else; the model sees only fleetplan documents.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from fleetplan.io.clcbs import (
    Adjustment,
    Conversion,
    clcbs_conversion,
    in_instance_terms,
    is_clcbs,
)
from fleetplan.io.documents import load_document, source_name, type_name
from fleetplan.io.errors import ScenarioError

__all__ = ["ScenarioDocument", "read_scenario_document", "scenario_document"]


@dataclass(frozen=True)
class ScenarioDocument:
    """A mapping in the fleetplan scenario schema (not yet validated) and where it came from.

    ``source`` names it in messages about the document as a whole (a file name, ``<text>``,
    ``<document>``); ``clcbs`` says it was converted from a CL-CBS instance, whose vehicle ``i``
    is the instance's agent ``i``; ``base_dir`` is the folder relative paths in it (a ``map:``)
    start from: the file's folder, or None for the current directory. ``adjustments`` are the
    obstacles the conversion shrank (:class:`~fleetplan.io.clcbs.Adjustment`), which the
    model hands on as ``Scenario.adjustments``.
    """

    data: Mapping[str, Any]
    source: str
    clcbs: bool = False
    base_dir: Path | None = field(default=None, compare=False)  # where, not what
    adjustments: tuple[Adjustment, ...] = ()

    def restate(self, err: ScenarioError) -> ScenarioError:
        """``err`` (found while validating ``data``) in the words of the original document."""
        return in_instance_terms(err) if self.clcbs else err


def read_scenario_document(path: str | os.PathLike[str], **clcbs_options: Any) -> ScenarioDocument:
    """Read a YAML/JSON scenario file; a CL-CBS instance is converted with ``clcbs_options``
    (:func:`~fleetplan.io.clcbs.clcbs_conversion`'s keywords) and named after the file's stem."""
    data = load_document(path)
    stem = Path(path).stem or "clcbs"
    document = scenario_document(data, source_name(path), stem=stem, **clcbs_options)
    return replace(document, base_dir=Path(os.path.abspath(path)).parent)


def scenario_document(
    data: Any, source: str = "<document>", *, stem: str | None = None, **clcbs_options: Any
) -> ScenarioDocument:
    """Dispatch on a parsed document: a fleetplan scenario is passed on as it is, a CL-CBS
    instance is converted (named ``clcbs_options["name"]``, else ``stem``, else after its size).

    ``clcbs_options`` given for a document that is not a CL-CBS instance raise
    :class:`ScenarioError` (they would silently do nothing); a bad option value raises
    ``ValueError`` (``TypeError`` for ``allow_reverse``), as :func:`clcbs_conversion` does.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(source, f"top level must be a mapping, got {type_name(data)}")
    if _is_ros_map(data):
        raise ScenarioError(
            source,
            "this is a ROS map YAML (image, resolution, origin), not a scenario: "
            "name it in a scenario as map: <file>",
        )
    if not is_clcbs(data):
        if clcbs_options:
            given = ", ".join(sorted(clcbs_options))
            raise ScenarioError(source, f"not a CL-CBS instance, so {given} cannot apply")
        return ScenarioDocument(data, source)
    options = dict(clcbs_options)
    if stem is not None:
        options.setdefault("name", stem)
    converted = _convert(data, source, options, bool(clcbs_options))
    return ScenarioDocument(
        converted.document, source, clcbs=True, adjustments=converted.adjustments
    )


def _is_ros_map(data: Mapping[str, Any]) -> bool:
    """A map_server / Nav2 map YAML: its required keys, and nothing of a scenario."""
    return {"image", "resolution", "origin"} <= data.keys() and "vehicles" not in data


def _convert(
    data: Mapping[str, Any], source: str, options: dict[str, Any], options_given: bool
) -> Conversion:
    try:
        return clcbs_conversion(data, **options)
    except ScenarioError:
        raise
    except Exception as exc:
        if options_given and isinstance(exc, (TypeError, ValueError)):
            raise  # a bad keyword value: the caller's mistake, reported in its own words
        # A bug in the converter; still keep the promise of a single error type.
        raise ScenarioError(
            source, f"cannot convert CL-CBS instance ({type(exc).__name__}: {exc})"
        ) from exc
