"""The HTML player's script, run under node with a stub DOM: it plays at real time x speed,
pauses, stops at the end and scrubs with the slider. Skipped where node is not installed."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from fleetplan.viz.animate import animate
from fleetplan.viz.frames import frame_times

NODE = shutil.which("node")
HARNESS = Path(__file__).with_name("player_harness.js")
pytestmark = pytest.mark.skipif(NODE is None, reason="node is not installed")


def run(page: Path, steps: list[list]) -> list[dict]:
    done = subprocess.run(
        [NODE, str(HARNESS), str(page), json.dumps(steps)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return json.loads(done.stdout)


def seconds(clock: str) -> float:
    return float(clock.split("/")[0])


@pytest.fixture(scope="module")
def yard_page(yard, tmp_path_factory):
    sc, plan = yard
    return plan, animate(sc, plan, tmp_path_factory.mktemp("player") / "yard.html", fps=10)


def test_plays_at_real_time_times_speed(yard_page) -> None:
    plan, page = yard_page
    shown = run(
        page,
        [["frame", 16], ["click", "play"], ["frame", 16], ["frame", 100], ["frame", 200]]
        + [["set", "speed", "2"], ["frame", 150], ["click", "play"], ["frame", 500]],
    )
    assert seconds(shown[0]["clock"]) == 0.0 and "Play" in shown[0]["button"]
    assert "Pause" in shown[1]["button"]
    assert seconds(shown[2]["clock"]) == 0.0  # the first frame only starts the clock
    assert seconds(shown[3]["clock"]) == pytest.approx(0.10, abs=0.006)  # 100 ms at 1x
    assert seconds(shown[4]["clock"]) == pytest.approx(0.30, abs=0.006)
    assert seconds(shown[6]["clock"]) == pytest.approx(0.60, abs=0.006)  # 150 ms at 2x
    assert "Play" in shown[7]["button"]  # paused: time stands still
    assert seconds(shown[8]["clock"]) == pytest.approx(0.60, abs=0.006)
    assert shown[6]["slider"] == 6  # the frame at or before 0.6 s, at 10 fps
    assert shown[0]["clock"].endswith(f"/ {plan.makespan:.2f} s")


def test_stops_at_the_end_and_scrubs(yard_page) -> None:
    plan, page = yard_page
    last = len(frame_times(plan, 10, 1.0)) - 1
    steps = [["click", "play"], ["frame", 16], ["set", "speed", "8"]]
    steps += [["frame", 200]] * 5  # 5 x 0.2 s x 8 = 8 s > the makespan
    steps += [["set", "time", "12"], ["input", "time"]]
    shown = run(page, steps)
    end = shown[-3]
    assert seconds(end["clock"]) == pytest.approx(plan.makespan, abs=0.006)
    assert "Play" in end["button"] and end["slider"] == last
    assert seconds(shown[-1]["clock"]) == pytest.approx(1.2, abs=0.006)
    assert shown[-1]["slider"] == 12
