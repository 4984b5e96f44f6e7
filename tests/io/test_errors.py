"""Tests of fleetplan.io.errors: the one-line ScenarioError and its two forms."""

from __future__ import annotations

import pickle

import pytest

from fleetplan.io.errors import ResultError, ScenarioError
from fleetplan.model import scenario as schema


def test_scenario_error_forms() -> None:
    err = ScenarioError("vehicles[1].limits.v_max", "must be > 0")
    assert (err.field, err.reason, str(err)) == (
        "vehicles[1].limits.v_max",
        "must be > 0",
        "vehicles[1].limits.v_max: must be > 0",
    )
    single = ScenarioError("s.yaml: invalid YAML: bad: very bad")
    assert (single.field, single.reason) == ("s.yaml", "invalid YAML: bad: very bad")
    bare = ScenarioError("no colon here")
    assert (bare.field, bare.reason, str(bare)) == ("", "no colon here", "no colon here")
    again = pickle.loads(pickle.dumps(err))
    assert type(again) is ScenarioError and (again.field, again.reason) == (err.field, err.reason)


@pytest.mark.parametrize("text", ["two\nlines", "tab\there", "  padded  ", "a\r\n\r\nb"])
def test_messages_are_always_one_line(text: str) -> None:
    err = ScenarioError(f"field\n{text}", text)
    assert "\n" not in str(err) and "\r" not in str(err) and "\t" not in str(err)
    assert str(err) == f"{err.field}: {err.reason}"
    assert err.reason == " ".join(text.split())


def test_one_class_for_every_layer() -> None:
    # The reader, the CL-CBS converter and the schema raise the same class: one except clause.
    assert schema.ScenarioError is ScenarioError
    assert issubclass(ScenarioError, ValueError) and issubclass(ResultError, ValueError)
