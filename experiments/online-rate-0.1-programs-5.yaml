# G*+ at a learning rate that moves it (beyond the paper; docs/replication.md, "G*+ at
# rates that move it"): online_rate 0.1, online_programs 5, at damage 4 and 8, 20 runs,
# the G*+ arm alone. Run k at level d has the seed of the decisive run's G and G* run k
# there, so these runs pair with the decisive run's (config_version 4); the rest of the
# adaptation is the --from experiment's own (population 200, 30 generations, mutation 0.1).
#
#   snakegp adapt --from runs/paper/healthy --config experiments/online-rate-0.1-programs-5.yaml \
#                 --out runs/online-rate-0.1-programs-5
#   python benchmarks/online_rates.py runs/online-rate-*/summary.json \
#       --decisive docs/replication/paper/adapt/summary.json
#
# (runs/paper/healthy: the decisive run's healthy experiment and G*, config_version 4; see
# experiments/confirm-damage1.yaml). Cost, from the decisive run (0.026 core-s per
# requested evaluation): 40 runs x 31 generations x 200, about 6,400 core-s (0.9 h of both
# cores).
config_version: 4
adaptation:
  damage_levels: [4, 8]
  runs: 20
  arms: [G*+]
  online_rate: 0.1
  online_programs: 5
