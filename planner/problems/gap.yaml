# yaml-language-server: $schema=../spec.schema.json
# Level ground with a 20 cm gap where no foot may land.
terrain:
  generator: gap
  x_range: [-1.0, 2.5]
  start: 0.3                       # m, gap's left edge
  width: 0.20                      # m
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 2.0, z: 0.95, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.5
