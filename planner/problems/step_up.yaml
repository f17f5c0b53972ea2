# yaml-language-server: $schema=../spec.schema.json
# One 15 cm step up (the contract's example).
terrain:
  points: [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]   # (x, z) m
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.6, heading: 0}         # z free: chosen inside the corridor
    - {x: 1.8, z: 1.10, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.4
