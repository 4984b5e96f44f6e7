"""``fleetplan plot`` and ``fleetplan animate``: the files of a result, and what they refuse."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cli.cli_checks import no_stray_files, one_error_line
from conftest import PAPER


def test_plot_from_result(paper_run: dict[str, Any], run_cli: Any, tmp_path: Path) -> None:
    figs = tmp_path / "figs"
    res = run_cli("plot", PAPER, paper_run["out"], "-o", figs)
    assert res.code == 0, res.err
    written = sorted(figs.iterdir())
    assert len(written) >= 4
    for png in written:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {png}" in res.out


def test_animate_gif_from_result(paper_run: dict[str, Any], run_cli: Any, tmp_path: Path) -> None:
    gif = tmp_path / "paper.gif"
    res = run_cli("animate", PAPER, paper_run["out"], "-o", gif, "--fps", 5)
    assert res.code == 0, res.err
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    no_stray_files(tmp_path, {"paper.gif"})


def test_plot_and_animate_refuse_bad_input(
    paper_run: dict[str, Any], tiny_scenario_file: Path, run_cli: Any, tmp_path: Path
) -> None:
    # A result of another scenario.
    for cmd, target in (("plot", tmp_path / "figs"), ("animate", tmp_path / "a.gif")):
        res = run_cli(cmd, tiny_scenario_file, paper_run["out"], "-o", target, "--quiet")
        assert res.code == 2, res.err
        assert "do not match" in one_error_line(res.err)
    res = run_cli("animate", PAPER, paper_run["out"], "-o", tmp_path / "a.avi")
    assert res.code == 2
    assert ".avi" in one_error_line(res.err)
    res = run_cli("animate", PAPER, paper_run["out"], "-o", tmp_path / "a.gif", "--fps", "0")
    assert res.code == 2
    assert "--fps" in one_error_line(res.err)
    res = run_cli("plot", PAPER, tmp_path / "missing.json", "-o", tmp_path / "figs")
    assert res.code == 2
    assert "missing.json" in one_error_line(res.err)
    no_stray_files(tmp_path, {"tiny.yaml"})


def test_animate_html_from_result(paper_run: dict[str, Any], run_cli: Any, tmp_path: Path) -> None:
    page = tmp_path / "paper.html"
    res = run_cli("animate", PAPER, paper_run["out"], "-o", page, "--fps", 10, "--speed", 2)
    assert res.code == 0, res.err
    assert f"wrote {page}" in res.out
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "://" not in text
    for vehicle_id in ("v1", "v2", "v3"):
        assert f'"id":"{vehicle_id}"' in text
    assert '<option value="2" selected>' in text  # --speed is the page's initial speed
    no_stray_files(tmp_path, {"paper.html"})
