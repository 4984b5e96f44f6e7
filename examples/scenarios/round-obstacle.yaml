# One vehicle whose straight line to the goal is blocked by a round obstacle (paper Fig. 2).
name: one-round-obstacle
limits: {v_max: 2.0, a_t_max: 2.0, a_r_max: 2.0}
workspace: [-1, -3, 7, 3]
vehicles:
  - {id: v1, start: [0.0, 0.0, 0.0], goal: [6.0, 0.0, 0.0], radius: 0.2}
obstacles:
  - circle: {center: [3.0, 0.0], radius: 0.8}
