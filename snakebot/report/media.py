"""The media an HTML report embeds: an animation per shown run, and the gait analysis."""

from __future__ import annotations

from collections.abc import Callable

from snakebot.experiments.best_of_run import load_best_of_run, showcase_runs
from snakebot.report.gait import ANALYSIS_NAME, analyze_experiment
from snakebot.store.directory import ExperimentDir

#: DIR/animations/<run key>.gif: the animations the HTML report embeds.
ANIMATIONS_DIR = "animations"


def ensure_media(exp: ExperimentDir, echo: Callable[[str], None] = lambda _line: None) -> list[str]:
    """Render what the HTML page embeds and is missing; returns what could not be done.

    DIR/animations/<run>.gif for every run of an evolve experiment, and for the
    best run of each damage level and arm of an adaptation sweep (from the
    recorded trial, with the experiment's physics and the run's damage); and the
    gait analysis (DIR/gait-analysis.json, DIR/figures/gait/); each only if absent.
    """
    try:
        from snakebot.analysis.animation import render_animation
    except ImportError as exc:  # e.g. Pillow missing: the page is built without them
        return [f"animations and gait analysis skipped ({exc})"]
    runs = showcase_runs(exp)
    if not runs:
        return []
    physics = exp.config().physics
    out_dir = exp.path / ANIMATIONS_DIR
    for run in runs:
        key = run.key
        path = out_dir / f"{key}.gif"
        if path.exists():
            continue
        best = load_best_of_run(exp, key, physics)
        out_dir.mkdir(exist_ok=True)
        info = render_animation(
            best.trajectory,
            dt=physics.control_dt,
            radius=physics.radius,
            path=path,
            damaged=best.damaged,
            ground_contacts=best.ground_contacts,
            title=f"{key}: fitness {best.fitness:.1f}, {best.gait}",
        )
        echo(f"animation: {info.path} ({info.frames} frames)")
    if not (exp.path / ANALYSIS_NAME).exists():
        analyze_experiment(exp)
        echo(f"gait analysis: {exp.path / ANALYSIS_NAME}, {exp.path / 'figures' / 'gait'}")
    return []
