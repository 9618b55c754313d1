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

from collections.abc import Callable
from pathlib import Path
from typing import Any

from snakebot.experiments.best_of_run import restore_best_files
from snakebot.report.adapt import SweepStats, build_adapt_report, sweep_stats
from snakebot.report.evolve import build_evolve_report
from snakebot.store.directory import ExperimentDir


def write_reports(
    exp: ExperimentDir,
    html: bool = False,
    animations: bool = True,
    echo: Callable[[str], None] = lambda _line: None,
    stats: SweepStats | None = None,
) -> tuple[dict[str, Any], list[Path]]:
    """Everything ``snakegp report`` writes: summary.json, tables and figures, programs.md
    and, with ``html``, report.html (first rendering the missing animations and gait
    analysis, unless ``animations`` is False). Returns the summary and the files.
    ``stats``: an adapt experiment's :func:`~snakebot.report.adapt.sweep_stats` when the
    caller has them; else made here, once for every file."""
    from snakebot.report.html import write_html_report
    from snakebot.report.media import ensure_media
    from snakebot.report.programs import best_programs, write_programs

    if exp.kind == "adapt" and stats is None:
        stats = sweep_stats(exp)
    summary = build_report(exp, stats)
    programs = best_programs(exp)
    written = [write_programs(exp, programs)]
    if html:
        if animations:
            for note in ensure_media(exp, echo=echo):
                echo(note)
        written.append(write_html_report(exp, summary, programs, stats))
    return summary, written


def build_report(exp: ExperimentDir, stats: SweepStats | None = None) -> dict[str, Any]:
    """Write summary.json and the figures and tables of an evolve or adapt experiment
    (restoring any best-of-run genotype file that was deleted, from the store);
    ``stats``: an adapt experiment's :func:`~snakebot.report.adapt.sweep_stats` when the
    caller has them (else made here)."""
    restore_best_files(exp)
    if exp.kind == "adapt":
        return build_adapt_report(exp, stats)
    return build_evolve_report(exp)


__all__ = ["build_adapt_report", "build_evolve_report", "build_report"]
