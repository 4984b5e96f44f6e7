"""The scenario generators (:mod:`fleetplan.model.generate`): every scene they make is a valid
scenario with the asked-for fleet, its starts and goals keep the required separation and stay
clear of the walls and obstacles, and a seed gives the same scene every time."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleetplan.model.generate import KINDS, crossing, generate, random_scene, swap
from fleetplan.model.scenario import Scenario

SETTINGS = settings(max_examples=60, deadline=None, database=None)
RADII = st.sampled_from([0.0, 0.1, 0.25, 0.4])


def assert_separated(sc: Scenario) -> None:
    """Starts (and goals) pairwise at least the required separation apart (m)."""
    for i, j in itertools.combinations(range(len(sc.vehicles)), 2):
        need = sc.separation(i, j)
        for pose in ("start", "goal"):
            a, b = getattr(sc.vehicles[i], pose), getattr(sc.vehicles[j], pose)
            assert math.dist(a[:2], b[:2]) >= need - 1e-12, (pose, i, j)


def assert_inside(sc: Scenario) -> None:
    """Every disc at its start and goal lies in the workspace."""
    xmin, ymin, xmax, ymax = sc.workspace
    for v in sc.vehicles:
        for x, y, _ in (v.start, v.goal):
            assert xmin + v.radius <= x <= xmax - v.radius
            assert ymin + v.radius <= y <= ymax - v.radius


@SETTINGS
@given(n=st.integers(1, 24), radius=RADII)
def test_swap_scenes(n: int, radius: float) -> None:
    doc = swap(n, vehicle_radius=radius)
    sc = Scenario.from_dict(doc)
    assert len(sc.vehicles) == n and sc.name == f"swap-{n}"
    assert_separated(sc)
    assert_inside(sc)
    for v in sc.vehicles:
        # Each to the antipodal point, keeping its heading; all on one circle round the origin.
        np.testing.assert_allclose(v.goal[:2], [-v.start[0], -v.start[1]], atol=1e-12)
        assert v.goal[2] == v.start[2] and -math.pi <= v.start[2] < math.pi
    ring = {round(math.hypot(*v.start[:2]), 9) for v in sc.vehicles}
    assert len(ring) == 1


@SETTINGS
@given(n=st.integers(1, 24), radius=RADII)
def test_crossing_scenes(n: int, radius: float) -> None:
    sc = Scenario.from_dict(crossing(n, vehicle_radius=radius))
    east = [v for v in sc.vehicles if v.id.startswith("e")]
    north = [v for v in sc.vehicles if v.id.startswith("n")]
    assert len(sc.vehicles) == n and len(east) == n - n // 2 and len(north) == n // 2
    assert_separated(sc)
    assert_inside(sc)
    for v in east:  # east along a lane, to the mirrored lane
        assert v.start[2] == v.goal[2] == 0.0 and v.goal[0] == -v.start[0] > 0
        assert v.goal[1] == -v.start[1]
    for v in north:
        assert v.start[2] == v.goal[2] == pytest.approx(math.pi / 2)
        assert v.goal[1] == -v.start[1] > 0 and v.goal[0] == -v.start[0]


@SETTINGS
@given(
    n=st.integers(1, 12),
    seed=st.integers(0, 2**32 - 1),
    density=st.sampled_from([0.005, 0.02, 0.05]),
    obstacles=st.integers(0, 4),
    radius=st.sampled_from([0.1, 0.25]),
)
def test_random_scenes(n: int, seed: int, density: float, obstacles: int, radius: float) -> None:
    kwargs = {"seed": seed, "density": density, "obstacles": obstacles, "vehicle_radius": radius}
    doc = random_scene(n, **kwargs)
    sc = Scenario.from_dict(doc)
    assert len(sc.vehicles) == n and len(sc.obstacles) == obstacles
    assert sc.planner.seed == seed
    xmin, ymin, xmax, ymax = sc.workspace
    assert (xmax - xmin) * (ymax - ymin) == pytest.approx(n / density)
    assert_separated(sc)
    assert_inside(sc)
    for v in sc.vehicles:
        assert math.dist(v.start[:2], v.goal[:2]) >= min(3.0, 0.5 * (xmax - xmin)) - 1e-12
        for o in doc["obstacles"]:  # clear of every obstacle, with the 0.5 m margin
            for pose in (v.start, v.goal):
                gap = math.dist(pose[:2], o["circle"]["center"]) - o["circle"]["radius"]
                assert gap >= radius + 0.5
    assert random_scene(n, **kwargs) == doc  # seeded: the same scene again


def test_random_seeds_differ() -> None:
    scenes = {str(random_scene(6, seed=seed)["vehicles"]) for seed in range(5)}
    assert len(scenes) == 5


def test_random_too_dense_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="^density: could not place 30 vehicles at density 50"):
        random_scene(30, density=50.0)


def test_generate_dispatches_on_kind() -> None:
    assert KINDS == ("swap", "crossing", "random")
    assert generate("swap", 4, vehicle_radius=0.3) == swap(4, vehicle_radius=0.3)
    assert generate("crossing", 5) == crossing(5)
    assert generate("random", 3, seed=7, obstacles=1) == random_scene(3, seed=7, obstacles=1)
    # Options a kind does not take are ignored by the regular ones.
    assert generate("swap", 4, seed=9, density=0.1) == swap(4)
    with pytest.raises(ValueError, match="kind: must be one of swap, crossing, random"):
        generate("spiral", 3)
