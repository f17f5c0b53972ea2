# yaml-language-server: $schema=../spec.schema.json
# In the spirit of the paper's Fig. 5(a): uneven ground, apex 1 m/s, first foot at (-0.5, 0),
# steps of at most 0.35 m. The terrain is illustrative (the paper does not tabulate it).
terrain:
  points: [[-1.0, 0.0], [-0.4, 0.0], [-0.25, -0.05], [-0.1, -0.08], [0.1, 0.0], [0.3, 0.12],
           [0.5, 0.15], [0.7, 0.10], [0.9, 0.05], [1.1, 0.10], [1.3, 0.20], [1.6, 0.20]]
robot:
  com_offset: [0.80, 1.10]
  step_length: [0.10, 0.35]
  friction: null                  # the paper's rule: no friction cone
  foot_margin: 0                  # and no margin from edges
com_path:
  start: {x: -0.9, z: 0.95, heading: 0}
  max_d2z: null                   # the paper's minimum-length path, unbounded bend
  waypoints:
    - {x: 0.4, heading: 5}
    - {x: 1.5, z: 1.15, heading: 0}
gait:
  apex_velocity: 1.0
  first_foot: -0.5
  goal_x: 1.1
  double_support: 0              # the paper's instant switch at the transition
solver:
  planner: greedy                 # the paper's Algorithm 1 (the default is the whole-sequence nlp)
