# yaml-language-server: $schema=../spec.schema.json
# One 15 cm step down over a 10 cm sloped riser.
terrain:
  generator: step
  x_range: [-1.0, 2.5]
  at: 0.3                          # m, riser start
  rise: -0.15                      # m
  riser_width: 0.10                # m
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.5, heading: -5}
    - {x: 2.1, z: 0.85, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.6
