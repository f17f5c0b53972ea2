# yaml-language-server: $schema=../spec.schema.json
# Three 8 cm stairs with 30 cm treads.
terrain:
  generator: stairs
  x_range: [-1.0, 2.5]
  start: 0.2                       # m, first riser
  rise: 0.08                       # m per stair
  run: 0.30                        # m per stair
  count: 3
  riser_width: 0.05                # m
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.55, heading: 10}
    - {x: 2.2, z: 1.20, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.6
