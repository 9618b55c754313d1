# Contrast (b), isolating the grammar: the adaptation by mutation only, a departure from the
# paper. No crossover, and every offspring is a tournament winner mutated with the
# grammar under test (mutation probability 1), so every new individual carries a
# subtree the grammar derived; generation 0 is the paper's (the 10 healthy
# best-of-runs + 190 from the grammar). G against G* at damage 1 and 4, 20 paired
# runs per arm (run k of both arms shares its random streams).
#
#   snakegp adapt --from runs/paper/healthy --config experiments/contrast-mutation-only.yaml \
#                 --out runs/contrast-mutation-only
#
# (the healthy experiment and G* of the decisive run, config_version 4: `snakegp
# evolve --config experiments/paper.yaml --set config_version=4 --out runs/paper/healthy`
# then `snakegp learn-grammar --from runs/paper/healthy`; or the whole decisive run,
# `snakegp reproduce --config experiments/paper.yaml --set config_version=4 --out runs/paper`).
# Cost: not measured. The decisive run's
# damage 1 and 4 cost 4.2-4.3 core-seconds per generation of 200, so 80 runs of 31
# generations are about 1.5 h of both cores if this contrast costs the same; it may
# not: with every offspring mutated fewer are duplicates.
config_version: 4     # the reading of the decisive run it starts from
name: contrast-mutation-only
seed: 2007
runs: 10
workers: 0
batch_size: 8
physics: {}
gp:
  max_depth: 8
  max_size: 60
  init_min_depth: 2
  init_max_depth: 6
evolution:
  population: 200
  tournament_size: 2
  elitism: 4
  reproduction_ratio: 0.1
  mutation_probability: 0.01
  target_fitness: 100
  max_generations: 30
  stagnation_generations: 16
adaptation:
  damage_levels: [1, 4]
  runs: 20
  mutation_probability: 1.0   # DEPARTURE: every offspring mutated (paper: 0.1)
  max_generations: 30
  stop_early: false
  initialization: grammar     # the paper's reading (docs/gp.md, "Initial population")
  place_champions: true
  crossover: false            # DEPARTURE: no crossover; offspring are tournament copies
