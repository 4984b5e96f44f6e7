"""Initial routes: which pieces a vehicle's path has and where its via-points start.

A vehicle whose straight line from start to goal meets no inflated obstacle (paper eqs. 18-19)
gets one piece. Otherwise via-points are placed, and the swarm then refines their positions and
headings together with every piece's (d1, d2):

* one circle in the way: the paper's construction (Section III-B, Fig. 2, eqs. 16-22). The
  circle is inflated to r_j + r_b; the tangent lines from the vehicle and from the goal to it
  meet at the via-points P (one side) and Q (the other); we keep the one with the shorter route
  S-P-G (the paper keeps the one closest to the goal; for a via-point on a tangent line both
  rules agree in all but near-symmetric cases, where the shorter route is what a user expects);
* anything else (polygons, several obstacles): the shortest route through a visibility graph
  whose nodes are the corners of the inflated obstacles (circles by a circumscribed octagon,
  polygons by shapely's mitred buffer), with the start and goal; its inner corners become the
  via-points.

A via-point's heading is the bisector of the route's directions before and after it. Obstacles
are inflated a little more (``MARGIN``) than the vehicle radius so a smooth curve through a
corner-hugging route still has room.

Three more cases a single cubic cannot do: two vehicles head-on along one line both keep right
through a via-point (:func:`keep_right_encoding`; a car among them is offered no car route
along the line, :func:`straight_line`); a goal straight behind or ahead with a
reversed heading gets a turn-around via-point (:func:`turnaround_via`); with reverse gear,
:func:`candidate_encodings` adds route shapes with cusps (backing out, backing in, both, all
reverse) for the solo search to choose from.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from types import SimpleNamespace

import numpy as np
import shapely
from numpy.typing import NDArray

from fleetplan import kernels
from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.geometry.obstacles import ObstacleField, segment_point_distance
from fleetplan.model.limits import Limits
from fleetplan.model.vehicle import Vehicle
from fleetplan.routing.car.collision import Collider, clear_length
from fleetplan.routing.car.routes import car_route

FloatArray = NDArray[np.float64]

#: Extra inflation of obstacles for route corners, as a fraction of the inflated size, plus metres.
MARGIN_FRACTION = 0.15
MARGIN_M = 0.02
#: Car routes (:func:`car_encoding`): planning radius over the turning radius, clearance kept
#: from obstacles and walls (m), and the search budget (node expansions, about 0.5 ms each).
CAR_RADIUS_FACTOR = 1.1
CAR_CLEARANCE = 0.1
CAR_EXPANSIONS = 4000
#: Tight routes for a start or goal in a tight spot (free travel below :data:`TIGHT_TRAVEL_M`)
#: or where the car route found none: the same search with a planning radius 4 % above the
#: turning radius (the search's curvature margin is 2 %), clearance just above the search's
#: margin (1 cm) plus the cubics' sagitta, and cells a tenth of the turning radius, so that
#: steps of 0.45 m, and 0.15 m where blocked, fit a pocket (it shuffles out of a boxed-in pose);
#: the budget is this many times that of the car routes.
TIGHT_RADIUS_FACTOR = 1.04
TIGHT_CLEARANCE = 0.03
TIGHT_RESOLUTION = 0.1
TIGHT_EXPANSIONS_FACTOR = 5


def initial_encodings(
    vehicles: Sequence[Vehicle], separation: FloatArray, obstacles: ObstacleField
) -> list[VehicleEncoding]:
    """One encoding per vehicle (see the module docstring); ``separation`` ``(V, V)`` (m).

    Head-on pairs: a single cubic whose start and goal headings lie along its chord cannot leave
    that line, whatever (d1, d2), and two vehicles driving opposite ways along (nearly) one line
    cannot pass by waiting either. Such a vehicle gets a via-point at its midpoint moved to its
    right by the separation (both keep right, as on a road), which the swarm then refines.
    """
    encodings = [
        route_encoding(
            np.asarray(v.start, dtype=float), np.asarray(v.goal, dtype=float), v.radius, obstacles
        )
        for v in vehicles
    ]
    sep = np.asarray(separation, dtype=float)
    for i in head_on_vehicles(encodings, sep):
        encodings[i] = keep_right_encoding(encodings[i], float(sep[i].max(initial=0.0)), obstacles)
    return encodings


def _straight(enc: VehicleEncoding, tol: float = 0.05) -> bool:
    chord = enc.goal[:2] - enc.start[:2]
    if enc.n_via or np.hypot(*chord) < 1e-9:
        return False
    ang = np.arctan2(chord[1], chord[0])
    return bool(
        abs(np.angle(np.exp(1j * (enc.start[2] - ang)))) < tol
        and abs(np.angle(np.exp(1j * (enc.goal[2] - ang)))) < tol
    )


def head_on_vehicles(encodings: Sequence[VehicleEncoding], sep: FloatArray) -> list[int]:
    """Vehicles on a straight single piece that meet another one head-on along its line
    (closer than the separation ``sep`` ``(V, V)``)."""
    out = []
    n = len(encodings)
    for i in range(n):
        if not _straight(encodings[i]):
            continue
        a0, a1 = encodings[i].start[:2], encodings[i].goal[:2]
        da = (a1 - a0) / np.hypot(*(a1 - a0))
        for j in range(n):
            if j == i:
                continue
            b0, b1 = encodings[j].start[:2], encodings[j].goal[:2]
            db = b1 - b0
            if np.hypot(*db) < 1e-9 or np.dot(da, db / np.hypot(*db)) > -0.5:
                continue
            near = shapely.LineString([a0, a1]).distance(shapely.LineString([b0, b1]))
            if near < sep[i, j] + 1e-9:
                out.append(i)
                break
    return out


def keep_right_encoding(
    enc: VehicleEncoding, offset: float, obstacles: ObstacleField
) -> VehicleEncoding:
    """Two pieces through the midpoint moved ``offset`` to the right of the travel direction."""
    a0, a1 = enc.start[:2], enc.goal[:2]
    chord = a1 - a0
    length = float(np.hypot(*chord))
    heading = float(np.arctan2(chord[1], chord[0]))
    right = np.array([np.sin(heading), -np.cos(heading)])
    mid = 0.5 * (a0 + a1) + min(offset, 0.45 * length) * right
    via = np.array([[mid[0], mid[1], heading]])
    half = np.array([[0.3 * length, 0.3 * length, 0.8]])
    return VehicleEncoding(enc.start, enc.goal, via, half, (1, 1), enc.timing, enc.delay_max)


def tangent_via_points(
    start: FloatArray, goal: FloatArray, center: FloatArray, radius: float
) -> list[FloatArray]:
    """The paper's via-point candidates P and Q (Fig. 2) around one circle of ``radius``.

    From each of ``start`` and ``goal`` there are two tangents to the circle; the tangent on the
    left of start->centre meets the goal's tangent on the same side of the centre line at P,
    likewise on the right at Q. Returns those that exist (both points must lie outside the
    circle; parallel tangents give none).
    """
    out = []
    for side in (1.0, -1.0):
        d1 = _tangent_direction(start, center, radius, side)
        d2 = _tangent_direction(goal, center, radius, -side)
        if d1 is None or d2 is None:
            continue
        # start + t d1 = goal + u d2
        m = np.column_stack([d1, -d2])
        if abs(np.linalg.det(m)) < 1e-9:
            continue
        t, u = np.linalg.solve(m, goal - start)
        if t <= 0 or u <= 0:
            continue
        out.append(start + t * d1)
    return out


def _tangent_direction(
    p: FloatArray, center: FloatArray, radius: float, side: float
) -> FloatArray | None:
    """Unit direction from p along its tangent to the circle on ``side`` (+1 left, -1 right)."""
    v = center - p
    dist = float(np.hypot(*v))
    if dist <= radius:
        return None
    half = np.arcsin(radius / dist)
    base = np.arctan2(v[1], v[0])
    ang = base + side * half
    return np.array([np.cos(ang), np.sin(ang)])


def _corners(obstacles: ObstacleField, radius: float) -> list[FloatArray]:
    """Route nodes: corners of every obstacle grown by radius and the margin."""
    pts: list[FloatArray] = []
    for c, r in zip(obstacles.centers, obstacles.radii):
        grow = (r + radius) * (1 + MARGIN_FRACTION) + MARGIN_M
        ring = grow / np.cos(np.pi / 8)  # circumscribed octagon
        ang = np.arange(8) * np.pi / 4 + np.pi / 8
        pts.extend(np.asarray(c) + ring * np.column_stack([np.cos(ang), np.sin(ang)]))
    for poly in obstacles.polygons:
        size = np.sqrt(max(poly.area, 1e-12))
        grown = poly.buffer(radius + MARGIN_FRACTION * size * 0.25 + MARGIN_M, join_style="mitre")
        pts.extend(np.asarray(grown.exterior.coords)[:-1])
    return pts


#: Segment-centre distances computed at once in Router.segments_free.
SEGMENT_BLOCK = 1 << 18


class Router:
    """Visibility graph over the corners of the obstacles grown for one vehicle radius.

    Corner-to-corner edges are computed once (circles in closed form, polygons with shapely, all
    segments in one call); a query adds only the edges from its start and goal. Segment tests
    against circles use the distance from the centre to the segment, with a hair of tolerance so
    that edges tangent to a grown circle are allowed.
    """

    def __init__(self, obstacles: ObstacleField, radius: float) -> None:
        self.obstacles = obstacles
        self.radius = radius
        self.centers = obstacles.centers
        self.reach = obstacles.radii + radius
        self.polys = [
            p.buffer(radius, quad_segs=16) if radius > 0 else p for p in obstacles.polygons
        ]
        for poly in self.polys:
            shapely.prepare(poly)
        corners = [
            p for p in _corners(obstacles, radius) if _inside_workspace(p, obstacles, radius)
        ]
        pts = np.asarray(corners, dtype=float).reshape(-1, 2)
        pts = pts[~self.inside(pts)] if len(pts) else pts
        self.nodes = pts
        n = len(pts)
        ii, jj = np.triu_indices(n, k=1)
        free = self.segments_free(pts[ii], pts[jj]) if n > 1 else np.zeros(0, dtype=bool)
        self.adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        lengths = np.linalg.norm(pts[ii] - pts[jj], axis=1) if n > 1 else np.zeros(0)
        for a, b, ok, w in zip(ii[free], jj[free], free[free], lengths[free]):
            self.adj[a].append((int(b), float(w)))
            self.adj[b].append((int(a), float(w)))

    def inside(self, pts: FloatArray) -> NDArray[np.bool_]:
        """Points ``(N, 2)`` strictly inside a grown obstacle."""
        hit = np.zeros(len(pts), dtype=bool)
        if len(self.reach):
            d = np.linalg.norm(pts[:, None, :] - self.centers[None], axis=-1)
            hit |= np.any(d < self.reach[None] * (1 - 1e-9), axis=1)
        for poly in self.polys:
            hit |= shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
        return hit

    def segments_free(self, a: FloatArray, b: FloatArray) -> NDArray[np.bool_]:
        """Which segments a-b ``(E, 2)`` miss every grown obstacle (eqs. 18-19, vectorised)."""
        free = np.ones(len(a), dtype=bool)
        if len(self.reach):
            free = segments_clear_of_circles(a, b, self.centers, self.reach * (1 - 1e-6))
        if self.polys and np.any(free):
            idx = np.flatnonzero(free)
            lines = shapely.linestrings(np.stack([a[idx], b[idx]], axis=1))
            for poly in self.polys:
                hit = shapely.intersects(lines, poly) & ~shapely.touches(lines, poly)
                free[idx[hit]] = False
        return free

    def route(self, start: FloatArray, goal: FloatArray) -> list[FloatArray] | None:
        """Inner corners of the shortest free polyline start -> goal, or None when none exists."""
        n = len(self.nodes)
        if self.segments_free(start[None], goal[None])[0]:
            return []
        ends = np.stack([start, goal])
        dist = np.full(n + 2, np.inf)
        prev = np.full(n + 2, -1)
        extra: list[list[tuple[int, float]]] = [[] for _ in range(n + 2)]
        if n:
            for e, idx in ((0, n), (1, n + 1)):
                ok = self.segments_free(np.repeat(ends[e][None], n, axis=0), self.nodes)
                w = np.linalg.norm(self.nodes - ends[e], axis=1)
                for k in np.flatnonzero(ok):
                    extra[idx].append((int(k), float(w[k])))
                    extra[int(k)].append((idx, float(w[k])))
        dist[n] = 0.0
        heap = [(0.0, n)]
        while heap:
            d, u = heapq.heappop(heap)
            if d > dist[u]:
                continue
            if u == n + 1:
                break
            for v, w in (self.adj[u] if u < n else []) + extra[u]:
                if d + w < dist[v]:
                    dist[v] = d + w
                    prev[v] = u
                    heapq.heappush(heap, (d + w, v))
        if not np.isfinite(dist[n + 1]):
            return None
        out = []
        u = int(prev[n + 1])
        while u != n and u >= 0:
            out.append(self.nodes[u].copy())
            u = int(prev[u])
        return out[::-1]


def _segments_clear_compiled(
    fast: SimpleNamespace, a: FloatArray, b: FloatArray, centers: FloatArray, allowed: FloatArray
) -> NDArray[np.bool_]:
    """:func:`segments_clear_of_circles` by the compiled kernel."""
    free = np.ones(len(a), dtype=bool)
    fast.segments_clear(
        np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(b, dtype=float),
        np.ascontiguousarray(centers, dtype=float),
        allowed,
        free,
    )
    return free


@kernels.dispatch(_segments_clear_compiled)
def segments_clear_of_circles(
    a: FloatArray, b: FloatArray, centers: FloatArray, allowed: FloatArray
) -> NDArray[np.bool_]:
    """Which segments a-b ``(E, 2)`` keep at least ``allowed`` ``(C,)`` from every centre
    ``(C, 2)``: ``(E,)``."""
    free = np.ones(len(a), dtype=bool)
    # All centres at once for a block of segments: a query of one segment is one call, and a
    # block of E x C distances keeps memory bounded.
    block = max(1, SEGMENT_BLOCK // len(allowed))
    for lo in range(0, len(a), block):
        sl = slice(lo, lo + block)
        d = segment_point_distance(a[sl, None], b[sl, None], centers[None])
        free[sl] = np.all(d >= allowed, axis=1)
    return free


_ROUTERS: dict[tuple[int, float], Router] = {}


def router_for(obstacles: ObstacleField, radius: float) -> Router:
    """The :class:`Router` of these obstacles and radius, built once per planning run."""
    key = (id(obstacles), float(radius))
    r = _ROUTERS.get(key)
    if r is None or r.obstacles is not obstacles:
        if len(_ROUTERS) > 16:
            _ROUTERS.clear()
        r = _ROUTERS[key] = Router(obstacles, radius)
    return r


def visibility_route(
    start: FloatArray, goal: FloatArray, obstacles: ObstacleField, radius: float
) -> list[FloatArray] | None:
    """Shortest polyline start -> goal through obstacle corners avoiding the inflated obstacles.

    Returns the inner corners (possibly empty), or None when no route exists.
    """
    return router_for(obstacles, radius).route(np.asarray(start, float), np.asarray(goal, float))


def _inside_workspace(p: FloatArray, obstacles: ObstacleField, radius: float) -> bool:
    if obstacles.workspace is None:
        return True
    x0, y0, x1, y1 = obstacles.workspace
    return x0 + radius <= p[0] <= x1 - radius and y0 + radius <= p[1] <= y1 - radius


def turnaround_via(start: FloatArray, goal: FloatArray, radius: float) -> VehicleEncoding | None:
    """A via-point for a goal straight behind or ahead with a reversed heading.

    When both headings lie along the chord, all four control points of a single cubic lie on
    one line; unless both point from start to goal, that curve doubles back on itself (a cusp).
    A via-point beside the midpoint, heading along the chord, turns it into two U-turns.
    """
    chord = goal[:2] - start[:2]
    length = float(np.hypot(*chord))
    if length < 1e-9:
        return None
    phi = float(np.arctan2(chord[1], chord[0]))
    a0, ag = _wrap(start[2] - phi), _wrap(goal[2] - phi)
    if abs(np.sin(a0)) > 0.05 or abs(np.sin(ag)) > 0.05 or (np.cos(a0) > 0 and np.cos(ag) > 0):
        return None
    side = max(0.5 * length, 4.0 * radius, 0.5)
    left = np.array([-np.sin(phi), np.cos(phi)])
    mid = 0.5 * (start[:2] + goal[:2]) + side * left
    via = np.array([[mid[0], mid[1], phi]])
    half = np.array([[0.5 * side, 0.5 * side, 0.8]])
    return VehicleEncoding(start, goal, via, half, (1, 1))


def route_encoding(
    start: FloatArray, goal: FloatArray, radius: float, obstacles: ObstacleField
) -> VehicleEncoding:
    """The encoding of one vehicle: direct, or via the points of the paper / the visibility graph."""
    router = router_for(obstacles, radius)

    def clear(a: FloatArray, b: FloatArray) -> bool:
        return bool(router.segments_free(np.asarray(a)[None], np.asarray(b)[None])[0])

    if clear(start[:2], goal[:2]):
        turn = turnaround_via(start, goal, radius)
        if turn is not None:
            return turn
        return VehicleEncoding.direct(start, goal)
    via: list[FloatArray] | None = None
    d_line = segment_point_distance(start[None, :2], goal[None, :2], obstacles.centers)  # (C,)
    circle_hits = [int(k) for k in np.flatnonzero(d_line < obstacles.radii + radius)]
    poly_hits = [
        k
        for k, poly in enumerate(router.polys)
        if shapely.intersects(shapely.LineString([start[:2], goal[:2]]), poly)
    ]
    if len(circle_hits) == 1 and not poly_hits:
        k = circle_hits[0]
        r = (obstacles.radii[k] + radius) * (1 + MARGIN_FRACTION) + MARGIN_M
        cands = tangent_via_points(start[:2], goal[:2], obstacles.centers[k], r)
        cands = [
            p
            for p in cands
            if clear(start[:2], p)
            and clear(p, goal[:2])
            and _inside_workspace(p, obstacles, radius)
        ]
        if cands:
            lengths = [np.hypot(*(p - start[:2])) + np.hypot(*(goal[:2] - p)) for p in cands]
            via = [cands[int(np.argmin(lengths))]]
    if via is None:
        via = visibility_route(start[:2], goal[:2], obstacles, radius)
    if not via:  # no route found: let the swarm try a direct piece (it will report the hit)
        return VehicleEncoding.direct(start, goal)
    points = [start[:2], *via, goal[:2]]
    poses = []
    for k in range(1, len(points) - 1):
        d_in = points[k] - points[k - 1]
        d_out = points[k + 1] - points[k]
        u = d_in / max(np.hypot(*d_in), 1e-12) + d_out / max(np.hypot(*d_out), 1e-12)
        heading = (
            float(np.arctan2(u[1], u[0]))
            if np.hypot(*u) > 1e-9
            else float(np.arctan2(d_out[1], d_out[0]))
        )
        poses.append([points[k][0], points[k][1], heading])
    via_arr = np.asarray(poses, dtype=float)
    chords = [np.hypot(*(points[k + 1] - points[k])) for k in range(len(points) - 1)]
    half = np.array(
        [[max(0.15 * min(chords[k], chords[k + 1]), 0.05)] * 2 + [0.6] for k in range(len(poses))]
    )
    return VehicleEncoding(start, goal, via_arr, half, (1,) * (len(poses) + 1))


def _wrap(a: float) -> float:
    return float(np.mod(a + np.pi, 2.0 * np.pi) - np.pi)


def _leg(
    a: FloatArray, b: FloatArray, radius: float, obstacles: ObstacleField, direction: int
) -> VehicleEncoding:
    """A forward route from pose a to pose b; for a reverse leg, the route of the mirrored motion."""
    if direction > 0:
        return route_encoding(a, b, radius, obstacles)
    # Driving backwards from a to b traces the same curve as driving forwards with both headings
    # turned by pi; route that, then give the via-points their body headings back.
    flip = np.array([0.0, 0.0, np.pi])
    enc = route_encoding(a + flip, b + flip, radius, obstacles)
    via = enc.via.copy()
    if len(via):
        via[:, 2] = np.mod(via[:, 2] + 2 * np.pi, 2 * np.pi) - np.pi
    return VehicleEncoding(a, b, via, enc.via_half_width, (-1,) * enc.pieces)


def _chain(
    poses: list[FloatArray], directions: list[int], radius: float, obstacles: ObstacleField
) -> VehicleEncoding:
    """Legs between consecutive poses (cusps where the direction flips), joined into one encoding."""
    via: list[FloatArray] = []
    half: list[FloatArray] = []
    dirs: list[int] = []
    for k, d in enumerate(directions):
        leg = _leg(poses[k], poses[k + 1], radius, obstacles, d)
        via.extend(leg.via)
        half.extend(leg.via_half_width)
        dirs.extend(leg.directions)
        if k + 1 < len(directions):
            via.append(poses[k + 1])
            span = float(np.hypot(*(poses[k + 1][:2] - poses[k][:2])))
            half.append(np.array([0.5 * span, 0.5 * span, 1.2]))
    return VehicleEncoding(
        poses[0],
        poses[-1],
        np.asarray(via, dtype=float).reshape(-1, 3),
        np.asarray(half, dtype=float).reshape(-1, 3),
        tuple(dirs),
    )


def _arc(pose: FloatArray, travel: float, radius: float, turn: float) -> FloatArray:
    """Pose reached by driving an arc of ``radius`` through ``turn`` rad (left > 0) along ``travel``.

    ``travel`` is the direction of motion (the body heading, or it plus pi when reversing);
    ``turn = 0`` drives straight for ``radius`` metres. The body heading turns with the motion.
    """
    p = pose[:2]
    if turn == 0.0:
        q = p + radius * np.array([np.cos(travel), np.sin(travel)])
        return np.array([q[0], q[1], pose[2]])
    side = np.sign(turn)
    normal = np.array([-np.sin(travel), np.cos(travel)]) * side
    centre = p + radius * normal
    rel = p - centre
    c, s_ = np.cos(turn), np.sin(turn)
    q = centre + np.array([c * rel[0] - s_ * rel[1], s_ * rel[0] + c * rel[1]])
    return np.array([q[0], q[1], _wrap(pose[2] + turn)])


def car_encoding(
    start: FloatArray,
    goal: FloatArray,
    radius: float,
    lim: Limits,
    obstacles: ObstacleField,
    expansions: int = CAR_EXPANSIONS,
    *,
    radius_factor: float = CAR_RADIUS_FACTOR,
    clearance: float = CAR_CLEARANCE,
    resolution: float | None = None,
    from_goal: bool = False,
) -> VehicleEncoding | None:
    """A car's route from :func:`fleetplan.routing.car.routes.car_route` as an encoding, or None.

    Only for vehicles with ``curvature_max`` (a turning radius). The route is planned with a
    radius ``radius_factor`` (default 10 %) above the turning radius, so that the cubic pieces
    approximating its arcs (their first (d1, d2) are the arcs' (4/3) tan(phi/4) R) stay within
    curvature_max with the search's curvature margin, keeping ``clearance`` (m) from obstacles,
    on cells of ``resolution`` turning radii (default a third); its poses become via-points that
    the swarm may move a little: by a quarter of the shorter neighbouring piece (5 cm to 1 m),
    and its heading by 0.2 rad or, on pieces shorter than 1 m, in proportion (a shuffle's short
    pieces turn little, so a larger change of heading would only break their curvature limit).
    """
    if lim.curvature_max is None:
        return None
    r_turn = 1.0 / lim.curvature_max
    route = car_route(
        start,
        goal,
        radius_factor * r_turn,
        obstacles,
        radius,
        allow_reverse=bool(lim.allow_reverse),
        clearance=clearance,
        resolution=None if resolution is None else resolution * r_turn,
        max_expansions=expansions,
        from_goal=from_goal,
    )
    if route is None or len(route.poses) < 2:
        return None
    chords = np.linalg.norm(np.diff(route.poses[:, :2], axis=0), axis=1)  # (K-1,)
    near = np.minimum(chords[:-1], chords[1:])  # each via-point's shorter neighbouring piece
    half = np.column_stack([0.25 * near, 0.25 * near, 0.2 * np.minimum(near, 1.0)])
    half[:, :2] = np.clip(half[:, :2], 0.05, 1.0)
    return VehicleEncoding(
        route.poses[0],
        route.poses[-1],
        route.poses[1:-1].copy(),
        half.reshape(-1, 3),
        route.directions,
        d_initial=route.d.copy(),
    )


def candidate_encodings(
    v: Vehicle,
    lim: Limits,
    obstacles: ObstacleField,
    expansions: int = CAR_EXPANSIONS,
    tight_expansions: int | None = None,
) -> list[VehicleEncoding]:
    """Every route shape the solo search tries for vehicle ``v`` under its limits ``lim``.

    A vehicle with a turning radius also gets the route of a hybrid A* search with
    Reeds-Shepp paths (:func:`car_encoding`, with a budget of ``expansions`` cells; a tight
    route, below, ``tight_expansions``, default :data:`TIGHT_EXPANSIONS_FACTOR` times that),
    unless its straight line is that route already (:func:`straight_line`; a head-on vehicle
    then keeps its keep-right route as its only forward shape, which can pass the other one).

    Forward only, unless ``allow_reverse``: then also backing out of the start, backing into the
    goal, both, and reversing all the way (a forklift leaving and entering bays). A cusp starts
    where a reversing arc of the turning radius (1 / curvature_max, or twice the vehicle radius)
    through a quarter turn left or right, or a straight back-up of that length, ends; for backing
    in, the same from the goal forwards. The swarm moves the cusps from there.

    A car whose start or goal is in a tight spot (:func:`free_travel` below
    :data:`TIGHT_TRAVEL_M`), or whose car route was not found, gets a tight route instead: the
    car route planned tight (:data:`TIGHT_RADIUS_FACTOR`, :data:`TIGHT_CLEARANCE`) on a lattice
    fine enough (:data:`TIGHT_RESOLUTION`) for the short back-and-forth pieces that turn a car
    round where it stands, searched from the tighter end.
    """
    start = np.asarray(v.start, dtype=float)
    goal = np.asarray(v.goal, dtype=float)
    first = route_encoding(start, goal, v.radius, obstacles)
    if not lim.allow_reverse:
        car = _car_or_tight(v, lim, obstacles, expansions, tight_expansions)
        return [first] if car is None else [first, car]
    r_turn = 1.0 / lim.curvature_max if lim.curvature_max else max(2.0 * v.radius, 0.5)
    turns = (0.5 * np.pi, -0.5 * np.pi, 0.0)
    # Backing out: reverse from the start (travel = heading + pi).
    outs = [_arc(start, start[2] + np.pi, r_turn * 1.05, t) for t in turns]
    # Backing in: the reverse leg into the goal, traced back in time, runs forward from the goal.
    ins = [_arc(goal, goal[2], r_turn * 1.05, -t) for t in turns]
    ins = [np.array([q[0], q[1], q[2]]) for q in ins]
    cands = [first]
    car = _car_or_tight(v, lim, obstacles, expansions, tight_expansions)
    if car is not None:
        cands.append(car)
    cands.append(_chain([start, goal], [-1], v.radius, obstacles))
    cands += [_chain([start, c, goal], [-1, 1], v.radius, obstacles) for c in outs]
    cands += [_chain([start, c, goal], [1, -1], v.radius, obstacles) for c in ins]
    cands += [
        _chain([start, a, b, goal], [-1, 1, -1], v.radius, obstacles)
        for a in outs[:2]
        for b in ins[:2]
    ]
    return cands


def _car_or_tight(
    v: Vehicle, lim: Limits, obstacles: ObstacleField, expansions: int, tight_expansions: int | None
) -> VehicleEncoding | None:
    """Vehicle ``v``'s car route, or its tight route (see :func:`candidate_encodings`); None
    without a turning radius, or where the straight line is its car route already
    (:func:`straight_line`)."""
    if lim.curvature_max is None:
        return None
    start = np.asarray(v.start, dtype=float)
    goal = np.asarray(v.goal, dtype=float)
    if straight_line(start, goal, v.radius, lim.curvature_max, obstacles):
        return None
    room = _free_ends(v, lim, obstacles, TIGHT_TRAVEL_M)
    if min(room.values()) >= TIGHT_TRAVEL_M:
        car = car_encoding(start, goal, v.radius, lim, obstacles, expansions)
        if car is not None:
            return car
    # The search shuffles out of a pocket, rarely into one: it starts at the tighter end.
    return car_encoding(
        start,
        goal,
        v.radius,
        lim,
        obstacles,
        TIGHT_EXPANSIONS_FACTOR * expansions if tight_expansions is None else tight_expansions,
        radius_factor=TIGHT_RADIUS_FACTOR,
        clearance=TIGHT_CLEARANCE,
        resolution=TIGHT_RESOLUTION,
        from_goal=bool(lim.allow_reverse) and room["goal"] < room["start"],
    )


def straight_line(
    start: FloatArray,
    goal: FloatArray,
    radius: float,
    curvature_max: float,
    obstacles: ObstacleField,
) -> bool:
    """Whether the straight line from ``start`` to ``goal`` ``(3,)`` is a car's route already.

    Both headings lie along the chord, within ``min(0.05, curvature_max * chord / 8)`` rad
    (a cubic whose end headings are a and b off its chord, with (d1, d2) a third of it, bends
    by about (4 a + 2 b) / chord at its ends, so the straight piece keeps to curvature_max), and
    the chord keeps the car routes' clearance (:data:`CAR_CLEARANCE`) from every obstacle and
    wall. Then the car route would be that line again (or a slower detour for more
    clearance): not offering it leaves a vehicle that meets another head-on with its keep-right
    route, the only forward shape that can pass, exactly as without a turning radius.
    """
    chord = goal[:2] - start[:2]
    length = float(np.hypot(*chord))
    if length < 1e-9:
        return False
    phi = float(np.arctan2(chord[1], chord[0]))
    tol = min(0.05, curvature_max * length / 8.0)
    if max(abs(_wrap(start[2] - phi)), abs(_wrap(goal[2] - phi))) > tol:
        return False
    collider = Collider(obstacles, radius + CAR_CLEARANCE, 0.0)
    return bool(collider.free(np.stack([start[:2], goal[:2]])[None])[0])


#: Where the vehicle can drive less than this (m) along every arc, the car route (its wider
#: radius and clearance) is not tried: the four cars of CL-CBS obstacle 20 ex0-ex9 whose car
#: route failed had 0.4-1.6 m, and each failed search took almost 5 s.
TIGHT_TRAVEL_M = 2.0
#: A pose from which the vehicle can drive less than this (m) along any arc is boxed in: only
#: the tight route's shuffles get it out (before there were tight routes, no car of CL-CBS with
#: 0.65 m or less was ever planned; one with 0.88 m was), so the planner warns.
BOXED_TRAVEL_M = 0.75


def free_travel(
    pose: FloatArray,
    radius: float,
    curvature_max: float,
    obstacles: ObstacleField,
    allow_reverse: bool,
    reach: float = 2.0,
    steers: int = 21,
    *,
    arriving: bool = False,
) -> float:
    """How far (m, at most ``reach``) a disc of ``radius`` can drive from ``pose`` ``(3,)``.

    Along every arc of curvature in [-curvature_max, curvature_max] (``steers`` values,
    straight included) from ``pose`` along its heading, and with ``allow_reverse`` also
    against it, the longest clear start (chords 2.5 cm long, checked as the car routes are).
    A car's path leaves a start along its heading, so a small value means the pose is boxed in:
    leaving it would take many back-and-forth shuffles.

    ``arriving``: ``pose`` is a goal, which the path enters driving forwards along its heading:
    the room that matters is behind it (the arcs leading in, traced back from the goal, run
    against the heading); with ``allow_reverse`` it may also back in, so both ways count as
    at a start. What lies ahead of a goal reached forwards (a wall it parks in front of) is
    room the vehicle never needs.
    """
    if allow_reverse:
        signs: tuple[float, ...] = (1.0, -1.0)
    else:
        signs = (-1.0,) if arriving else (1.0,)
    # Arcs of the turning radius 1 / curvature_max with a fractional steer: curvature steer * k.
    steer = np.tile(np.linspace(-1.0, 1.0, steers), len(signs))  # (A,)
    lengths = np.repeat(signs, steers) * reach  # (A,), negative in reverse
    collider = Collider(obstacles, radius, 0.0)
    clear = clear_length(np.asarray(pose, dtype=float), steer, lengths, 1 / curvature_max, collider)
    return float(min(clear.max(), reach))


def _free_ends(v: Vehicle, lim: Limits, obstacles: ObstacleField, reach: float) -> dict[str, float]:
    """:func:`free_travel` (at most ``reach``) from vehicle ``v``'s start, and into its goal."""

    out: dict[str, float] = {}
    # A pose where a disc that much larger fits is free to move that far in any direction.
    roomy = Collider(obstacles, v.radius + reach, 0.0)
    for name, pose in (("start", v.start), ("goal", v.goal)):
        if roomy.free(np.asarray(pose[:2], dtype=float)[None, None])[0]:
            out[name] = reach
            continue
        out[name] = free_travel(
            np.asarray(pose, dtype=float),
            v.radius,
            lim.curvature_max,
            obstacles,
            bool(lim.allow_reverse),
            reach=reach,
            arriving=name == "goal",
        )
    return out


def boxed_in(
    vehicles: Sequence[Vehicle], limits: Sequence[Limits], obstacles: ObstacleField
) -> dict[str, dict[str, float]]:
    """Vehicles with a turning radius whose start or goal is boxed in (:func:`free_travel`
    below :data:`BOXED_TRAVEL_M`): vehicle id -> {"start" or "goal": metres}. ``limits``: one
    per vehicle (the defaults with its override)."""
    out: dict[str, dict[str, float]] = {}
    for v, lim in zip(vehicles, limits):
        if lim.curvature_max is None:
            continue
        found = {
            k: m
            for k, m in _free_ends(v, lim, obstacles, BOXED_TRAVEL_M).items()
            if m < BOXED_TRAVEL_M
        }
        if found:
            out[v.id] = found
    return out
