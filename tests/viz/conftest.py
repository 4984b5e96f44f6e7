"""Planned (and verified) scenes shared by the viz tests; planned once per module."""

from __future__ import annotations

import pytest
from viz import scenes


@pytest.fixture(scope="module")
def yard():
    return scenes.yard()


@pytest.fixture(scope="module")
def map_scene(tmp_path_factory):
    return scenes.map_scene(tmp_path_factory.mktemp("map"))
