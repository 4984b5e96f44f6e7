"""Tests of rectangular bodies in the model: fleetplan.model.vehicle.Footprint against shapely and
closed forms, the scenario's footprint fields and separation rule, and the start and goal body
checks of fleetplan.model.consistency."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.ops import unary_union

from fleetplan.model.consistency import WORKSPACE_TOLERANCE_M, separation_matrix
from fleetplan.model.scenario import Footprint, Scenario, ScenarioError, Vehicle

LIMITS = {"v_max": 1.0, "a_t_max": 1.0, "a_r_max": 1.0}
CAR = {"front": 2.0, "rear": 1.0, "width": 2.0}

# Subnormal lengths (5e-324 m) make GEOS fail to node the polygons (see the closing note); a
# body is not modelled below a nanometre.
lengths = st.one_of(st.just(0.0), st.floats(1e-9, 5.0))
widths = st.floats(0.05, 4.0)
headings = st.floats(-math.pi, math.pi)


@st.composite
def footprints(draw: st.DrawFn) -> Footprint:
    front, rear = draw(lengths), draw(lengths)
    if front + rear < 0.05:
        front += 0.05
    return Footprint(front=front, rear=rear, width=draw(widths))


def box(fp: Footprint, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> shapely.Polygon:
    """The body at ``pose`` built by shapely itself: a box rotated about the pose, then moved."""
    body = shapely.box(-fp.rear, -fp.width / 2, fp.front, fp.width / 2)
    turned = shapely.affinity.rotate(body, pose[2], origin=(0, 0), use_radians=True)
    return shapely.affinity.translate(turned, pose[0], pose[1])


def scenario(vehicles: list[dict[str, Any]], **extra: Any) -> Scenario:
    return Scenario.from_dict({"name": "bodies", "limits": LIMITS, "vehicles": vehicles, **extra})


def error_of(vehicles: list[dict[str, Any]], **extra: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario(vehicles, **extra)
    return info.value


def car(vid: str, start: list[float], goal: list[float] | None = None, **extra: Any) -> dict:
    """A vehicle with CL-CBS's car as its own footprint, driving 20 m along +y by default."""
    goal = goal if goal is not None else [start[0], start[1] + 20.0, start[2]]
    return {"id": vid, "start": start, "goal": goal, "footprint": CAR, **extra}


# -- Footprint --------------------------------------------------------------------------------
def test_corners_are_counter_clockwise_from_the_front_right() -> None:
    fp = Footprint(**CAR)
    assert fp.corners().tolist() == [[2.0, -1.0], [2.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]
    assert fp.length == 3.0 and fp.reach == pytest.approx(math.sqrt(5.0))
    assert fp.to_dict() == CAR and Footprint(**fp.to_dict()) == fp


@settings(max_examples=60, deadline=None)
@given(footprints(), st.floats(-50, 50), st.floats(-50, 50), headings)
def test_placed_corners_are_shapelys_rotated_box(
    fp: Footprint, x: float, y: float, heading: float
) -> None:
    corners = fp.corners_at([x, y, heading])  # (4, 2)
    ours = shapely.Polygon(corners)
    assert ours.is_valid and shapely.is_ccw(ours.exterior)
    theirs = box(fp, (x, y, heading))
    assert ours.symmetric_difference(theirs).area < 1e-9 * max(theirs.area, 1.0)
    # shapely.box lists its corners from (maxx, miny) counter-clockwise, as corners() does.
    assert np.allclose(np.array(theirs.exterior.coords[:-1]), corners, atol=1e-9)


def test_corners_at_keeps_the_leading_shape() -> None:
    fp = Footprint(front=1.0, rear=0.5, width=0.6)
    poses = np.zeros((3, 2, 3))
    poses[..., 0] = np.arange(6).reshape(3, 2)
    out = fp.corners_at(poses)
    assert out.shape == (3, 2, 4, 2)
    assert np.allclose(out[2, 1], fp.corners() + [5.0, 0.0])


@settings(max_examples=60, deadline=None)
@given(footprints(), st.floats(0, 1), st.floats(0, 1))
def test_reach_is_the_farthest_body_point(fp: Footprint, a: float, b: float) -> None:
    point = np.array([-fp.rear + a * fp.length, (b - 0.5) * fp.width])
    assert np.hypot(*point) <= fp.reach * (1 + 1e-12)
    assert max(np.hypot(*c) for c in fp.corners()) == pytest.approx(fp.reach, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(footprints(), st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=20))
def test_covering_discs_cover_every_point(fp: Footprint, samples: list) -> None:
    offsets, r = fp.covering()
    n = len(offsets)
    assert n == min(max(math.ceil(fp.length / fp.width), 1), 6)
    assert r == pytest.approx(math.hypot(fp.length / (2 * n), fp.width / 2))
    assert np.allclose(np.diff(offsets), fp.length / n)  # equally spaced along the body axis
    for a, b in samples + [(0, 0), (0, 1), (1, 0), (1, 1)]:  # the corners too
        u, v = -fp.rear + a * fp.length, (b - 0.5) * fp.width
        assert np.min(np.hypot(u - offsets, v)) <= r * (1 + 1e-12)


@settings(max_examples=40, deadline=None)
@given(footprints())
def test_covering_union_contains_the_rectangle_and_is_tight(fp: Footprint) -> None:
    offsets, r = fp.covering()

    def union(radius: float) -> shapely.Geometry:
        return unary_union([shapely.Point(o, 0.0).buffer(radius, quad_segs=64) for o in offsets])

    # shapely's discs are inscribed polygons, a hair smaller than the true disc: 1e-3 relative
    # is far more than that hair and far less than what a smaller radius would leave out.
    assert union(r * (1 + 1e-3)).contains(box(fp))
    assert not union(r * (1 - 1e-3)).contains(box(fp))


@pytest.mark.parametrize(
    ("body", "field", "reason"),
    [
        ({"front": 1, "rear": 1, "width": 0}, "vehicles[1].footprint.width", "must be > 0"),
        ({"front": -1, "rear": 1, "width": 1}, "vehicles[1].footprint.front", "must be >= 0"),
        ({"front": 0, "rear": 0, "width": 1}, "vehicles[1].footprint", "front + rear must be > 0"),
        ({"front": 1, "width": 1}, "vehicles[1].footprint.rear", "required"),
        ({"front": 1, "rear": 1, "width": 1, "h": 2}, "vehicles[1].footprint.h", "unknown key"),
        ({"front": "1", "rear": 1, "width": 1}, "vehicles[1].footprint.front", "must be a number"),
    ],
)
def test_bad_footprints_name_the_field(body: dict, field: str, reason: str) -> None:
    vehicles = [car("a", [0, 0, 0]), {**car("b", [10, 0, 0]), "footprint": body}]
    err = error_of(vehicles)
    assert (err.field, err.reason) == (field, reason)
    err = error_of([car("a", [0, 0, 0])], footprint={**body})
    assert err.field == field.replace("vehicles[1].", "")


def test_radius_and_footprint_together_name_the_vehicle() -> None:
    vehicles = [car("a", [0, 0, 0]), car("b", [10, 0, 0]), car("c", [20, 0, 0], radius=0.0)]
    assert str(error_of(vehicles)) == "vehicles[2]: give radius or footprint, not both"
    with pytest.raises(ScenarioError, match="give radius or footprint, not both"):
        Vehicle(id="v", start=(0, 0, 0), goal=(1, 0, 0), radius=1.0, footprint=Footprint(**CAR))


# -- the scenario: default footprint, separation, round trip ------------------------------------
def mixed() -> Scenario:
    """Default car; ``own`` has its own footprint; ``disc`` gives a radius; ``point`` gives
    ``radius: 0`` explicitly (a disc too, not the default car)."""
    return scenario(
        [
            {"id": "inherits", "start": [0, 0, 0], "goal": [0, 20, 0]},
            car("own", [10, 0, 0], footprint={"front": 0.5, "rear": 0.5, "width": 1.0}),
            {"id": "disc", "start": [20, 0, 0], "goal": [20, 20, 0], "radius": 0.4},
            {"id": "point", "start": [30, 0, 0], "goal": [30, 20, 0], "radius": 0.0},
            {"id": "disc2", "start": [40, 0, 0], "goal": [40, 20, 0], "radius": 0.5},
        ],
        footprint=CAR,
        min_separation=0.6,
        min_clearance=0.3,
    )


def test_vehicle_footprint_resolves_the_default() -> None:
    sc = mixed()
    assert sc.vehicle_footprint(0) == Footprint(**CAR) == sc.footprint
    assert sc.vehicle_footprint(1) == Footprint(front=0.5, rear=0.5, width=1.0)
    assert sc.vehicle_footprint(2) is None and sc.vehicle_footprint(3) is None
    assert sc.vehicles[0].radius == 0.0 and not sc.vehicles[0].radius_given
    assert sc.vehicles[3].radius_given
    # Without a default, a vehicle that gives nothing is a disc of radius 0.
    plain = scenario([{"id": "a", "start": [0, 0, 0], "goal": [1, 0, 0]}])
    assert plain.vehicle_footprint(0) is None and plain.footprint is None


def test_separation_of_discs_and_of_pairs_with_a_rectangle() -> None:
    sc = mixed()
    # Two discs: max(min_separation, r_i + r_j + min_clearance).
    assert sc.separation(2, 4) == pytest.approx(0.4 + 0.5 + 0.3)
    assert sc.separation(3, 2) == pytest.approx(max(0.6, 0.0 + 0.4 + 0.3))
    assert sc.separation(3, 3) == 0.0
    # A pair with a rectangle: min_separation; the bodies are the body rule's business.
    assert sc.separation(0, 1) == sc.separation(0, 2) == sc.separation(4, 1) == 0.6
    matrix = sc.separation_matrix()
    assert matrix.shape == (5, 5) and np.array_equal(matrix, matrix.T)
    for i in range(5):
        for j in range(5):
            assert matrix[i, j] == sc.separation(i, j)
    no_rule = scenario([car("a", [0, 0, 0]), car("b", [10, 0, 0])])
    assert no_rule.separation(0, 1) == 0.0


def test_separation_matrix_closed_forms() -> None:
    radii = np.array([0.1, 0.2, 0.0])
    rect = np.array([False, False, True])
    got = separation_matrix(radii, 0.25, 0.05, rect)
    assert got == pytest.approx(np.array([[0, 0.35, 0.25], [0.35, 0, 0.25], [0.25, 0.25, 0]]))
    assert separation_matrix(radii, None, 0.0, rect)[0, 2] == 0.0
    # min_separation below the sum of radii no longer lets two discs overlap.
    assert separation_matrix(np.array([0.4, 0.4]), 0.5)[0, 1] == pytest.approx(0.8)


def test_round_trip_keeps_every_body() -> None:
    sc = mixed()
    doc = sc.to_dict()
    assert doc["footprint"] == CAR and doc["min_clearance"] == 0.3
    written = {v["id"]: v for v in doc["vehicles"]}
    assert "radius" not in written["inherits"] and "footprint" not in written["inherits"]
    assert written["own"]["footprint"] == {"front": 0.5, "rear": 0.5, "width": 1.0}
    assert "radius" not in written["own"]
    assert written["point"]["radius"] == 0.0 and "footprint" not in written["point"]
    again = Scenario.from_dict(doc)
    assert again == sc
    assert [again.vehicle_footprint(i) for i in range(5)] == [
        sc.vehicle_footprint(i) for i in range(5)
    ]
    plain = scenario([{"id": "a", "start": [0, 0, 0], "goal": [1, 0, 0], "radius": 0.2}])
    assert "footprint" not in plain.to_dict() and "min_clearance" not in plain.to_dict()
    assert Scenario.from_dict(plain.to_dict()) == plain


def test_adjustments_are_empty_as_written_and_survive_with_planner() -> None:
    sc = mixed()
    assert sc.adjustments == () and sc.with_planner(particles=4).adjustments == ()


def test_min_clearance_must_be_non_negative() -> None:
    err = error_of([car("a", [0, 0, 0])], min_clearance=-0.1)
    assert str(err) == "min_clearance: must be >= 0"


# -- start and goal bodies --------------------------------------------------------------------
def test_a_corner_exactly_on_the_workspace_edge_is_inside() -> None:
    # Heading pi/2: the car reaches 1 m sideways, so x in [4, 6]; 2 m ahead to y = 3 + 2.
    on_edge = car("a", [4.0, 3.0, math.pi / 2], goal=[4.0, 8.0, math.pi / 2])
    sc = scenario([on_edge], workspace=[3.0, 0.0, 10.0, 10.0])
    assert sc.vehicle_footprint(0) == Footprint(**CAR)
    assert WORKSPACE_TOLERANCE_M == 1e-6
    scenario([car("a", [4.0 - 5e-7, 3.0, math.pi / 2], goal=[4.0, 8.0, math.pi / 2])],
             workspace=[3.0, 0.0, 10.0, 10.0])  # fmt: skip
    outside = car("a", [4.0 - 1e-3, 3.0, math.pi / 2], goal=[4.0, 8.0, math.pi / 2])
    err = error_of([outside], workspace=[3.0, 0.0, 10.0, 10.0])
    assert str(err) == "vehicles[0].start: body leaves workspace [3, 0, 10, 10]"
    # The goal's front edge at y = 8 + 2 = 10: on the edge, inside; 1 mm further is not.
    err = error_of([car("a", [4.0, 3.0, math.pi / 2], goal=[4.0, 8.001, math.pi / 2])],
                   workspace=[3.0, 0.0, 10.0, 10.0])  # fmt: skip
    assert err.field == "vehicles[0].goal" and err.reason.startswith("body leaves workspace")


def test_start_bodies_overlapping_a_circle_obstacle() -> None:
    # The car at the origin heading 0 reaches x = 2; a circle of 0.5 m centred at (2.5 + d, 0).
    for d, ok in ((0.0, True), (-1e-6, False), (0.3, True)):
        vehicles = [car("a", [0.0, 0.0, 0.0])]
        obstacles = [{"circle": {"center": [2.5 + d, 0.0], "radius": 0.5}}]
        if ok:
            scenario(vehicles, obstacles=obstacles)
        else:
            err = error_of(vehicles, obstacles=obstacles)
            assert str(err) == "vehicles[0].start: body overlaps obstacles[0]"
    # Off a corner: the corner (2, 1) is sqrt(2) * 0.5 from (2.5, 1.5).
    corner = [{"circle": {"center": [2.5, 1.5], "radius": math.sqrt(0.5) - 1e-9}}]
    scenario([car("a", [0.0, 0.0, 0.0])], obstacles=corner)
    corner[0]["circle"]["radius"] = math.sqrt(0.5) + 1e-9
    assert error_of([car("a", [0.0, 0.0, 0.0])], obstacles=corner).field == "vehicles[0].start"


def test_start_bodies_against_polygons_touching_is_allowed() -> None:
    wall = {"polygon": [[2.0, -3.0], [3.0, -3.0], [3.0, 3.0], [2.0, 3.0]]}  # touches x = 2
    scenario([car("a", [0.0, 0.0, 0.0])], obstacles=[wall])
    err = error_of([car("a", [0.01, 0.0, 0.0])], obstacles=[wall])
    assert str(err) == "vehicles[0].start: body overlaps obstacles[0]"
    # Turned by 90 degrees the car reaches only 1 m towards the wall: clear.
    scenario([car("a", [0.5, 0.0, math.pi / 2])], obstacles=[wall])
    # The car's own goal inside the wall: that pose is named.
    err = error_of([car("a", [0.0, 0.0, 0.0], goal=[2.0, 0.0, 0.0])], obstacles=[wall])
    assert err.field == "vehicles[0].goal"


def test_two_car_starts_overlapping_or_too_close() -> None:
    # Side by side, 2 m wide: touching at y = 2 is allowed, 1 cm closer overlaps.
    scenario([car("a", [0.0, 0.0, 0.0]), car("b", [40.0, 2.0, 0.0], goal=[0.0, 22.0, 0.0])])
    # Goals side by side too.
    err = error_of([car("a", [0.0, 0.0, 0.0]), car("b", [0.0, 1.99, 0.0], goal=[10, 30, 0])])
    assert str(err) == "vehicles[1].start: body overlaps the body of vehicles[0].start"
    err = error_of(
        [car("a", [0.0, 0.0, 0.0]), car("b", [0.0, 2.1, 0.0], goal=[10, 30, 0])],
        min_clearance=0.25,
    )
    assert str(err) == (
        "vehicles[1].start: body 0.1 m from the body of vehicles[0].start, "
        "closer than min_clearance 0.25 m"
    )
    # Head-on, 3.6 m apart (the old disc rule): the cars' fronts overlap by 0.4 m.
    head_on = [car("a", [0.0, 0.0, 0.0], goal=[-9, 0, 0]), car("b", [3.6, 0.0, math.pi])]
    assert error_of(head_on).reason == "body overlaps the body of vehicles[0].start"
    # The pose rule applies as well when min_separation is given.
    err = error_of(
        [car("a", [0.0, 0.0, 0.0]), car("b", [0.0, 3.0, 0.0], goal=[9, 30, 0])],
        min_separation=4.4721,
    )
    assert str(err) == (
        "vehicles[1].start: 3 m from vehicles[0].start, closer than min_separation 4.47 m"
    )


def test_a_disc_against_a_car() -> None:
    disc = {"id": "d", "start": [3.0, 0.0, 0.0], "goal": [3.0, 20.0, 0.0], "radius": 0.5}
    # The car's front edge at x = 2 and the disc's edge at x = 2.5: 0.5 m apart.
    scenario([car("a", [0.0, 0.0, 0.0], goal=[-9.0, 0.0, 0.0]), disc], min_clearance=0.5)
    err = error_of([car("a", [0.0, 0.0, 0.0], goal=[-9.0, 0.0, 0.0]), disc], min_clearance=0.51)
    assert err.field == "vehicles[1].start" and "closer than min_clearance 0.51 m" in err.reason
    point = {**disc, "start": [1.0, 0.5, 0.0], "radius": 0.0}  # a point inside the car
    err = error_of([car("a", [0.0, 0.0, 0.0], goal=[-9.0, 0.0, 0.0]), point])
    assert err.reason == "body overlaps the body of vehicles[0].start"


def test_two_discs_keep_the_sum_of_radii_plus_clearance() -> None:
    a = {"id": "a", "start": [0.0, 0.0, 0.0], "goal": [0.0, 9.0, 0.0], "radius": 0.4}
    b = {"id": "b", "start": [1.0, 0.0, 0.0], "goal": [1.0, 9.0, 0.0], "radius": 0.4}
    scenario([a, b], min_clearance=0.2)
    err = error_of([a, b], min_clearance=0.3)
    assert str(err) == (
        "vehicles[1].start: 1 m from vehicles[0].start, closer than the sum of radii plus "
        "min_clearance 1.1 m (and 1 more problem)"
    )
    # min_separation below the sum of radii: the discs still may not overlap.
    err = error_of([a, {**b, "start": [0.7, 0.0, 0.0], "goal": [9, 9, 0]}], min_separation=0.5)
    assert err.reason == "0.7 m from vehicles[0].start, closer than the sum of radii 0.8 m"


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-4, 4), st.floats(-4, 4), headings, headings, footprints(), footprints(),
    st.floats(0.0, 0.5),
)  # fmt: skip
def test_the_body_rule_agrees_with_shapely(
    x: float, y: float, h0: float, h1: float, f0: Footprint, f1: Footprint, clearance: float
) -> None:
    """Two rectangles are accepted exactly when shapely's distance is at least the clearance
    (and they do not overlap), away from the boundary case."""
    first, second = box(f0, (0.0, 0.0, h0)), box(f1, (x, y, h1))
    gap = first.distance(second)
    overlap = first.intersection(second).area > 1e-9
    vehicles = [
        {"id": "a", "start": [0.0, 0.0, h0], "goal": [100, 0, 0], "footprint": f0.to_dict()},
        {"id": "b", "start": [x, y, h1], "goal": [100, 50, 0], "footprint": f1.to_dict()},
    ]
    if overlap or gap < clearance - 1e-6:
        err = error_of(vehicles, min_clearance=clearance)
        assert err.field == "vehicles[1].start"
    elif gap > clearance + 1e-6:
        scenario(vehicles, min_clearance=clearance)
