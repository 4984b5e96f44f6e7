# fleetplan scenario. Edit, then run: fleetplan plan scenario.yaml
#
# Units are SI: metres, seconds, radians. Headings are measured from the +x axis,
# counter-clockwise (0 = east, 1.5707963267948966 = north). Unknown keys are errors, numbers
# must be finite, and "2" (a string) is not a number.

# A short name, used in result files and plots. Required.
name: my-scenario

# Free text. Optional.
description: Two vehicles swapping sides of a 10 m x 10 m yard.

# A ROS occupancy-grid map (map_server / Nav2 map YAML with its PGM or PNG), relative to this
# file. Optional; its occupied (and unknown) cells become obstacles, its extent the workspace
# unless one is given. Long form: {file: site.yaml, unknown_is_obstacle: true, tolerance: 0.05}.
# map: site.yaml

# [xmin, ymin, xmax, ymax] in m. Optional; when given, every vehicle's start and goal body must
# lie inside it (and the planner keeps the vehicles inside).
workspace: [0.0, 0.0, 10.0, 10.0]

# Kinematic limits of every vehicle; a vehicle may override any of them (see below).
limits:
  v_max: 2.0              # top speed, m/s (> 0, required)
  a_t_max: 1.0            # tangential acceleration/braking, m/s^2 (> 0, required)
  a_r_max: 1.0            # radial (centripetal, v^2 * curvature) acceleration, m/s^2 (> 0, required)
  friction_ellipse: false # true: bound a_t and a_r jointly, (a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1
  yaw_rate_max: null      # turn rate, rad/s (> 0), or null for no bound
  curvature_max: null     # path curvature, 1/m (> 0), or null for no bound
  allow_reverse: false    # may the planner drive backwards?

# A rectangular body for every vehicle that gives neither radius nor footprint, m. Optional:
# front (>= 0) ahead of the pose and rear (>= 0) behind it along the heading, width (> 0)
# across; the pose is the body's reference point (a car's rear axle).
# footprint: {front: 2.0, rear: 1.0, width: 2.0}

# Least distance between the poses (disc centres) of every pair of vehicles at all times, m
# (>= 0). null (or absent): only the bodies must not overlap (discs: the sum of the radii).
min_separation: 0.8

# Least distance between any two bodies (discs or rectangles) at all times, m (>= 0, default 0).
# min_clearance: 0.1

# 1 to 1000 vehicles. Starts must be at least the separation apart, and so must goals.
vehicles:
  - id: left              # unique, non-empty
    start: [1.0, 5.0, 0.0]            # [x m, y m, heading rad]
    goal: [9.0, 5.0, 0.0]
    radius: 0.3                       # disc radius, m (>= 0, default 0); or instead
    # footprint: {front: 0.5, rear: 0.5, width: 0.6}   # a rectangle, m (see above)
  - id: right
    start: [9.0, 4.0, 3.141592653589793]
    goal: [1.0, 4.0, 3.141592653589793]
    radius: 0.3
    limits:                           # optional: only the keys given replace the defaults
      v_max: 1.5

# Static obstacles. Start and goal bodies must not overlap them. Default: none.
obstacles:
  - circle: {center: [5.0, 7.5], radius: 0.5}                  # centre [x, y] m, radius m (> 0)
  - polygon: [[4.0, 1.0], [6.0, 1.0], [6.0, 2.0], [4.0, 2.0]]  # >= 3 vertices [x, y], simple

# Planner settings; every key is optional (defaults shown).
planner:
  seed: 0                 # random seed (int >= 0): the same seed gives the same plan
  particles: 30           # particle-swarm size (int >= 2)
  iterations: 50          # swarm iterations (int >= 1)
  method: auto            # auto | joint (one swarm for all) | prioritized (one vehicle at a time)
  cost: makespan          # makespan (latest finish time + penalties) | paper (eq. 1)
  c0: 1.0                 # inertia weight (>= 0)
  c1: 2.0                 # pull towards the particle's own best (>= 0)
  c2: 2.0                 # pull towards the swarm's best (>= 0)
  velocity_clamp: 0.2     # largest step per iteration, fraction of each variable's range, (0, 1]
  timing: auto            # search departure delays and speed scales: auto | "off" | "on" (quote them)
  nodes_per_piece: 48     # velocity-profile samples per Bezier piece (int >= 8)
  dt_check: 0.02          # time step of the separation/clearance checks, s (> 0)
  time_limit: null        # wall-clock budget, s (> 0), or null for none
  k_t: 1.0                # eq. (1) weight of travel time (>= 0)
  k_nd_restricted: 1000.0 # eq. (1) weight of entering the restricted (collision) zone (>= 0)
  k_nd_safe: 10.0         # eq. (1) weight of entering the safety zone (>= 0)
