"""Compact result files: packed sample columns (fleetplan.io.compact) and gzip (.json.gz).

A planned, verified plan written packed and compressed reads back equal to the stated
precision, verifies exactly as before, and is smaller; every malformed packed column is a
one-line error naming it; a /1 file still loads, gzipped too.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

import fleetplan
from fleetplan.io.compact import MAX_EXACT_INT, pack_column, pack_grid, unpack_column
from fleetplan.io.results import GZIP_MAGIC, read_json, write_json
from fleetplan.model import result as result_module
from fleetplan.model.result import (
    SAMPLE_DECIMALS,
    SAMPLE_FIELDS,
    Plan,
    ResultError,
    load_result,
    time_decimals,
)
from fleetplan.model.scenario import Scenario
from fleetplan.model.schemas import schema

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "results"


@pytest.fixture(scope="module")
def planned() -> tuple[Scenario, Plan]:
    """The tiny two-lane scene planned at the default dt, and verified."""
    from conftest import TINY_YAML

    sc = Scenario.from_text(TINY_YAML)
    plan = fleetplan.plan(sc, seed=0)
    assert plan.feasible and fleetplan.verify(sc, plan).ok
    return sc, plan


# -- columns -----------------------------------------------------------------------------------
@pytest.mark.parametrize("decimals", [0, 3, 6, 10, 15])
def test_a_packed_column_reads_back_as_its_rounded_values(decimals: int) -> None:
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.normal(0.0, 0.01, 500)) + 0.3
    if decimals == 15:
        x /= 100.0  # |x| 10^15 must stay below 2^53
    packed = pack_column(x, decimals)
    assert isinstance(packed, dict) and packed["decimals"] == decimals
    assert all(isinstance(q, int) for q in packed["delta"])
    back = unpack_column(json.loads(json.dumps(packed)), "x")
    # The very doubles round(x, d) names: the nearest to each decimal, within half a unit.
    assert np.array_equal(back, np.rint(x * 10.0**decimals) / 10.0**decimals)
    assert np.max(np.abs(back - x)) <= 0.5 * 10.0**-decimals * (1 + 1e-9) + 1e-16 * np.max(abs(x))
    assert [repr(float(v)) for v in back[:3]] == [repr(round(float(v), decimals)) for v in x[:3]]
    # Packing what was read back changes nothing.
    assert pack_column(back, decimals) == packed


def test_a_column_at_rest_costs_one_character_a_sample() -> None:
    packed = pack_column(np.full(1000, 12.345678901234), 10)
    assert packed == {"decimals": 10, "delta": [123456789012] + [0] * 999}


def test_columns_that_would_not_be_exact_stay_exact_lists() -> None:
    huge = np.array([1.0, MAX_EXACT_INT / 1e10 * 1.01])
    assert pack_column(huge, 10) == huge.tolist()
    assert pack_column(np.array([0.0, math.nan]), 3)[1] != pack_column(np.zeros(2), 3)
    with pytest.raises(ValueError, match="decimals"):
        pack_column(np.zeros(3), 16)


def test_a_linspace_grid_is_three_numbers_and_rebuilt_bit_for_bit() -> None:
    t = np.linspace(0.0, 72.22021193206072, 7224)
    grid = pack_grid(t)
    assert grid == {"start": 0.0, "stop": 72.22021193206072, "count": 7224}
    assert np.array_equal(unpack_column(grid, "t"), t)
    uneven = t.copy()
    uneven[5] += 1e-12
    assert pack_grid(uneven) is None and pack_grid(t[:1]) is None


def test_time_decimals_keep_the_grid_far_inside_the_verifiers_1e_9() -> None:
    for dt in (0.01, 0.0513, 0.0001, 1.0):
        t = np.arange(0.0, 50.0, dt) * (1 + 1e-13)  # not a linspace: packed as steps
        back = unpack_column(pack_column(t, time_decimals(t)), "t")
        assert np.max(np.abs(np.diff(back) - np.diff(t))) / dt < 1e-10


@pytest.mark.parametrize(
    ("column", "message"),
    [
        ({"decimals": 3, "delta": [1, 2.5]}, "samples.x.delta: expected a list of whole numbers"),
        ({"decimals": 3, "delta": [2**70]}, "samples.x.delta"),
        ({"decimals": 3, "delta": [[1], [2]]}, "samples.x.delta"),
        ({"decimals": 3, "delta": [2**52, 2**52, 2**52]}, "reaches 2^53"),
        ({"decimals": 3, "delta": "123"}, "samples.x.delta"),
        ({"decimals": 16, "delta": [1]}, "samples.x.decimals: expected 0 to 15"),
        ({"decimals": 2.0, "delta": [1]}, "samples.x.decimals: expected a whole number"),
        ({"start": 0, "stop": 1, "count": -1}, "samples.x.count"),
        ({"start": "0", "stop": 1, "count": 3}, "samples.x.start"),
        ({"decimals": 3}, "got the keys"),
    ],
)
def test_a_malformed_packed_column_is_an_error_naming_it(column: object, message: str) -> None:
    with pytest.raises((ValueError, TypeError), match=message.replace("^", r"\^")):
        unpack_column(column, "samples.x")


# -- a planned plan, packed and compressed -------------------------------------------------------
def test_a_planned_plan_packed_and_gzipped_verifies_as_before(
    planned: tuple[Scenario, Plan], tmp_path: Path
) -> None:
    sc, plan = planned
    exact = plan.to_json(tmp_path / "exact.json", samples="exact")
    packed = plan.to_json(tmp_path / "packed.json", samples="packed")
    gz = plan.to_json(tmp_path / "packed.json.gz", samples="packed")
    exact_gz = plan.to_json(tmp_path / "exact.json.gz", samples="exact")
    sizes = {p.name: p.stat().st_size for p in (exact, packed, gz, exact_gz)}
    assert sizes["packed.json"] < 0.45 * sizes["exact.json"], sizes
    assert sizes["packed.json.gz"] < 0.5 * sizes["packed.json"], sizes
    assert sizes["exact.json.gz"] < 0.6 * sizes["exact.json"], sizes
    assert gz.read_bytes()[:2] == exact_gz.read_bytes()[:2] == GZIP_MAGIC
    before = fleetplan.verify(sc, plan)
    for path in (packed, gz, exact_gz):
        back = load_result(path)
        _assert_equal_to_the_precision(plan, back, exact=path == exact_gz)
        after = fleetplan.verify(sc, back)
        assert after.ok == before.ok is True
        _assert_same_checks(before, after)
    # Written packed, the samples are short integer steps, and t is its grid.
    document = json.loads(packed.read_text(encoding="utf-8"))
    columns = document["vehicles"][0]["samples"]
    assert columns["t"] == {
        "start": 0.0,
        "stop": plan.makespan,
        "count": len(plan.vehicles[0].samples.t),
    }
    assert {name: columns[name]["decimals"] for name in SAMPLE_DECIMALS} == SAMPLE_DECIMALS
    # The very same document whichever the container.
    assert read_json(gz) == document


def _assert_equal_to_the_precision(plan: Plan, back: Plan, exact: bool) -> None:
    assert back.makespan == plan.makespan and back.dt == plan.dt
    for mine, theirs in zip(plan.vehicles, back.vehicles, strict=True):
        assert theirs.id == mine.id and theirs.finish_time == mine.finish_time
        assert np.array_equal(theirs.segments, mine.segments)
        for name in SAMPLE_FIELDS:
            a, b = getattr(mine.samples, name), getattr(theirs.samples, name)
            if exact or name == "t":
                assert np.array_equal(a, b), name
            else:
                unit = 10.0 ** -SAMPLE_DECIMALS[name]
                assert np.max(np.abs(a - b)) <= 0.5 * unit * (1 + 1e-6), name


def _assert_same_checks(before: object, after: object) -> None:
    """The same checks with the same verdicts, their worst values moved by rounding only."""
    old = {(c.name, c.vehicle): c for c in before.checks}  # type: ignore[attr-defined]
    new = {(c.name, c.vehicle): c for c in after.checks}  # type: ignore[attr-defined]
    assert old.keys() == new.keys()
    for key, c in old.items():
        assert new[key].ok == c.ok, key
        if math.isfinite(c.worst):
            assert new[key].worst == pytest.approx(c.worst, rel=1e-6, abs=1e-5), key


def test_auto_packs_only_plans_past_the_threshold(
    planned: tuple[Scenario, Plan], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, plan = planned
    small = json.loads(plan.to_json(tmp_path / "a.json").read_text(encoding="utf-8"))
    assert isinstance(small["vehicles"][0]["samples"]["x"], list)
    monkeypatch.setattr(result_module, "PACK_FROM_SAMPLES", plan.sample_count - 1)
    large = json.loads(plan.to_json(tmp_path / "b.json").read_text(encoding="utf-8"))
    assert large["vehicles"][0]["samples"]["x"]["decimals"] == SAMPLE_DECIMALS["x"]
    assert plan.to_dict()["vehicles"][0]["samples"]["x"] == plan.vehicles[0].samples.x.tolist()
    with pytest.raises(ValueError, match="samples: expected one of exact, packed, auto"):
        plan.to_dict(samples="small")


# -- gzip --------------------------------------------------------------------------------------
def test_gzip_is_told_by_its_bytes_and_written_the_same_every_time(tmp_path: Path) -> None:
    data = {"format": "x", "values": list(range(100))}
    a, b = write_json(tmp_path / "a.json.GZ", data), write_json(tmp_path / "b.json.gz", data)
    assert a.read_bytes() == b.read_bytes()  # no time stamp in the header
    assert json.loads(gzip.decompress(a.read_bytes())) == data
    misnamed = tmp_path / "misnamed.json"
    misnamed.write_bytes(a.read_bytes())
    assert read_json(misnamed) == data


def test_a_truncated_gzip_result_is_a_one_line_error(
    planned: tuple[Scenario, Plan], tmp_path: Path
) -> None:
    path = planned[1].to_json(tmp_path / "r.json.gz")
    cut = tmp_path / "cut.json.gz"
    cut.write_bytes(path.read_bytes()[:-20])
    with pytest.raises(ResultError, match=r"cut\.json\.gz: not a complete gzip file"):
        load_result(cut)
    cut.write_bytes(GZIP_MAGIC + b"not gzip at all")
    with pytest.raises(ResultError, match="not a complete gzip file"):
        load_result(cut)


def test_a_v1_result_still_loads_plain_and_gzipped(tmp_path: Path) -> None:
    plain = FIXTURES / "tiny-result-1.json"
    gz = tmp_path / "tiny-result-1.json.gz"
    gz.write_bytes(gzip.compress(plain.read_bytes()))
    a, b = load_result(plain), load_result(gz)
    assert a.to_dict() == b.to_dict() and a.closest_approach == 2.0
    assert fleetplan.verify(Scenario.from_file(FIXTURES / "tiny.yaml"), b).ok


def test_the_result_schema_describes_both_layouts(planned: tuple[Scenario, Plan]) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(schema("result"))
    _, plan = planned
    for samples in ("exact", "packed"):
        document = json.loads(json.dumps(plan.to_dict(samples=samples)))
        assert list(validator.iter_errors(document)) == [], samples
    packed = json.loads(json.dumps(plan.to_dict(samples="packed")))
    columns = packed["vehicles"][0]["samples"]
    for bad in (
        {"decimals": 10, "delta": [1, 2.5]},
        {"decimals": 16, "delta": [1]},
        {"decimals": 10},
        {"start": 0.0, "stop": 1.0, "count": 3},  # a grid is for t only
    ):
        columns["x"] = bad
        assert list(validator.iter_errors(packed)), bad
