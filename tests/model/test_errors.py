"""Tests of fleetplan.model.errors: pydantic's errors as ``field: reason`` lines."""

from __future__ import annotations

import json

import pytest

from fleetplan.model.errors import fmt, fmt_apart, format_loc, short
from fleetplan.model.scenario import Limits, PlannerConfig, Scenario, ScenarioError


@pytest.mark.parametrize(
    ("loc", "text"),
    [
        (("vehicles", 1, "limits", "v_max"), "vehicles[1].limits.v_max"),
        (("obstacles", 0, "polygon", "vertices", 2), "obstacles[0].polygon[2]"),
        (("planner", "seed"), "planner.seed"),
        ((3,), "[3]"),
        (("vehicles", 0, "my key"), 'vehicles[0]["my key"]'),
        (("a.b",), '["a.b"]'),
        ((), ""),
    ],
)
def test_locations_read_like_the_file(loc: tuple[str | int, ...], text: str) -> None:
    assert format_loc(loc) == text


def test_long_keys_are_shortened_and_quoted() -> None:
    key = "k" * 1000
    text = format_loc(("vehicles", 0, key))
    assert text == f"vehicles[0][{json.dumps(short(key))}]"
    assert len(short(key)) == 40 and short(key).endswith("...") and short("abc") == "abc"


def test_numbers_in_messages() -> None:
    assert fmt(10.0) == "10" and fmt(0.1200000001) == "0.12" and fmt(1e-7) == "1e-07"
    # Two numbers that round to the same text get digits until they differ.
    left, right = fmt_apart(0.3799999999, 0.38)
    assert left != right and float(left) < float(right)
    assert fmt_apart(0.12, 0.38) == ("0.12", "0.38")
    assert fmt_apart(2.0, 2.0) == ("2", "2")


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Limits(v_max=0, a_t_max=1, a_r_max=1), "v_max: must be > 0"),
        (lambda: PlannerConfig(particles=1), "particles: must be >= 2"),
        (lambda: PlannerConfig(velocity_clamp=1.5), "velocity_clamp: must be <= 1"),
        (lambda: PlannerConfig(method="fast"), "method: must be one of: auto, joint, prioritized"),
        (lambda: PlannerConfig(seed="1"), "seed: must be an integer"),
        (lambda: Limits(v_max=1, a_t_max=1), "a_r_max: required"),
        (lambda: Limits(v_max=1, a_t_max=1, a_r_max=1, top=2), "top: unknown key"),
    ],
)
def test_pydantic_errors_in_plain_words(build, message: str) -> None:
    with pytest.raises(ScenarioError) as info:
        build()
    assert str(info.value) == message


def test_further_problems_are_counted_once() -> None:
    with pytest.raises(ScenarioError) as info:
        Limits(v_max=0, a_t_max=-1, a_r_max="x")
    assert str(info.value) == "v_max: must be > 0 (and 2 more problems)"
    with pytest.raises(ScenarioError) as info:
        Limits(v_max=0, a_t_max=-1, a_r_max=1)
    assert str(info.value) == "v_max: must be > 0 (and 1 more problem)"


def test_a_cross_field_check_counts_all_its_findings() -> None:
    # Three vehicles on one spot: two duplicate starts are found by the separation check, and
    # both goals of the later vehicles too; the first named is vehicles[1].start.
    vehicles = [
        {"id": f"v{k}", "start": [0, 0, 0], "goal": [5, 5 * k, 0], "radius": 0.5} for k in range(3)
    ]
    doc = {"name": "pile", "limits": {"v_max": 1, "a_t_max": 1, "a_r_max": 1}, "vehicles": vehicles}
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "vehicles[1].start"
    assert info.value.reason.endswith("(and 2 more problems)")  # pairs (1,0), (2,0), (2,1)
