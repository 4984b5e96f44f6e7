# Three vehicles, five obstacles (circles and polygons) in a 10 m x 8 m yard.
name: mixed
limits: {v_max: 2.0, a_t_max: 2.0, a_r_max: 2.0}
workspace: [0, 0, 10, 8]
min_separation: 0.6
vehicles:
  - {id: a, start: [0.5, 1.0, 0.0], goal: [9.5, 7.0, 0.0], radius: 0.25}
  - {id: b, start: [0.5, 7.0, 0.0], goal: [9.5, 1.0, 0.0], radius: 0.25}
  - {id: c, start: [5.0, 0.5, 1.5707963], goal: [5.0, 7.5, 1.5707963], radius: 0.25}
obstacles:
  - circle: {center: [3.0, 4.0], radius: 0.7}
  - circle: {center: [7.0, 4.0], radius: 0.7}
  - polygon: [[4.3, 2.0], [5.7, 2.0], [5.7, 2.6], [4.3, 2.6]]
  - polygon: [[4.3, 5.4], [5.7, 5.4], [5.7, 6.0], [4.3, 6.0]]
  - circle: {center: [2.0, 6.0], radius: 0.4}
