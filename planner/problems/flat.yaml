# yaml-language-server: $schema=../spec.schema.json
# Level ground: the straight-path baseline (every candidate has zero strain energy).
terrain:
  generator: flat
  x_range: [-1.0, 2.5]            # m
  height: 0.0                     # m
robot:
  com_offset: [0.85, 1.10]        # m above the terrain
  step_length: [0.10, 0.40]       # m
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 2.2, z: 0.95, heading: 0}
gait:
  apex_velocity: 1.0              # m/s
  first_foot: -0.6                # m
  goal_x: 1.5                     # m
