"""Rectangular bodies in the verifier: the head-on pair whose discs clear but whose cars overlap,
overlaps and edge crossings between samples, the step bound (B1) against densely sampled true
motion, shapely agreement of the body distances, and the body heading of a reversing car."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from verification.closed_forms import (
    A_R,
    A_T,
    V_MAX,
    Arc,
    Line,
    Profile,
    drive,
    failed_names,
    grid,
    make_plan,
)

from fleetplan.model.result import Plan, Samples, VehicleTrajectory
from fleetplan.model.scenario import Scenario
from fleetplan.verification.bodies import (
    BODY_NEAR,
    Body,
    StepBodies,
    closest_body_gaps,
    sampled_gaps,
    swept_hulls,
)
from fleetplan.verification.judge import verify

CAR = {"front": 2.0, "rear": 1.0, "width": 2.0}  # CL-CBS's car: corners 2.24 m from the rear axle
A_BOUND = math.hypot(A_T, A_R)
DT = 0.01
REST_DELTA = A_BOUND * DT**2 / 8  # (B1) over a step without turning


def car_body(front: float = 2.0, rear: float = 1.0, width: float = 2.0) -> Body:
    half = width / 2
    corners = np.array([[front, -half], [front, half], [-rear, half], [-rear, -half]])
    return Body(corners, 0.0, A_BOUND)


def polygon(body: Body, x: float, y: float, heading: float) -> shapely.Polygon:
    """The body at one pose, as shapely sees it (independent of the module's rotations)."""
    c, s = math.cos(heading), math.sin(heading)
    return shapely.Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in body.corners])


def line_drive(
    vid: str,
    start: tuple[float, float],
    length: float,
    t: np.ndarray,
    *,
    depart: float = 0.0,
    reverse: bool = False,
    motion: float = 0.0,
    v: float = V_MAX,
) -> VehicleTrajectory:
    """Straight along ``motion`` (rad) with the trapezoid profile, leaving at ``depart``; in
    reverse the body heading is ``motion + pi`` and the speed negative."""
    route = Line(start, motion, length)
    prof = Profile(length, v, A_T)
    s, sd, sdd = prof(np.clip(t - depart, 0.0, None))
    sdd = np.where(t < depart, 0.0, sdd)
    p, heading, _ = route.at(s)
    sign = -1.0 if reverse else 1.0
    samples = Samples(
        t=t,
        x=p[:, 0],
        y=p[:, 1],
        heading=(heading + (2.0 if reverse else 1.0) * math.pi) % (2.0 * math.pi) - math.pi,
        v=sign * sd,
        a_t=sign * sdd,
        a_r=np.zeros_like(t),
    )
    return VehicleTrajectory(
        id=vid,
        finish_time=depart + prof.T,
        segments=route.segments(),
        samples=samples,
        directions=(-1 if reverse else 1,),
        departure=depart,
        path_length=length,
    )


def scene(vehicles: list[dict], v_max: float = V_MAX, **extra) -> Scenario:
    limits = {"v_max": v_max, "a_t_max": A_T, "a_r_max": A_R, "allow_reverse": True}
    return Scenario.from_dict({"name": "bodies", "limits": limits, "vehicles": vehicles, **extra})


def vehicle(vid: str, start, goal, body: dict | float) -> dict:
    shape = {"footprint": body} if isinstance(body, dict) else {"radius": body}
    return {"id": vid, "start": list(start), "goal": list(goal), **shape}


def head_on(gap: float, body: dict | float = CAR) -> tuple[Scenario, Plan]:
    """Car a drives 5 m along x and stops facing car b, whose rear axle is then ``gap`` ahead
    and which faces a (heading pi); once a has stopped, b backs away 5 m."""
    L = 5.0
    T = Profile(L, V_MAX, A_T).T  # 7 s
    t = grid(2 * T, DT)
    a = line_drive("a", (0.0, 0.0), L, t)
    b = line_drive("b", (L + gap, 0.0), L, t, depart=T, reverse=True)
    sc = scene(
        [
            vehicle("a", (0.0, 0.0, 0.0), (L, 0.0, 0.0), body),
            vehicle("b", (L + gap, 0.0, math.pi), (2 * L + gap, 0.0, math.pi), body),
        ]
    )
    return sc, make_plan([a, b], name="bodies")


# --- verify: the body rule -------------------------------------------------------------------------
def test_head_on_cars_whose_discs_clear_overlap_and_are_rejected():
    # The old conversion's discs (1.8 m at the rear axle) clear: poses 3.601 m apart.
    discs, plan = head_on(3.601, body=1.8)
    assert verify(discs, plan).ok
    # The cars' fronts (2 m ahead of each rear axle) overlap by 4 - 3.601 = 0.399 m.
    sc, plan = head_on(3.601)
    report = verify(sc, plan)
    assert failed_names(report) == {"separation.body"}
    (chk,) = report.failed("separation.body")
    assert chk.vehicle == "a-b" and chk.limit == 0.0
    # The rigid bodies meet, so the bound is distance 0 less the delta of the one that moves
    # (the other's two samples are identical: a stop, delta 0, B1').
    assert chk.worst == pytest.approx(-REST_DELTA, rel=1e-6)
    # b backs away facing a: its front is where its heading (pi) says, against its motion. Were
    # the body turned with the motion, b's rear (1 m) would face a and the pair clear 0.601 m.
    assert "overlap by 0.399 m at t=7 s" in chk.message
    assert chk.time == pytest.approx(7.0)  # a stops there, the deepest sampled overlap
    assert report.metrics["closest_body_pair"] == "a-b"
    # Without min_separation no pose rule applies to a pair of cars.
    assert not [c for c in report.checks if c.name == "separation"]


def test_head_on_cars_apart_pass_with_the_exact_gap():
    sc, plan = head_on(4.01)
    report = verify(sc, plan)
    assert report.ok, report.summary()
    m = report.metrics
    # One of the two is stopped over the closest step (delta 0, B1').
    assert m["closest_body_gap"] == pytest.approx(0.01 - REST_DELTA, abs=1e-9)
    assert m["closest_body_pair"] == "a-b"
    assert m["closest_body_time"] == pytest.approx(7.0, abs=1e-6)  # a arrives, b leaves
    (chk,) = [c for c in report.checks if c.name == "separation.body"]
    assert chk.ok and chk.worst == pytest.approx(m["closest_body_gap"])


def test_bodies_far_apart_are_only_known_to_be_beyond_body_near():
    sc, plan = head_on(9.0)  # fronts 5 m apart at the closest
    report = verify(sc, plan)
    assert report.ok
    m = report.metrics
    assert m["closest_body_gap"] == BODY_NEAR
    assert m["closest_body_pair"] is None and m["closest_body_time"] is None
    assert f"every pair over {BODY_NEAR:g} m apart" in report.summary()
    near = verify(*head_on(4.01))
    assert "closest bodies: lower bound 0.00998821 m apart (a-b at t=7 s)" in near.summary()


def test_min_clearance_and_min_separation_hold_as_well():
    sc, plan = head_on(4.01)
    sc = sc.model_copy(update={"min_clearance": 0.1})
    report = verify(sc, plan)
    assert failed_names(report) == {"separation.body"}
    assert report.failed("separation.body")[0].limit == 0.1
    assert "come within 0.01 m" in report.failed("separation.body")[0].message
    # min_separation bounds the poses of a pair of cars (the pose rule).
    sc, plan = head_on(4.01)
    report = verify(sc.model_copy(update={"min_separation": 4.2}), plan)
    assert failed_names(report) == {"separation"}


def car_and_disc(gap: float) -> tuple[Scenario, Plan]:
    """Car a meets disc b (radius 0.5) whose centre is then ``gap`` ahead of a's rear axle."""
    L = 5.0
    T = Profile(L, V_MAX, A_T).T
    t = grid(2 * T, DT)
    a = line_drive("a", (0.0, 0.0), L, t)
    b = line_drive("b", (L + gap, 0.0), L, t, depart=T, reverse=True)
    sc = scene(
        [
            vehicle("a", (0.0, 0.0, 0.0), (L, 0.0, 0.0), CAR),
            vehicle("b", (L + gap, 0.0, math.pi), (2 * L + gap, 0.0, math.pi), 0.5),
        ]
    )
    return sc, make_plan([a, b], name="bodies")


def test_a_car_and_a_disc():
    report = verify(*car_and_disc(2.8))
    assert report.ok, report.summary()
    # The disc's centre 2.8 m from the axle: 0.8 m from the car's front, less its radius.
    assert report.metrics["closest_body_gap"] == pytest.approx(0.3 - REST_DELTA, abs=1e-9)
    report = verify(*car_and_disc(2.45))
    assert failed_names(report) == {"separation.body"}
    assert "overlap by 0.05 m" in report.failed("separation.body")[0].message


def test_reversing_car_body_follows_the_sample_heading():
    # A car with heading 0 backs 5 m towards the workspace's left edge (moving -x) and stops with
    # its rear axle 1.0005 m from the edge: only its rear (1 m) is behind the axle, so it stays
    # inside by 0.5 mm. Were the body turned with the motion, its front (2 m) would be 1 m out.
    t = grid(Profile(5.0, V_MAX, A_T).T, DT)
    start = (6.0005, 2.0)
    car = line_drive("r", start, 5.0, t, reverse=True, motion=math.pi)
    assert car.samples.heading[0] == pytest.approx(0.0, abs=1e-12)
    sc = scene(
        [vehicle("r", (*start, 0.0), (1.0005, 2.0, 0.0), CAR)], workspace=[0.0, 0.0, 20.0, 4.0]
    )
    report = verify(sc, make_plan([car], name="bodies"))
    assert report.ok, report.summary()
    (chk,) = [c for c in report.checks if c.name == "workspace"]
    assert chk.worst == pytest.approx(0.0005 - REST_DELTA, abs=1e-9)
    # Per step, the front corners are where the heading says: opposite the motion.
    steps = StepBodies.of(car_body(), car.samples.t, car.samples.positions, car.samples.heading)
    motion = steps.p1[300] - steps.p0[300]
    front = steps.offsets[300, :2].mean(axis=0)
    assert motion[0] < 0.0
    assert front == pytest.approx([2.0, 0.0])


# --- verify: between samples -----------------------------------------------------------------------
FAST = 5.0  # m/s: a car that covers more than its length (3 m) per coarse step


def coarse_car(obstacles: list[dict]) -> tuple[Scenario, Plan, VehicleTrajectory]:
    """A car 60 m along y = 0 at up to 5 m/s, sampled every 0.786 s (28 steps): at cruise
    consecutive sampled bodies leave 0.93 m of the lane between them."""
    prof = Profile(60.0, FAST, A_T)  # 10 s up to 5 m/s, 2 s cruise, 10 s down: T = 22 s
    t = grid(prof.T, 0.8)
    car = line_drive("c", (0.0, 0.0), 60.0, t, v=FAST)
    sc = scene([vehicle("c", (0, 0, 0), (60, 0, 0), CAR)], obstacles=obstacles, v_max=FAST)
    return sc, make_plan([car], name="bodies"), car


def test_obstacle_between_samples_is_caught_by_the_swept_body():
    _, _, car = coarse_car([])
    t, xs = car.samples.t, car.samples.x
    k = 13  # cruising: the front at sample 13 and the rear at sample 14 leave a gap
    front, rear = xs[k] + 2.0, xs[k + 1] - 1.0
    assert rear - front == pytest.approx(FAST * (t[1] - t[0]) - 3.0)
    assert rear - front > 0.9
    box = [[front + 0.3, 0.5], [rear - 0.3, 0.5], [rear - 0.3, 0.8], [front + 0.3, 0.8]]
    sampled = shapely.distance(shapely.Polygon(box), [polygon(car_body(), x, 0.0, 0.0) for x in xs])
    delta = A_BOUND * (t[1] - t[0]) ** 2 / 8  # no turning
    # A sample test, even with its bodies grown by delta, would see the box clear.
    assert np.min(sampled) == pytest.approx(0.3) and np.min(sampled) > 3 * delta
    sc, plan, _ = coarse_car([{"polygon": box}])
    report = verify(sc, plan)
    assert failed_names(report) == {"obstacle"}
    (chk,) = report.failed("obstacle")
    assert chk.worst == pytest.approx(-delta)  # the swept body meets the box
    assert "obstacle 0 (polygon)" in chk.message and "body overlaps" in chk.message
    assert t[k] < chk.time < t[k + 1]
    # A circle there too; beside the lane (0.2 m from the body's side) they clear by 0.2 - delta.
    sc, plan, _ = coarse_car([{"circle": {"center": [0.5 * (front + rear), 0.6], "radius": 0.2}}])
    assert failed_names(verify(sc, plan)) == {"obstacle"}
    beside = [
        {"polygon": [[front, 1.2], [rear, 1.2], [rear, 1.5], [front, 1.5]]},
        {"circle": {"center": [30.0, -1.5], "radius": 0.3}},
    ]
    sc, plan, _ = coarse_car(beside)
    report = verify(sc, plan)
    assert report.ok, report.summary()
    (chk,) = [c for c in report.checks if c.name == "obstacle"]
    assert chk.worst == pytest.approx(0.2 - delta, abs=1e-9)
    assert report.metrics["min_clearance"] == pytest.approx(0.2 - delta, abs=1e-9)


def test_an_obstacle_far_from_every_body_is_only_bounded():
    sc, plan, _ = coarse_car([{"circle": {"center": [30.0, 9.0], "radius": 0.5}}])
    report = verify(sc, plan)
    assert report.ok
    (chk,) = [c for c in report.checks if c.name == "obstacle"]
    assert chk.worst == BODY_NEAR and chk.time is not None and math.isnan(chk.time)
    assert "none within" in chk.message


def arc_car(step: float, R: float = 3.0) -> tuple[VehicleTrajectory, Arc, Profile]:
    """A car (CL-CBS size) on a left quarter circle of radius ``R`` about the origin, polar
    angle -pi/4 to pi/4, sampled every ``step`` s."""
    arc = Arc((0.0, 0.0), R, -math.pi / 4, math.pi / 2)
    prof = Profile(arc.length, V_MAX, A_T)
    t = grid(prof.T, step)
    return drive("q", arc, prof, t), arc, prof


def dense_bodies(arc: Arc, prof: Profile, t0: float, t1: float, n: int = 400):
    """The true body at ``n`` instants of ``[t0, t1]``: corners ``(n, 4, 2)``."""
    s, _, _ = prof(np.linspace(t0, t1, n))
    p, heading, _ = arc.at(s)
    c, sn = np.cos(heading)[:, None], np.sin(heading)[:, None]
    u, v = car_body().corners.T
    return np.stack([p[:, :1] + c * u - sn * v, p[:, 1:] + sn * u + c * v], axis=-1)


def test_workspace_left_between_samples_is_caught():
    car, arc, prof = arc_car(1.2)
    t = car.samples.t
    corners = np.concatenate([dense_bodies(arc, prof, a, b) for a, b in itertools.pairwise(t)])
    p, h = car.samples.positions, car.samples.heading
    sampled = np.array(
        [shapely.get_coordinates(polygon(car_body(), *q, th)) for q, th in zip(p, h)]
    )
    true_max, sampled_max = corners[..., 0].max(), sampled[..., 0].max()
    assert true_max > sampled_max + 0.015  # the body bulges out between samples
    xmax = 0.5 * (true_max + sampled_max)
    start, goal = (*p[0], h[0]), (*p[-1], h[-1])
    sc = scene([vehicle("q", start, goal, CAR)], workspace=[-10.0, -10.0, xmax, 10.0])
    report = verify(sc, make_plan([car], name="bodies"))
    assert failed_names(report) == {"workspace"}
    (chk,) = report.failed("workspace")
    assert chk.worst <= xmax - true_max  # conservative: at least the true excursion


# --- the step bound (B1) against dense true motion ---------------------------------------------
@settings(max_examples=40, deadline=None)
@given(
    R=st.floats(1.5, 20.0),
    step=st.floats(0.05, 1.0),
    front=st.floats(0.0, 3.0),
    rear=st.floats(0.1, 2.0),
    width=st.floats(0.3, 3.0),
    reverse=st.booleans(),
)
def test_swept_body_grown_by_delta_holds_the_true_body(R, step, front, rear, width, reverse):
    # Constant-curvature motion, |a| within A_BOUND (a_r = v^2 / R <= 1 / 1.5 < A_R).
    arc = Arc((0.0, 0.0), R, 0.3, 1.0)
    prof = Profile(arc.length, V_MAX, A_T)
    t = grid(prof.T, step)
    s, _, _ = prof(t)
    p, heading, _ = arc.at(s)
    flip = math.pi if reverse else 0.0
    body = car_body(front, rear, width)
    steps = StepBodies.of(body, t, p, heading + flip)
    hulls = swept_hulls(steps.p0, steps.p1, steps.offsets)
    for k in range(t.size - 1):
        sd, _, _ = prof(np.linspace(t[k], t[k + 1], 60))
        q, th, _ = arc.at(sd)
        c, sn = np.cos(th + flip)[:, None], np.sin(th + flip)[:, None]
        u, v = body.corners.T
        corners = np.stack([q[:, :1] + c * u - sn * v, q[:, 1:] + sn * u + c * v], axis=-1)
        away = shapely.distance(hulls[k], shapely.points(corners.reshape(-1, 2)))
        assert np.max(away) <= steps.delta[k] + 1e-9


@settings(max_examples=30, deadline=None)
@given(
    R=st.floats(2.0, 10.0),
    offset=st.floats(-3.0, 3.0),
    lateral=st.floats(1.0, 6.0),
    step=st.floats(0.05, 0.6),
    phase=st.floats(0.0, 2.0),
)
def test_pair_bound_is_below_the_true_least_distance(R, offset, lateral, step, phase):
    # Car i on an arc, car j driving straight past it; the bound never exceeds the distance of
    # the densely sampled true bodies, and is close to it (the deltas are small).
    arc = Arc((0.0, 0.0), R, -0.5, 1.0)
    pa = Profile(arc.length, V_MAX, A_T)
    line = Line((R + lateral, offset - 3.0), math.pi / 2, 6.0)
    pl = Profile(6.0, V_MAX, A_T)
    T = max(pa.T, pl.T + phase)
    t = grid(T, step)
    sa, _, _ = pa(t)
    sl, _, _ = pl(np.clip(t - phase, 0.0, None))
    (p_i, h_i, _), (p_j, h_j, _) = arc.at(sa), line.at(sl)
    body = car_body()
    steps = [StepBodies.of(body, t, p_i, h_i), StepBodies.of(body, t, p_j, h_j)]
    gaps = closest_body_gaps(steps, np.array([0]), np.array([1]), threshold=np.inf)
    # The broad phase only drops steps that stay beyond the threshold.
    near = closest_body_gaps(steps, np.array([0]), np.array([1]), threshold=BODY_NEAR)
    assert near.gap[0] == pytest.approx(min(gaps.gap[0], BODY_NEAR), abs=1e-12)
    td = np.linspace(0.0, T, 6000)
    (qi, thi, _) = arc.at(pa(td)[0])
    (qj, thj, _) = line.at(pl(np.clip(td - phase, 0.0, None))[0])
    # The bound is a distance (overlapping bodies: 0 less the deltas), the true one too.
    true = np.min(np.maximum(sampled_gaps((body, body), (qi, qj), (thi, thj)), 0.0))
    assert gaps.gap[0] <= true + 1e-9
    assert gaps.gap[0] >= true - 2 * (steps[0].delta.max() + steps[1].delta.max()) - 0.01


# --- shapely agreement -----------------------------------------------------------------------------
pose = st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi))
dims = st.tuples(st.floats(0.0, 3.0), st.floats(0.1, 3.0), st.floats(0.2, 3.0))


@settings(max_examples=200, deadline=None)
@given(pa=pose, pb=pose, da=dims, db=dims)
def test_sampled_gap_is_the_polygon_distance_or_minus_the_overlap(pa, pb, da, db):
    a, b = car_body(*da), car_body(*db)
    g = sampled_gaps(
        (a, b), (np.array([pa[:2]]), np.array([pb[:2]])), (np.array([pa[2]]), np.array([pb[2]]))
    )[0]
    A, B = polygon(a, *pa), polygon(b, *pb)
    if g > 0:
        assert g == pytest.approx(A.distance(B), abs=1e-9)
        return
    assert A.intersects(B) or A.distance(B) < 1e-9
    # The depth of two overlapping convex polygons: the least overlap of their projections on
    # the edge normals of both (separating axes), here computed from the corners alone.
    ca = np.asarray(A.exterior.coords)[:4]
    cb = np.asarray(B.exterior.coords)[:4]
    normals = [
        np.array([-e[1], e[0]]) / np.hypot(*e) for c in (ca, cb) for e in np.diff(c[:3], axis=0)
    ]
    overlap = min(
        min((ca @ n).max() - (cb @ n).min(), (cb @ n).max() - (ca @ n).min()) for n in normals
    )
    assert -g == pytest.approx(overlap, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(pa=pose, pb=pose, da=dims, db=dims, move=st.tuples(st.floats(-4, 4), st.floats(-4, 4)))
def test_pair_gap_over_a_step_is_the_least_distance_of_translating_bodies(pa, pb, da, db, move):
    # No turning and equal samples of a's pose: the bound is the exact least distance of the
    # rigid bodies, less the deltas; against 2001 translated copies (dense, within 1 mm).
    a, b = car_body(*da), car_body(*db)
    t = np.array([0.0, 1.0])
    pa0 = np.array([pa[:2], pa[:2]])
    pb0 = np.array([pb[:2], np.add(pb[:2], move)])
    steps = [
        StepBodies.of(a, t, pa0, np.full(2, pa[2])),
        StepBodies.of(b, t, pb0, np.full(2, pb[2])),
    ]
    got = closest_body_gaps(steps, np.array([0]), np.array([1]), threshold=np.inf).gap[0]
    A = polygon(a, *pa)
    f = np.linspace(0.0, 1.0, 2001)[:, None]
    corners = np.asarray(polygon(b, *pb).exterior.coords)[:4]  # (4, 2)
    copies = shapely.polygons(corners[None] + f[:, :, None] * np.asarray(move))  # (2001,)
    dense = float(np.min(shapely.distance(A, copies)))
    grow = steps[0].delta[0] + steps[1].delta[0]
    assert got + grow <= dense + 1e-9
    assert got + grow >= dense - 1e-3 * math.hypot(*move) - 1e-9


def test_far_pairs_are_only_known_to_be_beyond_the_threshold():
    body = car_body()
    t = np.array([0.0, 1.0])
    far = [StepBodies.of(body, t, np.array([[x, 0.0], [x, 0.0]]), np.zeros(2)) for x in (0, 9)]
    gaps = closest_body_gaps(far, np.array([0]), np.array([1]), threshold=BODY_NEAR)
    assert gaps.gap[0] == BODY_NEAR and gaps.step[0] == -1
    exact = closest_body_gaps(far, np.array([0]), np.array([1]), threshold=np.inf)
    assert exact.gap[0] == pytest.approx(9.0 - 3.0)  # both parked: stops (B1')
