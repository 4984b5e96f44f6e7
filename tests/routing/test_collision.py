"""Collisions of sampled paths (:mod:`fleetplan.routing.car.collision`): clear lengths against
closed-form distances to walls, circles and polygons, and the chord test between samples."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from fleetplan.geometry.obstacles import ObstacleField
from fleetplan.routing.car.collision import CLEAR_SPACING_M, Collider, clear_length


def straight(pose, length: float, collider: Collider) -> float:
    one = np.array([0.0]), np.array([length])
    return float(clear_length(np.asarray(pose, dtype=float), *one, 3.0, collider)[0])


def test_clear_length_to_a_wall_is_the_gap() -> None:
    # A disc of 1 m at x = 10 in a 30 m box: 19 m of room ahead, 9 m behind.
    collider = Collider(ObstacleField(workspace=(0.0, 0.0, 30.0, 30.0)), 1.0, 0.0)
    ahead = straight([10.0, 15.0, 0.0], 25.0, collider)
    behind = straight([10.0, 15.0, 0.0], -25.0, collider)
    assert 19.0 - CLEAR_SPACING_M <= ahead <= 19.0
    assert 9.0 - CLEAR_SPACING_M <= behind <= 9.0
    # All clear: the full length.
    assert straight([10.0, 15.0, 0.0], 5.0, collider) == pytest.approx(5.0)


def test_clear_length_to_a_circle_and_a_polygon() -> None:
    circle = ObstacleField(np.array([[10.0, 0.0]]), np.array([1.0]))
    assert 8.5 - CLEAR_SPACING_M <= straight([0.0, 0.0, 0.0], 12.0, Collider(circle, 0.5, 0.0))
    assert straight([0.0, 0.0, 0.0], 12.0, Collider(circle, 0.5, 0.0)) <= 8.5
    block = ObstacleField(polygons=(shapely.box(6.0, -1.0, 8.0, 1.0),))
    gap = straight([0.0, 0.0, np.pi], -12.0, Collider(block, 0.5, 0.0))  # reversing along +x
    assert 5.5 - CLEAR_SPACING_M <= gap <= 5.5


@pytest.mark.parametrize(
    "field",
    [
        ObstacleField(np.array([[5.0, 0.0]]), np.array([1.0])),
        ObstacleField(polygons=(shapely.box(4.0, -1.0, 6.0, 1.0),)),
    ],
    ids=["circle", "polygon"],
)
def test_a_chord_through_an_obstacle_is_blocked_between_free_samples(field) -> None:
    # Two samples far from the obstacle on either side: the chord between them is what counts.
    collider = Collider(field, 0.5, 0.0)
    across = np.array([[[0.0, 0.0], [10.0, 0.0]]])
    beside = np.array([[[0.0, 1.6], [10.0, 1.6]]])  # 1.6 m off the axis: clear by 0.1 m
    touching = np.array([[[0.0, 1.4], [10.0, 1.4]]])
    assert not collider.free(across)[0] and not collider.free_chords(across)[0, 0]
    assert collider.free(beside)[0] and collider.free_chords(beside)[0, 0]
    assert not collider.free(touching)[0]


def test_free_is_every_chord_free() -> None:
    rng = np.random.default_rng(8)
    field = ObstacleField(
        rng.uniform(0.0, 10.0, (5, 2)),
        rng.uniform(0.2, 1.0, 5),
        polygons=(shapely.box(2.0, 2.0, 3.0, 4.0),),
        workspace=(-1.0, -1.0, 11.0, 11.0),
    )
    collider = Collider(field, 0.3, 0.01)
    points = np.cumsum(rng.normal(0.0, 0.3, (40, 12, 2)), axis=1) + rng.uniform(0, 10, (40, 1, 2))
    chords = collider.free_chords(points)
    assert chords.shape == (40, 11)
    np.testing.assert_array_equal(collider.free(points), chords.all(axis=1))
    assert 0 < collider.free(points).sum() < 40
