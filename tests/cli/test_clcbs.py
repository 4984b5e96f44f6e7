"""``fleetplan convert`` and ``fleetplan export-schedule`` as commands: the files they write and
what they refuse (the formats themselves are tested in tests/io/test_clcbs.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli.cli_checks import no_stray_files, one_error_line
from conftest import TINY_YAML

from fleetplan.cli.parser import clcbs_kwargs, parse_arguments
from fleetplan.model.scenario import Scenario

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "clcbs"
EMPTY = FIXTURES / "map_50by50_obst0_agents5_ex0.yaml"
#: Hand-made: a start body 0.5 m from an obstacle point, a car corner 1.59 mm past the map edge.
TOUCHING = FIXTURES.parent / "clcbs_handmade" / "touching.yaml"


def test_convert_to_yaml_with_flow_lists_and_to_json(run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "s.yaml"
    res = run_cli("convert", EMPTY, "-o", out, "--v-max", "3")
    assert res.code == 0, res.err
    assert res.out == f"wrote {out}: 5 vehicles, 0 obstacles\n"
    text = out.read_text(encoding="utf-8")
    assert text.startswith(f"# Converted from the CL-CBS instance {EMPTY} by fleetplan convert.")
    assert "start: [" in text  # poses on one line each
    sc = Scenario.from_file(out)
    assert sc.name == EMPTY.stem and sc.limits.v_max == 3.0
    as_json = tmp_path / "s.json"
    assert run_cli("convert", EMPTY, "-o", as_json, "--v-max", "3", "-q").code == 0
    assert json.loads(as_json.read_text(encoding="utf-8")) == yaml.safe_load(text)


def test_convert_refuses_a_plain_scenario_and_a_directory(run_cli: Any, tmp_path: Path) -> None:
    plain = tmp_path / "tiny.yaml"
    plain.write_text(TINY_YAML, encoding="utf-8")
    res = run_cli("convert", plain, "-o", tmp_path / "s.yaml")
    assert res.code == 2 and "not a CL-CBS instance" in one_error_line(res.err)
    res = run_cli("convert", EMPTY, "-o", tmp_path)
    assert res.code == 2 and "is a directory" in one_error_line(res.err)
    no_stray_files(tmp_path, {"tiny.yaml"})


def test_export_schedule_refuses_another_scenarios_result(
    run_cli: Any, paper_run: dict[str, Any], tmp_path: Path
) -> None:
    res = run_cli("export-schedule", EMPTY, paper_run["out"], "-o", tmp_path / "sched.yaml")
    assert res.code == 2
    assert "do not match" in one_error_line(res.err)
    res = run_cli("export-schedule", EMPTY, paper_run["out"], "-o", tmp_path)
    assert res.code == 2 and "is a directory" in one_error_line(res.err)
    assert list(tmp_path.iterdir()) == []


# -- CL-CBS's car, --clcbs-rule, --radius, and what a conversion adjusts ------------------------------
def test_convert_warns_once_about_what_it_adjusted(run_cli: Any, tmp_path: Path) -> None:
    out = tmp_path / "touching.yaml"
    res = run_cli("convert", TOUCHING, "-o", out)
    assert res.code == 0, res.err
    assert res.out == f"wrote {out}: 2 vehicles, 2 obstacles (2 adjusted, see the warning)\n"
    warnings = [line for line in res.err.splitlines() if line.startswith("WARNING")]
    assert len(warnings) == 1  # converted once, not once more to validate it
    assert warnings[0].startswith(
        "WARNING fleetplan.io.clcbs: touching: adjusted to fit the start and goal bodies: "
        "workspace[0] 0 -> -0.011591 m (agents[1].start body reaches x = -0.00159012 m), "
        "obstacles[0].radius 0.8 -> 0.4"
    )
    written = Scenario.from_file(out)
    converted = Scenario.from_file(TOUCHING)
    assert written.obstacles == converted.obstacles and written.workspace == converted.workspace
    assert written.footprint == converted.footprint and written.min_separation is None
    # validate says so too, on stderr, and still finds the instance valid.
    res = run_cli("validate", TOUCHING)
    assert res.code == 0 and "adjusted to fit the start and goal bodies" in res.err


def test_convert_with_the_rule_and_with_discs(run_cli: Any, tmp_path: Path) -> None:
    rule = tmp_path / "rule.yaml"
    assert run_cli("convert", EMPTY, "-o", rule, "--clcbs-rule", "-q").code == 0
    doc = yaml.safe_load(rule.read_text(encoding="utf-8"))
    assert doc["min_separation"] == 4.4721
    assert doc["footprint"] == {"front": 2.0, "rear": 1.0, "width": 2.0}
    discs = tmp_path / "discs.yaml"
    assert run_cli("convert", EMPTY, "-o", discs, "--radius", "1.8", "-q").code == 0
    doc = yaml.safe_load(discs.read_text(encoding="utf-8"))
    assert doc["min_separation"] == 3.6 and "footprint" not in doc
    assert {v["radius"] for v in doc["vehicles"]} == {1.8}
    res = run_cli(
        "convert", EMPTY, "-o", tmp_path / "x.yaml", "--clcbs-rule", "--min-separation", "3"
    )
    assert res.code == 2
    assert one_error_line(res.err).startswith("error: min_separation: clcbs_rule sets it")
    no_stray_files(tmp_path, {"rule.yaml", "discs.yaml"})


def test_validate_and_verify_read_instances_with_the_options(run_cli: Any, tmp_path: Path) -> None:
    res = run_cli("validate", EMPTY, "--radius", "2.5")
    assert res.code == 2
    assert "agents[1].start: disc leaves workspace" in one_error_line(res.err)
    assert run_cli("validate", EMPTY, "--clcbs-rule", "-q").code == 0
    plain = tmp_path / "tiny.yaml"
    plain.write_text(TINY_YAML, encoding="utf-8")
    res = run_cli("validate", plain, "--clcbs-rule")
    assert res.code == 2
    assert "not a CL-CBS instance, so clcbs_rule cannot apply" in one_error_line(res.err)


COMMANDS = {
    "plan": ["s.yaml"],
    "verify": ["s.yaml", "r.json"],
    "validate": ["s.yaml"],
    "plot": ["s.yaml", "r.json", "-o", "d"],
    "animate": ["s.yaml", "r.json", "-o", "a.gif"],
    "convert": ["s.yaml", "-o", "x.yaml"],
    "export-schedule": ["s.yaml", "r.json", "-o", "x.yaml"],
    "export-ros": ["s.yaml", "r.json", "-o", "x.mcap"],
    "batch": ["s.yaml", "--out", "o.csv"],
    "bench-suite": ["d", "--out", "o.csv"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_reading_a_scenario_takes_the_options(command: str) -> None:
    args = parse_arguments([command, *COMMANDS[command], "--clcbs-rule", "--radius", "1.5"])
    assert clcbs_kwargs(args) == {"radius": 1.5, "clcbs_rule": True}
    assert clcbs_kwargs(parse_arguments([command, *COMMANDS[command]])) == {}


def test_the_help_says_the_defaults(run_cli: Any) -> None:
    res = run_cli("plan", "--help")
    text = " ".join(res.out.split())
    assert (
        "instead of CL-CBS's car (default: the car, footprint front 2, rear 1, width 2 m)" in text
    )
    assert (
        "--clcbs-rule add CL-CBS's fast conflict rule: poses (rear axles) at least 4.4721 m" in text
    )
    assert "(default: none, the bodies must not overlap; 2X with --radius X; 4.4721 with" in text
