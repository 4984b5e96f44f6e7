"""Occupied cells -> polygons: the exact union has the cells' area, the simplified one covers
every cell (centres and corners) and grows by no more than its bound, and no piece has holes."""

from __future__ import annotations

import time

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fleetplan.model.occupancy import cell_rectangles, occupancy_polygons, without_holes

grids = arrays(
    np.bool_,
    st.tuples(st.integers(1, 14), st.integers(1, 14)),
    elements=st.booleans(),
)
resolutions = st.sampled_from([0.05, 0.1, 0.25, 1.0])
origins = st.tuples(st.sampled_from([-3.0, 0.0, 1.5]), st.sampled_from([-2.0, 0.0, 0.7]))


def corners_and_centres(
    mask: np.ndarray, resolution: float, origin: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates ``(N, 2)`` of the occupied cells' corners, and of their centres."""
    r, c = np.nonzero(mask)
    x0, y0 = origin
    corners = [
        np.stack([x0 + (c + dc) * resolution, y0 + (r + dr) * resolution], axis=1)
        for dr in (0, 1)
        for dc in (0, 1)
    ]
    centres = np.stack([x0 + (c + 0.5) * resolution, y0 + (r + 0.5) * resolution], axis=1)
    return np.concatenate(corners), centres


@settings(max_examples=60, deadline=None)
@given(grids)
def test_rectangles_are_disjoint_and_cover_exactly_the_cells(mask: np.ndarray) -> None:
    painted = np.zeros(mask.shape, dtype=int)
    for r0, c0, r1, c1 in cell_rectangles(mask):
        assert 0 <= r0 < r1 <= mask.shape[0] and 0 <= c0 < c1 <= mask.shape[1]
        painted[r0:r1, c0:c1] += 1
    assert np.array_equal(painted, mask.astype(int))


def test_runs_with_equal_columns_merge_vertically() -> None:
    mask = np.zeros((6, 8), dtype=bool)
    mask[1:5, 2:6] = True  # one 4 x 4 block
    mask[0, 0:3] = True  # a run that must not merge (different columns)
    boxes = {tuple(b) for b in cell_rectangles(mask).tolist()}
    assert boxes == {(1, 2, 5, 6), (0, 0, 1, 3)}


@settings(max_examples=60, deadline=None)
@given(grids, resolutions, origins)
def test_exact_union_area_is_cell_count_times_cell_area(
    mask: np.ndarray, resolution: float, origin: tuple[float, float]
) -> None:
    polygons = occupancy_polygons(mask, resolution, origin, tolerance=0.0)
    area = sum(p.area for p in polygons)
    assert area == pytest.approx(mask.sum() * resolution**2, rel=1e-9, abs=1e-12)
    assert all(p.is_valid and not p.interiors for p in polygons)
    if mask.any():
        corners, centres = corners_and_centres(mask, resolution, origin)
        union = shapely.union_all(polygons)
        assert shapely.contains_xy(union, centres[:, 0], centres[:, 1]).all()
        assert shapely.covers(union, shapely.points(corners)).all()


@settings(max_examples=60, deadline=None)
@given(grids, resolutions, origins, st.sampled_from([0.5, 1.0, 2.0, 3.0]))
def test_simplified_polygons_contain_every_cell_and_grow_boundedly(
    mask: np.ndarray, resolution: float, origin: tuple[float, float], cells: float
) -> None:
    tolerance = cells * resolution
    polygons = occupancy_polygons(mask, resolution, origin, tolerance)
    assert all(p.is_valid and not p.interiors for p in polygons)
    if not mask.any():
        assert polygons == []
        return
    corners, centres = corners_and_centres(mask, resolution, origin)
    grown = shapely.union_all(polygons)
    # Never shrinks: every corner strictly inside (a margin of 0.05 tolerance), not just covered.
    assert shapely.contains_xy(grown, corners[:, 0], corners[:, 1]).all()
    assert shapely.contains_xy(grown, centres[:, 0], centres[:, 1]).all()
    # Grows by at most 1.16 tolerance (a mitred corner): every vertex that close to a cell.
    exact = shapely.union_all(occupancy_polygons(mask, resolution, origin, 0.0))
    vertices = shapely.points(shapely.get_coordinates(grown))
    assert shapely.distance(exact, vertices).max() <= 1.16 * tolerance + 1e-9


def test_a_staircase_becomes_one_straight_edge() -> None:
    # A triangle of cells with a 45-degree staircase: 2 vertices per step plus the two corners
    # (0, 0) and (0, n) exactly; a handful once simplified.
    n = 40
    mask = np.tril(np.ones((n, n), dtype=bool))
    exact = occupancy_polygons(mask, 0.05, (0.0, 0.0), 0.0)
    simple = occupancy_polygons(mask, 0.05, (0.0, 0.0), 2 * 0.05)
    assert len(exact) == 1 and len(exact[0].exterior.coords) - 1 == 2 * n + 2
    assert len(simple) == 1 and len(simple[0].exterior.coords) - 1 <= 6


def test_a_wall_around_the_site_is_cut_into_hole_free_pieces() -> None:
    mask = np.ones((50, 60), dtype=bool)
    mask[5:-5, 5:-5] = False  # the outer wall: one polygon with one hole
    mask[20:30, 28:32] = True  # a pillar in the middle: an island in the hole
    polygons = occupancy_polygons(mask, 0.1, (0.0, 0.0), 0.0)
    assert all(not p.interiors and p.is_valid for p in polygons)
    assert sum(p.area for p in polygons) == pytest.approx(mask.sum() * 0.01)
    free = shapely.box(0.5, 0.5, 5.5, 4.5).difference(shapely.box(2.8, 2.0, 3.2, 3.0))
    assert not any(p.intersection(free).area > 1e-12 for p in polygons)


def test_without_holes_keeps_the_area_of_two_holes() -> None:
    outer = shapely.box(0, 0, 10, 4)
    shape = outer.difference(shapely.box(1, 1, 3, 3)).difference(shapely.box(6, 1, 9, 3))
    pieces = without_holes(shape)
    assert len(shape.interiors) == 2 and all(not p.interiors for p in pieces)
    assert sum(p.area for p in pieces) == pytest.approx(shape.area)
    assert shapely.union_all(pieces).symmetric_difference(shape).area == pytest.approx(0.0)


def test_a_4000_by_4000_map_converts_in_seconds() -> None:
    rng = np.random.default_rng(7)
    mask = np.zeros((4000, 4000), dtype=bool)
    mask[:20], mask[-20:], mask[:, :20], mask[:, -20:] = True, True, True, True
    for r, c, h, w in zip(
        *(rng.integers(30, 3800, 300) for _ in range(2)),
        rng.integers(20, 200, 300),
        rng.integers(20, 60, 300),
        strict=True,
    ):
        mask[r : r + h, c : c + w] = True
    start = time.perf_counter()
    polygons = occupancy_polygons(mask, 0.05, (0.0, 0.0), 0.05)
    elapsed = time.perf_counter() - start
    assert polygons and all(not p.interiors for p in polygons)
    assert elapsed < 10.0  # about 0.3 s on one core; generous for a shared machine
