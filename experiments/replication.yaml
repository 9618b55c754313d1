# The paper (Tanev, EuroGP 2005) end to end on one 2-core machine: `snakegp reproduce`.
#
# The healthy experiment is the paper's protocol unchanged (experiments/paper.yaml:
# 10 runs of 200, binary tournament, elitism 4, stop at fitness > 100 or 30
# generations): its runs are exactly those of `snakegp evolve --config
# experiments/paper.yaml`. The adaptation sweep keeps the paper's four damage
# levels, both grammars, the shared random streams and mutation probability 0.1, and is
# smaller where the paper's would take days here:
#   adaptation.runs: 4 per damage level and grammar (paper: 20),
#   adaptation.population: 100 (paper: 200, as in the healthy runs),
#   adaptation.max_generations: 10 (paper: 30),
# so its statistics are those of 4 runs against 4: read their intervals.
# Generation 0 of the adaptation is ramped half-and-half with the grammar under test,
# as in the run docs/replication.md reports (adaptation.initialization: ramped); the
# paper's reading, drawn from the grammar, is experiments/paper.yaml's (docs/gp.md).
name: replication
seed: 2007
runs: 10
workers: 0
batch_size: 8
physics: {}           # the defaults (docs/physics.md)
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
  damage_levels: [1, 2, 4, 8]
  runs: 4
  population: 100
  mutation_probability: 0.1
  max_generations: 10
  stop_early: false
  initialization: ramped
