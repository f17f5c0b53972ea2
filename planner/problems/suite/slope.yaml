# yaml-language-server: $schema=../../spec.schema.json
# Benchmark suite: a 20 degree ramp up, 1 m long (36 cm of climb).
terrain: {generator: slope, x_range: [-1.0, 3.0], start: 0.3, end: 1.3, angle_deg: 20}
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.3, heading: 0}
    - {x: 1.3, heading: 0}
    - {x: 2.6, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 2.0
