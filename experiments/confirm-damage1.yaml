# The confirmatory test of the damage-1 lead (docs/replication.md, "Confirmation"), under
# the reading where it was seen (config_version 4): 40 new pairs of G and G* at damage 1,
# runs 20..59 (adaptation.first_run: 20), whose random streams share nothing with the decisive
# run's runs 0..19; otherwise the paper's adaptation (population 200, 30 generations).
#
#   snakegp adapt --from runs/paper/healthy --config experiments/confirm-damage1.yaml \
#                 --out runs/confirm-damage1
#   snakegp report --from runs/confirm-damage1
#   python benchmarks/lead_confirmation.py runs/confirm-damage1/summary.json \
#       --earlier docs/replication/paper/adapt/summary.json
#
# (runs/paper/healthy: the healthy experiment and G* of the decisive run,
# `snakegp reproduce --config experiments/paper.yaml --set config_version=4 --out runs/paper`).
# The test, declared before the runs: the two-sided Wilcoxon signed-rank test of the 40
# AUC pair differences at alpha 0.05 (benchmarks/lead_confirmation.py says the rest).
# Cost, from the decisive run (0.026 core-s per requested evaluation): 80 runs x 31
# generations x 200 = 496,000 evaluations, about 13,000 core-s (1.8 h of both cores).
config_version: 4
name: confirm-damage1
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
  damage_levels: [1]
  runs: 40
  first_run: 20
  mutation_probability: 0.1
  max_generations: 30
  stop_early: false
