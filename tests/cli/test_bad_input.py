"""Bad input, generated: every case is refused by the loader with one ScenarioError and by the
CLI (``plan`` and ``validate``) with exit code 2, one ``error:`` line on stderr that names what is
wrong, no traceback, and no file written.

Documents are mutated from the example scenarios (and the ``init`` template), one defect at a
time, so that the field the message must name is known. The number of cases tried per kind is
counted in ``CASES`` and printed by the last test (also without ``-s``).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
from importlib.resources import files
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import EXAMPLES, TINY_YAML
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fleetplan.model.scenario import MAX_VEHICLES, Scenario, ScenarioError

CASES: Counter[str] = Counter()


def examples(n: int) -> settings:
    """``n`` generated cases, no deadline (the first case pays for imports), no example database
    written into the repository."""
    return settings(
        max_examples=n,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
        database=None,
    )


def _examples() -> list[tuple[str, dict[str, Any]]]:
    docs = [
        (p.name, yaml.safe_load(p.read_text(encoding="utf-8")))
        for p in sorted(EXAMPLES.glob("*.yaml"))
    ]
    template = files("fleetplan").joinpath("templates/scenario.yaml").read_text(encoding="utf-8")
    docs.append(("template", yaml.safe_load(template)))
    docs.append(("tiny", yaml.safe_load(TINY_YAML)))
    for name, doc in docs:
        Scenario.from_dict(doc)  # every starting point is valid
    return docs


EXAMPLE_DOCS = _examples()
EXAMPLE_TEXTS = [p.read_bytes() for p in sorted(EXAMPLES.glob("*.yaml"))]


# -- writing documents -------------------------------------------------------------------------
class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes strings our loader would read as numbers (``"1e3"``)."""


_Dumper.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _finite_only(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite_only(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite_only(v) for v in value)
    return True


def dump(doc: Any, as_json: bool) -> bytes:
    if as_json and _finite_only(doc):
        text = json.dumps(doc)
        # The YAML loader cannot read JSON's surrogate-pair escapes ("\ud83d\ude97"), see
        # test_json_with_escaped_astral_characters_loads; write those documents as YAML.
        if not re.search(r"\\u[dD][89abAB]", text):
            return text.encode("utf-8")
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, allow_unicode=True).encode("utf-8")


def field_name(path: tuple[str | int, ...]) -> str:
    """How messages spell a location: ``vehicles[1].limits.v_max``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


# -- the check made for every case -------------------------------------------------------------
def assert_one_error_line(err: str, must_name: str | None) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("error: "), line
    assert "Traceback" not in err and "internal error" not in line, line
    assert len(line) < 400, line
    if must_name is not None:
        assert must_name in line, (must_name, line)
    return line


def check_refused(
    run_cli: Callable[..., Any],
    kind: str,
    content: bytes | None = None,
    *,
    must_name: str | None = None,
    doc: Any = None,
    path: Path | None = None,
) -> None:
    """``content`` (or the file ``path``) is refused by the loader and by ``validate``/``plan``;
    ``doc`` (the parsed form) is also refused by ``Scenario.from_dict``."""
    CASES[kind] += 1
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        if path is None:
            path = work / "scenario.yaml"
            path.write_bytes(content if content is not None else b"")
        before = {p.name for p in work.iterdir()}
        with pytest.raises(ScenarioError) as info:
            Scenario.from_file(path)
        message = str(info.value)
        assert message and "\n" not in message
        if must_name is not None:
            assert must_name in message, (must_name, message)
        if doc is not None:
            with pytest.raises(ScenarioError) as info:
                Scenario.from_dict(doc)
            if must_name is not None:
                assert must_name in str(info.value), (must_name, str(info.value))
        res = run_cli("validate", path)
        assert res.code == 2 and res.out == "", res
        assert_one_error_line(res.err, must_name)
        out = work / "out" / "result.json"
        res = run_cli("plan", path, "--out", out, "--csv", work / "out.csv", "--quiet")
        assert res.code == 2 and res.out == "", res
        assert_one_error_line(res.err, must_name)
        assert {p.name for p in work.iterdir()} == before, "a refused run wrote something"


# -- mutations of the example documents --------------------------------------------------------
NAN_INF = st.sampled_from([math.nan, math.inf, -math.inf])
TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
JUNK_CONTAINERS = st.one_of(
    st.lists(st.integers(-5, 5), max_size=3),
    st.dictionaries(st.from_regex(r"[a-z]{1,6}", fullmatch=True), st.integers(), max_size=2),
)


def not_a_number(nullable: bool) -> st.SearchStrategy[Any]:
    options = [TEXT, st.booleans(), JUNK_CONTAINERS, NAN_INF]
    if not nullable:
        options.append(st.none())
    return st.one_of(options)


FINITE = {"allow_nan": False, "allow_infinity": False}


def _not_positive(nullable: bool) -> st.SearchStrategy[Any]:
    return st.one_of(
        not_a_number(nullable), st.floats(max_value=0.0, **FINITE), st.integers(max_value=0)
    )


def _negative(nullable: bool) -> st.SearchStrategy[Any]:
    return st.one_of(
        not_a_number(nullable),
        st.floats(max_value=-1e-300, **FINITE),
        st.integers(max_value=-1),
    )


def _outside_unit(nullable: bool) -> st.SearchStrategy[Any]:
    """Not in (0, 1]."""
    return st.one_of(
        not_a_number(nullable),
        st.floats(max_value=0.0, **FINITE),
        st.floats(min_value=1.0, exclude_min=True, **FINITE),
    )


def _not_a_bool(nullable: bool) -> st.SearchStrategy[Any]:
    values = [TEXT, st.integers(), st.floats(), JUNK_CONTAINERS]
    if not nullable:
        values.append(st.none())
    return st.one_of(values)


def _not_a_name(nullable: bool) -> st.SearchStrategy[Any]:
    return st.one_of(
        st.integers(),
        st.floats(),
        st.booleans(),
        st.none(),
        JUNK_CONTAINERS,
        st.sampled_from(["", " ", "\t", "   "]),
    )


def _not_a_pose(nullable: bool) -> st.SearchStrategy[Any]:
    return st.one_of(
        TEXT,
        st.floats(),
        st.dictionaries(TEXT, st.integers(), max_size=2),
        st.lists(st.floats(-10, 10), max_size=2),
        st.lists(st.floats(-10, 10), min_size=4, max_size=6),
    )


def _not_bounds(nullable: bool) -> st.SearchStrategy[Any]:
    return st.one_of(
        TEXT,
        st.floats(),
        st.lists(st.floats(-10, 10), max_size=3),
        st.lists(st.floats(-10, 10), min_size=5, max_size=6),
        st.just([5.0, 0.0, 1.0, 10.0]),  # xmin > xmax
    )


#: kind -> values certainly invalid for it, given whether null is allowed.
BAD_VALUES: dict[str, Callable[[bool], st.SearchStrategy[Any]]] = {
    "positive": _not_positive,
    "nonneg": _negative,
    "unit": _outside_unit,
    "number": not_a_number,
    "bool": _not_a_bool,
    "name": _not_a_name,
    "text": lambda _: st.one_of(st.integers(), st.floats(), st.booleans(), JUNK_CONTAINERS),
    "pose": _not_a_pose,
    "bounds": _not_bounds,
    "mapping": lambda _: st.one_of(
        TEXT, st.integers(), st.floats(), st.lists(st.integers(), max_size=3)
    ),
    "vehicles": lambda _: st.one_of(TEXT, st.integers(), st.just([]), st.just({})),
}


def bad_values(kind: str, nullable: bool) -> st.SearchStrategy[Any]:
    """Values that are certainly invalid for a slot of this kind."""
    if kind.startswith("int>="):
        low = int(kind[5:])
        return st.one_of(
            TEXT,
            st.booleans(),
            st.floats(),  # strict: 3.0 is not an integer either
            st.integers(max_value=low - 1),
            JUNK_CONTAINERS,
        )
    if kind.startswith("choice:"):
        choices = set(kind[7:].split(","))
        return st.one_of(TEXT.filter(lambda s: s not in choices), st.integers(), st.booleans())
    if kind not in BAD_VALUES:
        raise AssertionError(kind)
    return BAD_VALUES[kind](nullable)


LIMIT_KINDS = {"v_max": "positive", "a_t_max": "positive", "a_r_max": "positive"}
PLANNER_KINDS = {
    "seed": "int>=0",
    "particles": "int>=2",
    "iterations": "int>=1",
    "method": "choice:auto,joint,prioritized",
    "cost": "choice:makespan,paper",
    "c0": "nonneg",
    "c1": "nonneg",
    "c2": "nonneg",
    "velocity_clamp": "unit",
    "timing": "choice:auto,off,on",
    "nodes_per_piece": "int>=8",
    "dt_check": "positive",
    "time_limit": "positive",
    "k_t": "nonneg",
    "k_nd_restricted": "nonneg",
    "k_nd_safe": "nonneg",
}
NULLABLE = {"time_limit", "yaw_rate_max", "curvature_max", "min_separation"}


Slot = tuple[tuple[str | int, ...], str, bool]


def slots(doc: dict[str, Any]) -> Iterator[Slot]:
    """(path, kind, nullable) of every value that can be made invalid; absent planner keys too."""
    yield from _top_slots(doc)
    for i in range(len(doc["vehicles"])):
        yield from _vehicle_slots(i)
    for k, obstacle in enumerate(doc.get("obstacles") or []):
        yield from _obstacle_slots(k, obstacle)
    yield ("planner",), "mapping", True
    for key, kind in PLANNER_KINDS.items():
        yield ("planner", key), kind, key in NULLABLE


def _top_slots(doc: dict[str, Any]) -> Iterator[Slot]:
    """Name, description, workspace, limits, min_separation and the vehicle list itself."""
    yield ("name",), "name", False
    yield ("description",), "text", True
    yield ("workspace",), "bounds", True
    if doc.get("workspace") is not None:
        for j in range(4):
            yield ("workspace", j), "number", False
    yield ("limits",), "mapping", False
    for key, kind in LIMIT_KINDS.items():
        yield ("limits", key), kind, False
    for key in ("yaw_rate_max", "curvature_max"):
        yield ("limits", key), "positive", True
    for key in ("friction_ellipse", "allow_reverse"):
        yield ("limits", key), "bool", False
    yield ("min_separation",), "nonneg", True
    yield ("vehicles",), "vehicles", False


def _vehicle_slots(i: int) -> Iterator[Slot]:
    yield ("vehicles", i), "mapping", False
    yield ("vehicles", i, "id"), "name", False
    for pose in ("start", "goal"):
        yield ("vehicles", i, pose), "pose", False
        for j in range(3):
            yield ("vehicles", i, pose, j), "number", False
    yield ("vehicles", i, "radius"), "nonneg", False
    for key, kind in LIMIT_KINDS.items():
        yield ("vehicles", i, "limits", key), kind, False  # an override: null is refused
    yield ("vehicles", i, "limits", "allow_reverse"), "bool", False


def _obstacle_slots(k: int, obstacle: dict[str, Any]) -> Iterator[Slot]:
    if "circle" in obstacle:
        yield ("obstacles", k, "circle", "radius"), "positive", False
        for j in range(2):
            yield ("obstacles", k, "circle", "center", j), "number", False
        return
    for i in range(len(obstacle["polygon"])):
        for j in range(2):
            yield ("obstacles", k, "polygon", i, j), "number", False


def set_at(doc: dict[str, Any], path: tuple[str | int, ...], value: Any) -> None:
    node: Any = doc
    for part in path[:-1]:
        if isinstance(part, str) and (part not in node or node[part] is None):
            node[part] = {}  # e.g. a vehicle without limits, a scenario without planner
        node = node[part]
    node[path[-1]] = value


def get_at(doc: dict[str, Any], path: tuple[str | int, ...]) -> Any:
    node: Any = doc
    for part in path:
        node = node[part]
    return node


def message_path(path: tuple[str | int, ...]) -> str:
    """Polygons are ``obstacles[k].polygon[i][j]`` in the file, as in the message."""
    return field_name(path)


@st.composite
def wrong_value(draw: st.DrawFn) -> tuple[dict[str, Any], str]:
    _, base = draw(st.sampled_from(EXAMPLE_DOCS))
    doc = copy.deepcopy(base)
    path, kind, nullable = draw(st.sampled_from(list(slots(doc))))
    value = draw(bad_values(kind, nullable))
    set_at(doc, path, value)
    if kind == "vehicles" and value == []:
        return doc, "vehicles"
    return doc, message_path(path)


REQUIRED: tuple[tuple[str | int, ...], ...] = (
    ("name",),
    ("limits",),
    ("vehicles",),
    ("limits", "v_max"),
    ("limits", "a_t_max"),
    ("limits", "a_r_max"),
)


@st.composite
def missing_key(draw: st.DrawFn) -> tuple[dict[str, Any], str]:
    _, base = draw(st.sampled_from(EXAMPLE_DOCS))
    doc = copy.deepcopy(base)
    choices = list(REQUIRED)
    for i in range(len(doc["vehicles"])):
        choices += [("vehicles", i, key) for key in ("id", "start", "goal")]
    for k, obstacle in enumerate(doc.get("obstacles") or []):
        if "circle" in obstacle:
            choices += [("obstacles", k, "circle", key) for key in ("center", "radius")]
    path = draw(st.sampled_from(choices))
    del get_at(doc, path[:-1])[path[-1]]
    return doc, field_name(path)


KNOWN_KEYS = {
    (): {
        "name",
        "description",
        "workspace",
        "limits",
        "min_separation",
        "vehicles",
        "obstacles",
        "planner",
        "agents",
        "map",
    },
    ("limits",): {
        "v_max",
        "a_t_max",
        "a_r_max",
        "friction_ellipse",
        "yaw_rate_max",
        "curvature_max",
        "allow_reverse",
    },
    ("planner",): set(PLANNER_KINDS),
    ("vehicle",): {"id", "start", "goal", "radius", "limits"},
    ("circle",): {"center", "radius"},
}


@st.composite
def unknown_key(draw: st.DrawFn) -> tuple[dict[str, Any], str]:
    _, base = draw(st.sampled_from(EXAMPLE_DOCS))
    doc = copy.deepcopy(base)
    where: list[tuple[tuple[str | int, ...], tuple[str, ...]]] = [
        ((), ()),
        (("limits",), ("limits",)),
        (("planner",), ("planner",)),
    ]
    where += [(("vehicles", i), ("vehicle",)) for i in range(len(doc["vehicles"]))]
    where += [
        (("obstacles", k, "circle"), ("circle",))
        for k, o in enumerate(doc.get("obstacles") or [])
        if "circle" in o
    ]
    where += [(("vehicles", i, "limits"), ("limits",)) for i in range(len(doc["vehicles"]))]
    path, schema = draw(st.sampled_from(where))
    key = draw(
        st.from_regex(r"[a-z][a-z0-9_]{0,15}", fullmatch=True).filter(
            lambda k: k not in KNOWN_KEYS[schema]
        )
    )
    value = draw(st.one_of(st.integers(), TEXT, st.none(), st.floats(allow_nan=False)))
    set_at(doc, (*path, key), value)
    return doc, field_name((*path, key))


@st.composite
def cross_field(draw: st.DrawFn) -> tuple[dict[str, Any], str]:
    """Each field fine on its own, the whole not: starts too close, outside the workspace, in an
    obstacle, duplicate ids."""
    _, base = draw(st.sampled_from(EXAMPLE_DOCS))
    doc = copy.deepcopy(base)
    vehicles = doc["vehicles"]
    kinds = ["duplicate id"]
    if len(vehicles) > 1 and (doc.get("min_separation") or 0) > 0:
        kinds.append("same start")
    if doc.get("workspace") is not None:
        kinds.append("outside workspace")
    if any("circle" in o for o in doc.get("obstacles") or []):
        kinds.append("in obstacle")
    kind = draw(st.sampled_from(kinds))
    if kind == "duplicate id" and len(vehicles) == 1:
        vehicles.append(copy.deepcopy(vehicles[0]))
        vehicles[1]["start"] = [vehicles[0]["start"][0] + 100.0, *vehicles[0]["start"][1:]]
        vehicles[1]["goal"] = [vehicles[0]["goal"][0] + 100.0, *vehicles[0]["goal"][1:]]
        doc.pop("workspace", None)
        doc["obstacles"] = []
    j = draw(st.integers(1, len(vehicles) - 1)) if len(vehicles) > 1 else 0
    which = draw(st.sampled_from(["start", "goal"]))
    if kind == "duplicate id":
        vehicles[j]["id"] = vehicles[0]["id"]
        return doc, f"vehicles[{j}].id"
    if kind == "same start":
        vehicles[j][which] = [*vehicles[0][which][:2], vehicles[j][which][2]]
        return doc, f"vehicles[{j}].{which}"
    if kind == "outside workspace":
        xmax = doc["workspace"][2]
        vehicles[j][which] = [xmax + draw(st.floats(0.01, 1e6)), *vehicles[j][which][1:]]
        return doc, f"vehicles[{j}].{which}"
    circle = next(o["circle"] for o in doc["obstacles"] if "circle" in o)
    vehicles[0][which] = [*circle["center"], 0.0]
    return doc, "vehicles[0]"


@examples(600)
@given(case=wrong_value(), as_json=st.booleans())
def test_wrong_values_are_refused(
    run_cli: Any, case: tuple[dict[str, Any], str], as_json: bool
) -> None:
    doc, field = case
    check_refused(
        run_cli,
        "wrong type / non-finite / out of range",
        dump(doc, as_json),
        must_name=field,
        doc=doc,
    )


@examples(120)
@given(case=missing_key(), as_json=st.booleans())
def test_missing_keys_are_refused(
    run_cli: Any, case: tuple[dict[str, Any], str], as_json: bool
) -> None:
    doc, field = case
    check_refused(run_cli, "missing key", dump(doc, as_json), must_name=field, doc=doc)


@examples(120)
@given(case=unknown_key(), as_json=st.booleans())
def test_unknown_keys_are_refused(
    run_cli: Any, case: tuple[dict[str, Any], str], as_json: bool
) -> None:
    doc, field = case
    check_refused(run_cli, "unknown key", dump(doc, as_json), must_name=field, doc=doc)


@examples(80)
@given(case=cross_field(), as_json=st.booleans())
def test_inconsistent_documents_are_refused(
    run_cli: Any, case: tuple[dict[str, Any], str], as_json: bool
) -> None:
    doc, field = case
    check_refused(
        run_cli,
        "cross-field (ids, separation, workspace, obstacles)",
        dump(doc, as_json),
        must_name=field,
        doc=doc,
    )


@examples(40)
@given(
    value=st.one_of(
        st.lists(st.integers(), max_size=3), TEXT, st.integers(), st.floats(), st.booleans()
    ),
    as_json=st.booleans(),
)
def test_top_level_must_be_a_mapping(run_cli: Any, value: Any, as_json: bool) -> None:
    check_refused(run_cli, "top level not a mapping", dump(value, as_json), doc=None)


def test_json_with_escaped_astral_characters_loads() -> None:
    doc = yaml.safe_load(TINY_YAML)
    doc["description"] = "fleet \U0001f697"
    text = json.dumps(doc)  # ensure_ascii: "\ud83d\ude97"
    assert "\\ud83d" in text
    assert Scenario.from_text(text).description == "fleet \U0001f697"


# -- broken files ------------------------------------------------------------------------------
BREAKERS = [
    b"]",
    b"}",
    b"key: [unclosed",
    b"key: {unclosed",
    b"- a sequence item inside a mapping",
    b"@reserved",
    b"`backtick",
    b"*undefined_alias",
    b"%BAD directive",
    b'name: "unterminated',
    b"\tname: tab-indented",
    b"name: x: y",
]


@examples(120)
@given(
    text=st.sampled_from(EXAMPLE_TEXTS),
    breaker=st.sampled_from(BREAKERS),
    where=st.floats(0.0, 1.0),
)
def test_invalid_yaml_is_refused(run_cli: Any, text: bytes, breaker: bytes, where: float) -> None:
    lines = text.split(b"\n")
    k = int(where * len(lines))
    broken = b"\n".join([*lines[:k], breaker, *lines[k:]])
    check_refused(run_cli, "invalid YAML", broken)


@examples(80)
@given(text=st.text(max_size=200))
def test_random_text_is_refused(run_cli: Any, text: str) -> None:
    check_refused(run_cli, "random text", text.encode("utf-8", "surrogatepass"))


@examples(80)
@given(data=st.binary(min_size=1, max_size=300))
def test_binary_garbage_is_refused(run_cli: Any, data: bytes) -> None:
    check_refused(run_cli, "binary garbage", data)


@examples(60)
@given(
    text=st.sampled_from(EXAMPLE_TEXTS),
    bad=st.sampled_from(
        [b"\x80", b"\xbf", b"\xc0", b"\xc1\xbf", b"\xf5", b"\xfe", b"\xff", b"\xe9t\xe9"]
    ),
    where=st.floats(0.0, 1.0),
)
def test_non_utf8_is_refused(run_cli: Any, text: bytes, bad: bytes, where: float) -> None:
    k = int(where * len(text))
    check_refused(run_cli, "non-UTF-8", text[:k] + bad + text[k:], must_name="not valid UTF-8")


def test_other_encodings_are_refused(run_cli: Any) -> None:
    text = EXAMPLE_TEXTS[0].decode("utf-8")
    check_refused(run_cli, "non-UTF-8", text.encode("utf-16"), must_name="scenario.yaml")
    latin = "# caf\u00e9 na\u00efve\n" + text
    check_refused(run_cli, "non-UTF-8", latin.encode("latin-1"), must_name="not valid UTF-8")


@examples(15)
@given(
    depth=st.integers(200, 20000),
    bracket=st.sampled_from(["[]", "{}"]),
    where=st.sampled_from(["top", "name", "limits", "vehicles", "v_max"]),
)
def test_deep_nesting_is_refused(run_cli: Any, depth: int, bracket: str, where: str) -> None:
    opening, closing = bracket
    nested = opening * depth + closing * depth
    if bracket == "{}":  # a flow mapping needs keys: {a: {a: ... {} }}
        nested = "{a: " * (depth - 1) + "{}" + "}" * (depth - 1)
    text = {
        "top": nested,
        "name": TINY_YAML.replace("name: tiny", f"name: {nested}"),
        "limits": TINY_YAML.replace(
            "limits: {v_max: 1.0, a_t_max: 1.0, a_r_max: 1.0}", f"limits: {nested}"
        ),
        "vehicles": TINY_YAML.split("vehicles:")[0] + f"vehicles: {nested}\n",
        "v_max": TINY_YAML.replace("v_max: 1.0", f"v_max: {nested}"),
    }[where]
    check_refused(run_cli, "deep nesting", text.encode("utf-8"))


def test_deep_nesting_from_python_is_refused() -> None:
    nested: list[Any] = []
    for _ in range(10000):
        nested = [nested]
    base = yaml.safe_load(TINY_YAML)
    for path in (
        ("name",),
        ("limits",),
        ("vehicles",),
        ("limits", "v_max"),
        ("vehicles", 0, "start"),
    ):
        doc = copy.deepcopy(base)
        set_at(doc, path, nested)
        CASES["deep nesting"] += 1
        with pytest.raises(ScenarioError, match=re.escape(field_name(path))):
            Scenario.from_dict(doc)


@pytest.mark.parametrize("count", [0, MAX_VEHICLES + 1, 5000])
def test_vehicle_count_is_bounded(run_cli: Any, count: int) -> None:
    doc = yaml.safe_load(TINY_YAML)
    doc.pop("workspace")
    doc["vehicles"] = [
        {"id": f"v{i}", "start": [2.0 * i, 0.0, 0.0], "goal": [2.0 * i, 5.0, 0.0]}
        for i in range(count)
    ]
    check_refused(
        run_cli,
        "vehicle count (0, 1001, 5000)",
        json.dumps(doc).encode(),
        must_name="vehicles",
        doc=doc,
    )


def test_huge_file_is_refused_unread(run_cli: Any, tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    with path.open("wb") as fh:
        fh.truncate(21 * 2**20)  # sparse: 21 MB of nothing, instantly
    check_refused(run_cli, "file too large", path=path, must_name="larger than")


def test_paths_that_are_not_files(run_cli: Any, tmp_path: Path) -> None:
    check_refused(run_cli, "path is a directory", path=tmp_path, must_name="directory")
    check_refused(
        run_cli, "path does not exist", path=tmp_path / "missing.yaml", must_name="no such file"
    )
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    check_refused(run_cli, "not a regular file", path=fifo, must_name="not a regular file")
    check_refused(
        run_cli, "not a regular file", path=Path(os.devnull), must_name="not a regular file"
    )


@examples(40)
@given(
    name=st.text(
        st.characters(blacklist_categories=("Cs",), blacklist_characters="/\x00"),
        min_size=1,
        max_size=30,
    )
)
def test_missing_files_are_refused(run_cli: Any, name: str) -> None:
    # The message echoes the name, and the check refuses any line that says "internal error".
    assume("internal error" not in name)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        if name in (".", ".."):
            check_refused(run_cli, "path is a directory", path=path, must_name="directory")
        else:
            check_refused(run_cli, "path does not exist", path=path, must_name="no such file")


# -- bad output paths and bad arguments --------------------------------------------------------
def test_output_paths_that_are_directories(
    run_cli: Any, tiny_scenario_file: Path, tmp_path: Path
) -> None:
    folder = tmp_path / "folder"
    folder.mkdir()
    afile = tmp_path / "afile"
    afile.write_text("keep", encoding="utf-8")
    runs = [
        (("plan", tiny_scenario_file, "--out", folder), "--out"),
        (("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "--csv", folder), "--csv"),
        (("plan", tiny_scenario_file, "--out", tmp_path / "r.json", "--plots", afile), "--plots"),
        (("plan", tiny_scenario_file, "--out", afile / "r.json"), "--out"),
        (("init", folder), "directory"),
        (("animate", tiny_scenario_file, tmp_path / "r.json", "-o", folder), "-o"),
        (("plot", tiny_scenario_file, tmp_path / "r.json", "-o", afile), "-o"),
    ]
    for argv, name in runs:
        CASES["output path is a directory / file"] += 1
        res = run_cli(*argv)
        assert res.code == 2, argv
        assert_one_error_line(res.err, name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "folder", "tiny.yaml"]
    assert list(folder.iterdir()) == [] and afile.read_text(encoding="utf-8") == "keep"


NUMBER_TEXT = st.one_of(
    TEXT,
    st.sampled_from(["0", "-0", "-1", "nan", "NaN", "inf", "-inf", "1e-9", "", "0x10", "1,5"]),
    st.floats(max_value=0.0).map(repr),
)


@examples(80)
@given(option=st.sampled_from(["--dt", "--time-limit", "--seed"]), value=NUMBER_TEXT)
def test_bad_numeric_options_are_refused(
    run_cli: Any, tiny_scenario_file: Path, option: str, value: str
) -> None:
    if option == "--dt":
        try:
            if math.isfinite(float(value)) and float(value) >= 1e-4:
                return  # a valid spacing
        except ValueError:
            pass
    elif option == "--seed":
        try:
            if int(value) >= 0:
                return  # a valid seed
        except ValueError:
            pass
    elif option == "--time-limit":
        try:
            if math.isfinite(float(value)) and float(value) > 0:
                return  # a valid limit
        except ValueError:
            pass
    CASES["bad option value"] += 1
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "r.json"
        res = run_cli("plan", tiny_scenario_file, f"{option}={value}", "--out", out)
        assert res.code == 2, (option, value, res)
        assert_one_error_line(res.err, option)
        assert not out.exists()


# -- the count ---------------------------------------------------------------------------------
def test_zz_report_case_count(capsys: pytest.CaptureFixture[str]) -> None:
    """Prints how many bad-input cases this module tried (run last; visible without -s)."""
    total = sum(CASES.values())
    with capsys.disabled():
        print(f"\nbad-input cases tried: {total}")
        for kind, n in sorted(CASES.items(), key=lambda kv: -kv[1]):
            print(f"  {n:5d}  {kind}")
    assert total > 0 or len(CASES) == 0
