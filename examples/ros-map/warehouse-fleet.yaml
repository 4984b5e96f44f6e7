# Six forklifts in a 20 m x 15 m warehouse given as a ROS occupancy-grid map (warehouse.yaml,
# drawn by make_warehouse.py): racks and walls become polygon obstacles, the map's extent the
# workspace, and the unmapped office (unknown cells) an obstacle too. Forklifts are discs of
# radius 0.4 m for now. Coordinates in m, headings in rad from the x-axis.
name: warehouse-fleet
description: six forklifts cross a warehouse mapped as a ROS occupancy grid
map: warehouse.yaml
limits: {v_max: 1.5, a_t_max: 1.0, a_r_max: 1.0}
min_separation: 0.9
vehicles:
  - {id: fork1, start: [1.0, 5.0, 0.0], goal: [14.75, 4.5, 1.5707963267948966], radius: 0.4}
  - {id: fork2, start: [4.5, 9.0, 0.0], goal: [11.5, 12.5, 0.0], radius: 0.4}
  - {id: fork3, start: [4.5, 1.3, 0.0], goal: [8.5, 13.0, 1.5707963267948966], radius: 0.4}
  - {id: fork4, start: [18.5, 2.0, 1.5707963267948966], goal: [11.0, 1.2, 3.141592653589793], radius: 0.4}
  - {id: fork5, start: [15.0, 9.5, 3.141592653589793], goal: [4.5, 5.0, 3.141592653589793], radius: 0.4}
  - {id: fork6, start: [8.5, 2.0, 1.5707963267948966], goal: [4.5, 13.2, 3.141592653589793], radius: 0.4}
planner: {seed: 0, particles: 20, iterations: 30}
