"""The experiments of the paper, as run specs over the evolution loop.

- :mod:`~snakebot.experiments.evolve`: the healthy experiment (independent runs from G).
- :mod:`~snakebot.experiments.adapt`: adaptation to damage, G against G*, with the
  healthy experiment's best-of-run programs as champions placed in generation 0.
- :mod:`~snakebot.experiments.healthy`: reading a healthy experiment's best-of-run
  programs (for learn-grammar and adapt).
- :mod:`~snakebot.experiments.best_of_run`: the best-of-run files of a run, written
  as it ends and read back for replays.
- :mod:`~snakebot.experiments.runner`: what both share (manifest, sweep, best files).
"""
