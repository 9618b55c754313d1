# Under a minute on 2 cores, for tests: tiny populations and a 3-second trial
# (60 control steps) with 10 ms physics steps. Not for results.
name: smoke
purpose: test        # every report of it says: not results
seed: 3
runs: 2
workers: 0
batch_size: 2
physics:
  control_steps: 60
  substeps: 5
evolution:
  population: 10
  elitism: 1
  max_generations: 3
  stagnation_generations: 3
adaptation:
  damage_levels: [2]
  runs: 2
  max_generations: 2
