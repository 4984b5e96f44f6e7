"""Behaviour fixed: the same seeds and no time limit give the same makespans as recorded.

``golden/golden.json`` was recorded by ``golden/record.py`` through the public API before the
package was reorganised; a change that moves code must leave every value as it was (to 1e-9 s),
and every plan passes the independent verifier. The CL-CBS fixtures are held both as discs of
1.8 m (the conversion before footprints, values from before the reorganisation) and on CL-CBS's
car (``clcbs-car-*``, recorded when footprints came).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import fleetplan

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from record import scenes

GOLDEN = json.loads((Path(__file__).parent / "golden" / "golden.json").read_text("utf-8"))
SCENES = scenes()


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_makespan_is_as_recorded(name: str) -> None:
    sc = SCENES[name]
    p = fleetplan.plan(sc, seed=0, time_limit=None)
    assert p.feasible == GOLDEN[name]["feasible"]
    assert p.makespan == pytest.approx(GOLDEN[name]["makespan"], abs=1e-9)
    assert fleetplan.verify(sc, p).ok
