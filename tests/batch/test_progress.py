"""Tests of fleetplan.batch.progress: the bar counts failed tasks and stays silent off a terminal."""

from __future__ import annotations

import pytest

from fleetplan.batch.progress import ProgressBar


@pytest.mark.parametrize("enabled", [False, True])
def test_no_bar_off_a_terminal_but_failures_are_counted(
    enabled: bool, capsys: pytest.CaptureFixture[str]
) -> None:
    # Under pytest stdout is captured, not a terminal: even an enabled bar draws nothing.
    with ProgressBar(4, enabled) as bar:
        for failed in (False, True, True, False):
            bar.advance(failed)
    assert bar.progress is None and bar.failed == 2
    assert capsys.readouterr().out == ""
