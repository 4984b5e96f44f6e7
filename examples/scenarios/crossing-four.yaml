# Four vehicles whose straight start-to-goal lines all cross at the centre (3, 3) of a 6 m x 6 m
# yard: two along the axes, two along the diagonals. Driving straight at full speed, all four
# would meet there; the planner must bend the paths or stagger the arrivals.
name: crossing-four
description: Four vehicles of radius 0.2 m crossing at the centre of a 6 m x 6 m workspace.

workspace: [0.0, 0.0, 6.0, 6.0]   # [xmin, ymin, xmax, ymax], m

limits:
  v_max: 1.5              # m/s
  a_t_max: 1.0            # m/s^2
  a_r_max: 1.0            # m/s^2

# Larger than the sum of radii (0.4 m): 0.1 m of margin between the discs' edges.
min_separation: 0.5       # m

vehicles:
  - id: east              # west to east along y = 3
    start: [0.8, 3.0, 0.0]
    goal: [5.2, 3.0, 0.0]
    radius: 0.2
  - id: north             # south to north along x = 3
    start: [3.0, 0.8, 1.5707963267948966]
    goal: [3.0, 5.2, 1.5707963267948966]
    radius: 0.2
  - id: northeast         # diagonal, heading pi/4
    start: [0.8, 0.8, 0.7853981633974483]
    goal: [5.2, 5.2, 0.7853981633974483]
    radius: 0.2
  - id: northwest         # other diagonal, heading 3 pi/4
    start: [5.2, 0.8, 2.356194490192345]
    goal: [0.8, 5.2, 2.356194490192345]
    radius: 0.2

planner:
  seed: 1
  particles: 40
  iterations: 80
