# Three yard tractors in a 30 m x 20 m container yard. Their tyres share one grip budget, so the
# tangential and radial accelerations are bounded jointly by the friction ellipse
# (a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1 (paper eq. 24); steering limits the turn rate and the
# curvature. One tractor is loaded (slower, gentler), one may reverse into its bay.
name: ellipse-yard
description: Three yard tractors with friction-ellipse, yaw-rate and curvature limits.

workspace: [0.0, 0.0, 30.0, 20.0]

limits:
  v_max: 4.0              # m/s
  a_t_max: 1.5            # m/s^2
  a_r_max: 2.0            # m/s^2
  friction_ellipse: true
  yaw_rate_max: 1.5       # rad/s
  curvature_max: 2.0      # 1/m, i.e. turning radius >= 0.5 m
  allow_reverse: false

# Not given: each pair must keep the sum of their radii, 0.5 m, centre to centre.
# min_separation: null

vehicles:
  - id: tractor-1         # empty: the defaults above
    start: [2.0, 2.0, 0.0]
    goal: [27.0, 17.0, 1.5707963267948966]
    radius: 0.25
  - id: tractor-2         # loaded: slower and gentler
    start: [2.0, 10.0, 0.0]
    goal: [27.0, 3.0, -1.5707963267948966]
    radius: 0.25
    limits:
      v_max: 2.5
      a_t_max: 0.8
      a_r_max: 1.2
  - id: tractor-3         # may reverse into its bay; tighter steering
    start: [27.0, 10.0, 3.141592653589793]
    goal: [3.0, 17.0, 0.0]
    radius: 0.25
    limits:
      allow_reverse: true
      curvature_max: 1.0

obstacles:
  # Container stacks (each 12 m x 2.5 m), written counter-clockwise and clockwise: both work.
  - polygon: [[8.0, 5.0], [20.0, 5.0], [20.0, 7.5], [8.0, 7.5]]
  - polygon: [[8.0, 12.5], [8.0, 15.0], [20.0, 15.0], [20.0, 12.5]]
  # A light mast between the stacks.
  - circle: {center: [14.0, 10.0], radius: 0.6}

planner:
  seed: 7
  particles: 40
  iterations: 60
  timing: "on"            # quoted: a bare on is YAML 1.1's true
