# 1,000 plans of the suite's rough ground: 10 amplitudes x 20 seeds x 5 apex velocities, the
# greedy planner (the scale test of planner sweep: kill it, run it again, it resumes).
#
#   planner sweep problems/suite_1000.yaml --out out/suite_1000
name: suite_1000
base: suite/rough.yaml
vary:
  terrain.amplitude: [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10]
  terrain.seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
  gait.apex_velocity: [0.8, 0.9, 1.0, 1.1, 1.2]
  solver.planner: [greedy]
