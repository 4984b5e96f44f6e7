"""The HTML player: a self-contained page whose data are the plan's own positions at the frame
times, to the stated precision, for planned and verified plans."""

from __future__ import annotations

import json
import re
import time
from html.parser import HTMLParser

import numpy as np
import pytest
from viz import scenes

from fleetplan.viz import html as page
from fleetplan.viz.animate import animate, frame_count
from fleetplan.viz.frames import frame_times

URL = re.compile(r"\b(?:https?|ftp|file|wss?):|//[a-z0-9.-]+\.[a-z]{2,}/", re.IGNORECASE)


class Page(HTMLParser):
    """Every start tag with its attributes, the text, and each script's content."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.text: list[str] = []
        self.scripts: list[tuple[dict[str, str | None], str]] = []
        self._open: list[str] = []
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self.scripts.append((dict(attrs), ""))
        if tag not in ("meta", "input", "br"):
            self._open.append(tag)

    def handle_endtag(self, tag):
        assert self._open and self._open[-1] == tag, (tag, self._open[-5:])
        self._open.pop()

    def handle_data(self, data):
        if self._open and self._open[-1] == "script":
            attrs, body = self.scripts[-1]
            self.scripts[-1] = (attrs, body + data)
        elif self._open and self._open[-1] not in ("style",):
            self.text.append(data)

    def by_id(self, element_id: str) -> tuple[str, dict[str, str | None]]:
        (found,) = [(t, a) for t, a in self.tags if a.get("id") == element_id]
        return found

    def data(self) -> dict:
        (body,) = [b for a, b in self.scripts if a.get("id") == "fleet-data"]
        return json.loads(body)


@pytest.fixture(scope="module")
def yard_page(yard, tmp_path_factory):
    sc, plan = yard
    out = animate(sc, plan, tmp_path_factory.mktemp("html") / "yard.html", fps=10, speed=1.0)
    return sc, plan, out.read_text(encoding="utf-8")


def test_page_parses_with_controls_hint_and_legend(yard_page) -> None:
    _, plan, text = yard_page
    doc = Page(text)  # every element closed in order (asserted by the parser)
    assert doc._open == []
    assert text.startswith("<!DOCTYPE html>")
    assert doc.by_id("scene")[0] == "canvas"
    assert doc.by_id("play")[0] == "button"
    assert doc.by_id("time")[1]["type"] == "range"
    assert doc.by_id("time")[1]["max"] == str(frame_count(plan, 10, 1.0) - 1)
    assert doc.by_id("speed")[0] == "select"
    assert doc.by_id("legend")[0] == "div"
    options = [a["value"] for t, a in doc.tags if t == "option"]
    assert options == ["0.25", "0.5", "1", "2", "4", "8"]
    words = " ".join(doc.text)
    assert "This is an animation" in words and "Play" in words  # it says it must be played
    assert "yard <two>" in words  # the name, unescaped by the parser: it was escaped
    assert "makespan" in words
    for vehicle_id in ("north-1", "south-2"):
        assert vehicle_id in text


def test_page_fetches_nothing(yard_page) -> None:
    _, _, text = yard_page
    doc = Page(text)
    assert not URL.search(text)
    for tag, attrs in doc.tags:
        assert tag != "link"
        for name in ("src", "href"):
            assert attrs.get(name) is None or attrs[name].startswith("data:"), (tag, attrs)


def test_data_are_the_plan_at_the_frame_times(yard_page) -> None:
    sc, plan, text = yard_page
    data = Page(text).data()
    times = frame_times(plan, 10, 1.0)
    assert len(data["t"]) == frame_count(plan, 10, 1.0) == len(times)
    np.testing.assert_allclose(data["t"], times, atol=1e-6)
    assert data["t"][-1] == pytest.approx(plan.makespan, abs=1e-6)
    assert [v["id"] for v in data["vehicles"]] == [t.id for t in plan.vehicles]
    half_unit = 0.5 / page.SCALE + 1e-9  # integers of 1 mm / 1 mrad, rounded to nearest
    for vehicle, traj in zip(data["vehicles"], plan.vehicles, strict=True):
        s = traj.samples
        for name, values in (("x", s.x), ("y", s.y), ("heading", np.unwrap(s.heading))):
            assert len(vehicle[name]) == len(times)
            assert all(isinstance(q, int) for q in vehicle[name])
            expected = np.interp(times, s.t, values)
            np.testing.assert_allclose(
                np.array(vehicle[name]) / data["scale"], expected, atol=half_unit
            )
        index = sc.ids.index(traj.id)
        assert vehicle["start"] == list(sc.vehicles[index].start)
        assert vehicle["goal"] == list(sc.vehicles[index].goal)
        assert vehicle["radius"] == sc.vehicles[index].radius
    assert data["close"] == []  # a verified plan: no pair ever too close
    assert data["workspace"] == list(sc.workspace)
    assert data["circles"] == [[3.0, 0.4, 0.3]]
    assert len(data["polygons"]) == 1 and len(data["inflated"]) == 2
    assert data["map"] is None


def test_the_issue_plan_is_small_and_written_fast(tmp_path) -> None:
    sc, plan = scenes.ring()  # 4 vehicles, about 12 s
    assert 11.5 < plan.makespan < 12.5
    start = time.perf_counter()
    out = animate(sc, plan, tmp_path / "ring.html", fps=25)
    elapsed = time.perf_counter() - start
    size = out.stat().st_size
    assert elapsed < 10.0  # 0.002 s measured (bench_animation.py); loose for a loaded machine
    assert size < 100_000  # the issue asks for 1 MB; the data are about 50 kB
    data = Page(out.read_text(encoding="utf-8")).data()
    assert all(len(v["x"]) == frame_count(plan, 25) == 302 for v in data["vehicles"])


def test_speed_option_and_script_closers_are_safe(yard) -> None:
    sc, plan = yard
    data = {"t": [0.0, 1.0], "speed": 3.0, "note": "</script><b>"}
    text = page.html_page(sc, plan, data)
    doc = Page(text)
    assert doc.data()["note"] == "</script><b>"  # still inside the data script
    (selected,) = [a["value"] for t, a in doc.tags if t == "option" and "selected" in a]
    assert selected == "3"
