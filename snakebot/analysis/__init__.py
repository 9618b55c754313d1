"""Analysis of results: the paper's figures, statistics and tables, from plain data.

Nothing here knows the store or the simulator: callers pass numpy arrays, lists
and dicts (best-fitness curves, trajectories, Fd/Fh per run) and get files or
numbers back. Figures are written as PNG and SVG with the Agg backend.

- :mod:`~snakebot.analysis.figures`: Fig. 2a (convergence), Fig. 2b/c (top view of
  a gait), Fig. 3a (central segment around the centre of mass), Fig. 3b
  (ground-contact traces), Fig. 8 (adaptation to damage).
- :mod:`~snakebot.analysis.stats`: confidence intervals, recovery time, Mann-Whitney.
- :mod:`~snakebot.analysis.tables`: the recovery table beside the paper's figures.
- :mod:`~snakebot.analysis.tracks`: ground-contact tracks and their angle to travel.
- :mod:`~snakebot.analysis.central_loop`: the central segment's loop around the centre
  of mass.
- :mod:`~snakebot.analysis.gait`: Fig. 3a/b and their metrics for one trial or every
  best-of-run of an experiment directory (the one module here that reads one).
- :mod:`~snakebot.analysis.animation`: a GIF or MP4 of one trial (not imported here:
  it loads Pillow).
"""

from __future__ import annotations

from snakebot.analysis.central_loop import CentralLoop, central_loop
from snakebot.analysis.figures import (
    Panel,
    adaptation_figure,
    central_segment_figure,
    contact_traces_figure,
    convergence_figure,
    gait_top_view,
    panel_from_runs,
)
from snakebot.analysis.stats import (
    bootstrap_ci,
    carry_forward,
    curve_band,
    generations_to_recovery,
    mann_whitney,
    mean_ci,
)
from snakebot.analysis.tables import PAPER_RECOVERY, PaperRecovery, RecoveryRow, recovery_table
from snakebot.analysis.tracks import ContactTrack, contact_track_angle, contact_tracks

__all__ = [
    "PAPER_RECOVERY",
    "CentralLoop",
    "ContactTrack",
    "Panel",
    "PaperRecovery",
    "RecoveryRow",
    "adaptation_figure",
    "bootstrap_ci",
    "carry_forward",
    "central_loop",
    "central_segment_figure",
    "contact_track_angle",
    "contact_traces_figure",
    "contact_tracks",
    "convergence_figure",
    "curve_band",
    "gait_top_view",
    "generations_to_recovery",
    "mann_whitney",
    "mean_ci",
    "panel_from_runs",
    "recovery_table",
]
