"""Analysis of results: the paper's figures, statistics and gait measures, from plain data.

Nothing here knows the store or experiment directories: callers pass numpy arrays,
lists and dicts (best-fitness curves, trajectories, Fd/Fh per run) and get files or
numbers back. Figures are written as PNG and SVG with the Agg backend. Nothing is
imported here, so that ``snakebot.analysis.stats`` does not load matplotlib.

- :mod:`~snakebot.analysis.figures`: Fig. 2a (convergence), Fig. 2b/c (top view of
  a gait), Fig. 3a (central segment around the centre of mass), Fig. 3b
  (ground-contact traces), Fig. 8 (adaptation to damage).
- :mod:`~snakebot.analysis.stats`: confidence intervals, recovery times, rank tests,
  effect sizes.
- :mod:`~snakebot.analysis.tracks`: ground-contact tracks and their angle to travel.
- :mod:`~snakebot.analysis.central_loop`: the central segment's loop around the centre
  of mass.
- :mod:`~snakebot.analysis.gait`: Fig. 3a/b and their metrics for one trial.
- :mod:`~snakebot.analysis.animation`: a GIF or MP4 of one trial (Pillow).
"""
