"""Tests of fleetplan.io.export: a plan's samples as CSV text that csv readers parse back."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from fleetplan.io.export import CSV_COLUMNS, plan_csv, write_csv
from fleetplan.model.result import Plan, Samples, VehicleTrajectory


def plan_of(ids: list[str]) -> Plan:
    t = np.linspace(0.0, 1.0, 5)
    vehicles = []
    for k, vid in enumerate(ids):
        s = Samples(t=t, x=t * k, y=np.full(5, 1 / 3), heading=t, v=t, a_t=t, a_r=-t)
        vehicles.append(
            VehicleTrajectory(id=vid, finish_time=1.0, segments=np.zeros((1, 4, 2)), samples=s)
        )
    return Plan("s", True, 1.0, 1.0, 0.25, tuple(vehicles))


def test_rows_parse_back_with_every_id_intact(tmp_path: Path) -> None:
    ids = ["plain", "with,comma", 'with "quotes"', "line\nbreak"]
    plan = plan_of(ids)
    text = plan_csv(plan)
    rows = list(csv.reader(io.StringIO(text)))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == 1 + 5 * len(ids)
    assert [r[0] for r in rows[1::5]] == ids
    for k, vehicle in enumerate(plan.vehicles):
        block = np.array([[float(c) for c in r[1:]] for r in rows[1 + 5 * k : 6 + 5 * k]])
        s = vehicle.samples
        expected = np.column_stack([s.t, s.x, s.y, s.heading, s.v, s.a_t, s.a_r])
        assert np.allclose(block, expected, rtol=1e-9, atol=0)  # 9 significant digits
    assert "0.333333333," in text and "0.3333333333" not in text
    out = write_csv(plan, tmp_path / "p.csv")
    assert out.read_text(encoding="utf-8") == text
