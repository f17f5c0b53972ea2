# The benchmark suite: sagittal counterparts of the terrains legged planners are compared on,
# at three apex velocities, for every planner.
#
#   planner sweep problems/suite.yaml --out out/suite
#
# Each case names its terrain (the spec's name, the summary groups by it); rough ground comes at
# ten amplitudes with five seeds each, random stairs (+-0.2 m) with five seeds.
name: suite
cases:
  - {base: suite/flat.yaml, name: flat}
  - {base: suite/block.yaml, name: block}
  - {base: suite/deep_block.yaml, name: deep_block}
  - {base: suite/stairs.yaml, name: stairs}
  - {base: suite/gap.yaml, name: gap}
  - {base: suite/slope.yaml, name: slope}
  - {base: suite/random_stairs.yaml, name: random_stairs, terrain.seed: 1}
  - {base: suite/random_stairs.yaml, name: random_stairs, terrain.seed: 2}
  - {base: suite/random_stairs.yaml, name: random_stairs, terrain.seed: 3}
  - {base: suite/random_stairs.yaml, name: random_stairs, terrain.seed: 4}
  - {base: suite/random_stairs.yaml, name: random_stairs, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.01, terrain.amplitude: 0.01, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.01, terrain.amplitude: 0.01, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.01, terrain.amplitude: 0.01, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.01, terrain.amplitude: 0.01, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.01, terrain.amplitude: 0.01, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.02, terrain.amplitude: 0.02, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.02, terrain.amplitude: 0.02, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.02, terrain.amplitude: 0.02, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.02, terrain.amplitude: 0.02, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.02, terrain.amplitude: 0.02, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.04, terrain.amplitude: 0.04, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.04, terrain.amplitude: 0.04, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.04, terrain.amplitude: 0.04, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.04, terrain.amplitude: 0.04, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.04, terrain.amplitude: 0.04, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.05, terrain.amplitude: 0.05, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.05, terrain.amplitude: 0.05, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.05, terrain.amplitude: 0.05, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.05, terrain.amplitude: 0.05, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.05, terrain.amplitude: 0.05, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.06, terrain.amplitude: 0.06, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.06, terrain.amplitude: 0.06, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.06, terrain.amplitude: 0.06, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.06, terrain.amplitude: 0.06, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.06, terrain.amplitude: 0.06, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.07, terrain.amplitude: 0.07, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.07, terrain.amplitude: 0.07, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.07, terrain.amplitude: 0.07, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.07, terrain.amplitude: 0.07, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.07, terrain.amplitude: 0.07, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.08, terrain.amplitude: 0.08, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.08, terrain.amplitude: 0.08, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.08, terrain.amplitude: 0.08, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.08, terrain.amplitude: 0.08, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.08, terrain.amplitude: 0.08, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.09, terrain.amplitude: 0.09, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.09, terrain.amplitude: 0.09, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.09, terrain.amplitude: 0.09, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.09, terrain.amplitude: 0.09, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.09, terrain.amplitude: 0.09, terrain.seed: 5}
  - {base: suite/rough.yaml, name: rough_0.10, terrain.amplitude: 0.10, terrain.seed: 1}
  - {base: suite/rough.yaml, name: rough_0.10, terrain.amplitude: 0.10, terrain.seed: 2}
  - {base: suite/rough.yaml, name: rough_0.10, terrain.amplitude: 0.10, terrain.seed: 3}
  - {base: suite/rough.yaml, name: rough_0.10, terrain.amplitude: 0.10, terrain.seed: 4}
  - {base: suite/rough.yaml, name: rough_0.10, terrain.amplitude: 0.10, terrain.seed: 5}
vary:
  gait.apex_velocity: [0.8, 1.0, 1.2]
  solver.planner: [greedy, dp, nlp]
summary: {metric: total_cost, group_by: [name, solver.planner]}
