# Section IV of A. K. Pamosoaji and K.-S. Hong, "Collision-Free Path and Trajectory Planning
# Algorithm for Multiple-Vehicle Systems", IEEE RAM 2011: three point vehicles swap places in a
# 2.5 m x 2.5 m area. Coordinates in m, headings in rad from the x-axis, as printed in the paper
# (pi/2 = 1.5707963267948966, pi = 3.141592653589793).
name: paper-three-vehicles
description: >-
  Pamosoaji & Hong (2011), Section IV: three vehicles, v_max 2 m/s, tangential and radial
  accelerations each at most 2 m/s^2, centre-to-centre separation 0.38 m.

# Shared by all three vehicles. The paper bounds a_t and a_r separately (a box), not jointly.
limits:
  v_max: 2.0              # m/s
  a_t_max: 2.0            # m/s^2, tangential
  a_r_max: 2.0            # m/s^2, radial (centripetal)
  friction_ellipse: false

# The paper's safety distance between any two vehicle centres.
min_separation: 0.38      # m

vehicles:
  - id: v1
    start: [0.5, 0.0, 0.0]
    goal: [2.0, 2.0, 0.0]
    radius: 0.0           # point vehicles; the separation above carries the size
  - id: v2
    start: [1.2, 1.5, 1.5707963267948966]
    goal: [2.0, 0.5, 3.141592653589793]
    radius: 0.0
  - id: v3
    start: [1.5, 2.0, 1.5707963267948966]
    goal: [0.7, 1.5, 3.141592653589793]
    radius: 0.0

obstacles: []

# The paper's particle swarm: 30 particles, 50 iterations; seeded for reproducible runs.
planner:
  seed: 0
  particles: 30
  iterations: 50
