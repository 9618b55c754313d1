"""Reports of an experiment directory, rebuilt from its store alone (no simulation).

- :mod:`~snakebot.report.tables`: tables as rows, with Markdown, CSV and HTML renderers.
- :mod:`~snakebot.report.evolve`, :mod:`~snakebot.report.adapt`: summary.json, the
  tables and figures of each kind of experiment.
- :mod:`~snakebot.report.programs`: programs.md, every best-of-run program three ways.
- :mod:`~snakebot.report.gait`: Fig. 3 for every best-of-run (gait-analysis.json).
- :mod:`~snakebot.report.media`: the animations the HTML page embeds.
- :mod:`~snakebot.report.html`: report.html, one self-contained page.
"""

from __future__ import annotations

from typing import Any

from snakebot.experiments.best_of_run import restore_best_files
from snakebot.report.adapt import build_adapt_report
from snakebot.report.evolve import build_evolve_report
from snakebot.store.directory import ExperimentDir


def build_report(exp: ExperimentDir) -> dict[str, Any]:
    """Write summary.json and the figures and tables of an evolve or adapt experiment
    (restoring any best-of-run genotype file that was deleted, from the store)."""
    restore_best_files(exp)
    if exp.kind == "adapt":
        return build_adapt_report(exp)
    return build_evolve_report(exp)


__all__ = ["build_adapt_report", "build_evolve_report", "build_report"]
