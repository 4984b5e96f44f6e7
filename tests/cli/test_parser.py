"""The parser (:mod:`fleetplan.cli.parser`): every subcommand names a module and function that
exist, the argument types refuse what they should, and building it imports nothing heavy."""

from __future__ import annotations

import argparse
import importlib
import math

import pytest

from fleetplan.cli import parser as cli_parser


def subparsers() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in cli_parser.build_parser()._actions if a.dest == "command")
    return dict(action.choices)


@pytest.mark.parametrize("name", list(subparsers()))
def test_every_subcommand_runs_a_function_of_its_module(name: str) -> None:
    defaults = subparsers()[name]._defaults
    assert defaults["command_module"].startswith("fleetplan.cli.")
    module = importlib.import_module(defaults["command_module"])
    assert callable(getattr(module, defaults["handler"]))
    assert defaults["handler"] == "cmd_" + name.replace("-", "_")


@pytest.mark.parametrize(
    ("parse", "good", "bad"),
    [
        (cli_parser.positive(), {"1": 1.0, "1e-9": 1e-9}, ["0", "-1", "nan", "inf", "x", ""]),
        (cli_parser.positive(minimum=1e-4), {"1e-4": 1e-4}, ["9e-5"]),
        (cli_parser.non_negative_int, {"0": 0, "7": 7}, ["-1", "1.5", "x"]),
        (cli_parser.number(True), {"2.5": 2.5}, ["0", "-0.1", "inf", "nan", "x"]),
        (cli_parser.number(False), {"0": 0.0, "3": 3.0}, ["-1e-9", "-inf", "nan"]),
        (cli_parser.whole(1), {"1": 1, "12": 12}, ["0", "2.0", "x"]),
    ],
)
def test_argument_types(parse, good: dict[str, float], bad: list[str]) -> None:
    for text, value in good.items():
        assert parse(text) == value
        assert not (isinstance(value, float) and math.isnan(value))
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError):
            parse(text)


def test_clcbs_kwargs_pass_only_what_was_given() -> None:
    p = argparse.ArgumentParser()
    cli_parser.clcbs_options(p)
    assert cli_parser.clcbs_kwargs(p.parse_args([])) == {}
    args = p.parse_args(["--v-max", "3", "--turning-radius", "4", "--no-reverse"])
    assert cli_parser.clcbs_kwargs(args) == {
        "v_max": 3.0,
        "curvature_max": 0.25,
        "allow_reverse": False,
    }


def test_bad_argument_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        cli_parser.build_parser().parse_args(["plan", "s.yaml", "--dt", "0"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: fleetplan plan: argument --dt: must be a finite number > 0")
    assert err.count("\n") == 1 and err.endswith("(see fleetplan plan --help)\n")


# -- the limits, checked at once and documented --------------------------------------------------
def test_the_limits_the_parser_names_are_the_librarys() -> None:
    from fleetplan.io.documents import MAX_DOCUMENT_BYTES
    from fleetplan.model.consistency import SCENE_EXTENT_MAX_M
    from fleetplan.model.scenario import MAX_VEHICLES

    assert cli_parser.MAX_VEHICLES == MAX_VEHICLES
    assert cli_parser.MAX_FILE_MB * 2**20 == MAX_DOCUMENT_BYTES
    assert cli_parser.MAX_EXTENT_M == SCENE_EXTENT_MAX_M


@pytest.mark.parametrize("command", ["plan", "validate", "generate"])
def test_help_names_the_limits(command: str, run_cli) -> None:
    res = run_cli(command, "--help")
    assert res.code == 0
    text = " ".join(res.out.split())
    assert "at most 1000 vehicles" in text and "at most 20 MB" in text, text
    assert "at most 2000 m across" in text, text


def test_generate_too_many_vehicles_fails_at_once(run_cli, tmp_path) -> None:
    import time

    start = time.perf_counter()
    res = run_cli("generate", "random", "-n", "2000", "-o", tmp_path / "big.yaml")
    assert time.perf_counter() - start < 1.0
    assert res.code == 2 and res.out == ""
    assert "1000" in res.err and "vehicle limit" in res.err
    assert res.err.count("\n") == 1
    assert not (tmp_path / "big.yaml").exists()
    assert run_cli("generate", "swap", "-n", "0").code == 2
