# The paper's healthy-Snakebot experiment (Tanev, §2.2-2.3, Table 1).
# Readings of ambiguous sentences: docs/fidelity.md. Physics: docs/physics.md.
name: paper
seed: 2007
runs: 10
workers: 0            # one worker process per core
batch_size: 8
physics: {}           # the defaults of snakebot.config.PhysicsConfig (the paper's body)
gp:
  max_depth: 8
  max_size: 60
  init_min_depth: 2
  init_max_depth: 6
evolution:
  population: 200
  tournament_size: 2          # binary tournament
  elitism: 4                  # best 4 copied unchanged
  reproduction_ratio: 0.1     # Table 1 "ratio 0.1", read as the reproduction ratio
  mutation_probability: 0.01  # random subtree mutation per offspring
  target_fitness: 100         # stop when best fitness > 100 ...
  max_generations: 30         # ... or generations > 30 ...
  stagnation_generations: 16  # ... or 16 generations without improvement
adaptation:                   # paper §3.3: snakegp adapt --from <healthy dir>
  damage_levels: [1, 2, 4, 8]
  runs: 20                    # per damage level and grammar
  mutation_probability: 0.1
  max_generations: 30
  stop_early: false           # full 30 generations, so the curves are comparable
