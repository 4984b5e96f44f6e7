"""CL-CBS conversion options in a batch: checked before anything runs, part of every row's
setting, and applied to each CL-CBS instance (``fleetplan batch --clcbs-rule``)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from fleetplan.batch.inputs import BatchError
from fleetplan.batch.tasks import make_tasks, run_task

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
TOUCHING = FIXTURES / "clcbs_handmade" / "touching.yaml"


@pytest.fixture
def instances(tmp_path: Path) -> Path:
    folder = tmp_path / "set"
    folder.mkdir()
    shutil.copy(TOUCHING, folder / "touching.yaml")
    return folder


def test_options_join_the_setting_and_reach_the_conversion(instances: Path) -> None:
    (plain,) = make_tasks([instances])
    assert plain.setting == "default" and plain.clcbs == ()
    rule, particles = make_tasks(
        [instances], settings=["default", "planner.particles=4"], clcbs_options={"clcbs_rule": True}
    )
    assert rule.setting == "clcbs.clcbs_rule=true"
    assert particles.setting == "clcbs.clcbs_rule=true,planner.particles=4"
    assert rule.clcbs == (("clcbs_rule", True),) and rule.key != plain.key
    assert rule.result_path is None and particles.overrides == (("particles", 4),)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"radius": -1.0}, "CL-CBS option radius: must be >= 0, got -1.0"),
        ({"clcbs_rule": True, "min_separation": 3.0}, "CL-CBS option min_separation: clcbs_rule"),
        ({"wheels": 4}, "CL-CBS option wheels: unknown CL-CBS conversion option"),
    ],
)
def test_bad_options_are_refused_up_front(instances: Path, options: dict, message: str) -> None:
    with pytest.raises(BatchError, match="^" + message):
        make_tasks([instances], clcbs_options=options)


def test_a_row_converts_with_the_options(instances: Path, tmp_path: Path) -> None:
    """With --radius 2.5 agent b's disc leaves the map: the row says so in the instance's
    terms, which only the option can have caused."""
    (task,) = make_tasks([instances], clcbs_options={"radius": 2.5})
    row = run_task(task)
    assert row["error"].startswith("invalid scenario: agents[1].start: disc leaves workspace")
