# yaml-language-server: $schema=../../spec.schema.json
# Benchmark suite: level ground, the reference every planner should agree on.
terrain: {generator: flat, x_range: [-1.0, 3.0]}
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.7, heading: 0}
    - {x: 2.6, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 2.0
