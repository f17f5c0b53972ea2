# yaml-language-server: $schema=../spec.schema.json
# A 10 degree ramp between two flats.
terrain:
  generator: slope
  x_range: [-1.0, 2.5]
  start: 0.0                       # m
  end: 1.0                         # m
  angle_deg: 10                    # deg
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.5, heading: 10}
    - {x: 2.2, z: 1.10, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.6
