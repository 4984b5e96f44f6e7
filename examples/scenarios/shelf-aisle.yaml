# Two forklifts change aisles between rectangular shelves (polygons) in a small warehouse.
name: shelf-aisle
description: two forklifts swap aisles between three shelf rows
workspace: [0.0, 0.0, 12.0, 8.0]
limits: {v_max: 1.5, a_t_max: 1.0, a_r_max: 1.0}
min_separation: 0.9
vehicles:
  - {id: fork1, start: [1.0, 2.0, 0.0], goal: [11.0, 6.0, 0.0], radius: 0.4}
  - {id: fork2, start: [1.0, 6.0, 0.0], goal: [11.0, 2.0, 0.0], radius: 0.4}
obstacles:
  - polygon: [[3.0, 3.4], [9.0, 3.4], [9.0, 4.6], [3.0, 4.6]]   # middle shelf row
  - polygon: [[3.0, 0.0], [9.0, 0.0], [9.0, 0.8], [3.0, 0.8]]   # bottom shelf row
  - polygon: [[3.0, 7.2], [9.0, 7.2], [9.0, 8.0], [3.0, 8.0]]   # top shelf row
