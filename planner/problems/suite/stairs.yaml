# yaml-language-server: $schema=../../spec.schema.json
# Benchmark suite: four 12 cm stairs with 30 cm treads.
terrain: {generator: stairs, x_range: [-1.0, 3.0], start: 0.3, rise: 0.12, run: 0.30, count: 4, riser_width: 0.03}
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.2, heading: 0}
    - {x: 1.4, heading: 0}
    - {x: 2.6, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 2.0
