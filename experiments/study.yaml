# A preset that tells mutation operators apart in about two minutes on 2 cores: the
# paper's body, physics and trials; ten runs of a small population that every run
# evolves for the same number of generations (the target is out of reach); and the
# mutation alone varies programs (no crossover, every offspring mutated), so what
# differs between two configs is the operator under study. Runs of two configs with
# the same seed start from the same generation 0, so their best-of-runs pair by run.
# To study a crossover, set evolution.crossover back and mutation_probability low.
# docs/extending.md, "Telling operators apart", gives the measured difference
# between today's mutation and a constant-only one (benchmarks/operator_study.py).
name: study
seed: 11
runs: 10
batch_size: 4
evolution:
  population: 30
  elitism: 2
  crossover: none
  mutation_probability: 1.0
  target_fitness: 1000.0        # out of reach: every run has the same budget
  max_generations: 8
  stagnation_generations: 8
adaptation:
  damage_levels: [4]
  runs: 10
  max_generations: 6
