# A preset that tells operators apart in about two minutes on 2 cores: the paper's
# body, physics and trials, ten runs of a small population that every run evolves
# for the same number of generations (the target is out of reach), with mutation
# frequent enough to matter. Runs of two configs with the same seed start from the
# same generation 0, so their best-of-runs pair by run.
# docs/extending.md, "Telling operators apart", gives the measured difference
# between today's mutation and a constant-only one (benchmarks/operator_study.py).
name: study
seed: 11
runs: 10
batch_size: 4
evolution:
  population: 30
  elitism: 2
  mutation_probability: 0.3
  target_fitness: 1000.0        # out of reach: every run has the same budget
  max_generations: 10
  stagnation_generations: 10
adaptation:
  damage_levels: [4]
  runs: 10
  max_generations: 6
