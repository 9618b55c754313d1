# A real but small experiment: the paper's body and physics, fewer and smaller runs.
# Finishes in a few minutes on 2 cores (README gives the measured time).
name: quick
seed: 1
runs: 3
workers: 0
batch_size: 4
evolution:
  population: 30
  elitism: 2
  max_generations: 6
  stagnation_generations: 4
adaptation:
  damage_levels: [4]
  runs: 3
  max_generations: 5
