# yaml-language-server: $schema=../spec.schema.json
# A valid spec with no CoM path, to check that planning reports infeasible. The waypoint at
# x = 0.3 is pinned 1 cm above the corridor's floor and heads down, while the 20 cm block just
# ahead needs the CoM 0.2 m higher within 0.25 m: every G1 path through it leaves the corridor.
terrain:
  generator: block
  x_range: [-1.0, 2.5]
  start: 0.45                      # m
  width: 0.60                      # m
  height: 0.20                     # m
  riser_width: 0.10                # m
robot:
  com_offset: [0.85, 1.10]
  step_length: [0.10, 0.40]
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints:
    - {x: 0.3, z: 0.86, heading: -10}
    - {x: 0.75, heading: 0}
    - {x: 2.0, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.6
  goal_x: 1.5
