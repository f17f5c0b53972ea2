# yaml-language-server: $schema=../spec.schema.json
# Seeded random ground: +-3 cm every 10 cm.
terrain:
  generator: rough
  x_range: [-1.0, 2.5]
  spacing: 0.10                    # m
  amplitude: 0.03                  # m
  seed: 7
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.97, heading: 0}
  waypoints:
    - {x: 0.6, heading: 0}
    - {x: 2.1, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.6
