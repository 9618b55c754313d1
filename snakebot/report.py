"""Summary, tables and figures of an experiment directory, rebuilt from its store alone."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from snakebot.experiment import ExperimentDir

#: DIR/animations/<run key>.gif: the animations the HTML report embeds.
ANIMATIONS_DIR = "animations"


def build_report(exp: ExperimentDir) -> dict[str, Any]:
    """Write summary.json and the figures of an evolve or adapt experiment; no simulation."""
    if exp.kind == "adapt":
        from snakebot.adaptation import build_adapt_report

        return build_adapt_report(exp)
    return build_evolve_report(exp)


def build_evolve_report(exp: ExperimentDir) -> dict[str, Any]:
    from snakebot.analysis.figures import convergence_figure, gait_top_view

    config = exp.config()
    runs = exp.store.runs()
    summary_runs = []
    curves: dict[str, list[float]] = {}
    figures: list[str] = []
    for run in runs:
        key = run["run_key"]
        curves[key] = [g.best for g in exp.store.generations(key)]
        if run["status"] != "finished":
            summary_runs.append(
                {
                    "run": run["ordinal"],
                    "key": key,
                    "status": "unfinished",
                    "generations": len(curves[key]) - 1,
                }
            )
            continue
        result = run["result"]
        summary_runs.append(
            {
                "run": run["ordinal"],
                "key": key,
                "seed": {"entropy": run["spec"]["seed"], "spawn_key": run["spec"]["spawn_key"]},
                "best_fitness": run["best_fitness"],
                "generations": run["generations"],
                "termination": run["termination"],
                "gait": result["gait"],
                "direction_deg": result["direction_deg"],
                "best_xml": result["best_xml"],
                "best_sexp": result["best_sexp"],
            }
        )
        recording = exp.load_recording(key)
        if recording is not None:
            paths = gait_top_view(
                recording["trajectory"], config.physics.radius,
                exp.path / "figures" / f"gait-{key}",
                every=10, damaged=tuple(int(d) for d in recording["damaged"]),
                title=f"{key}: fitness {run['best_fitness']:.1f}, {result['gait']}",
            )  # fmt: skip
            figures += [exp.relative(p) for p in paths]
    if curves:
        paths = convergence_figure(
            curves,
            exp.path / "figures" / "convergence",
            title=f"Fitness convergence of {len(curves)} runs",
            target=config.evolution.target_fitness,
        )
        figures = [exp.relative(p) for p in paths] + figures
    finished = [r for r in summary_runs if "gait" in r]
    sidewinding = sum(r["gait"] == "sidewinding" for r in finished)
    requested, simulated = exp.store.counts()
    summary = {
        "kind": "evolve",
        "experiment": config.name,
        "seed": config.seed,
        "runs": summary_runs,
        "sidewinding_runs": sidewinding,
        "finished_runs": len(finished),
        "summary": f"sidewinding emerged in {sidewinding} of {len(finished)} runs",
        "evaluations_requested": requested,
        "evaluations_simulated": simulated,
        "figures": figures,
    }
    exp.write_summary(summary)
    return summary


def ensure_media(exp: ExperimentDir, echo: Callable[[str], None] = lambda _line: None) -> list[str]:
    """Render what the HTML page embeds and is missing; returns what could not be done.

    DIR/animations/<run>.gif for every run of an evolve experiment, and for the
    best run of each damage level and grammar of an adaptation sweep (from the
    recorded trial, with the experiment's physics and the run's damage); and the
    gait analysis (DIR/gait-analysis.json, DIR/figures/gait/); each only if absent.
    """
    try:
        from snakebot.analysis.animation import render_animation
        from snakebot.analysis.gait import ANALYSIS_NAME, analyze_experiment
        from snakebot.best_of_run import load_best_of_run, showcase_runs
    except ImportError as exc:  # e.g. Pillow missing: the page is built without them
        return [f"animations and gait analysis skipped ({exc})"]
    runs = showcase_runs(exp)
    if not runs:
        return []
    physics = exp.config().physics
    out_dir = exp.path / ANIMATIONS_DIR
    for run in runs:
        key = run["run_key"]
        path = out_dir / f"{key}.gif"
        if path.exists():
            continue
        best = load_best_of_run(exp, key, physics)
        out_dir.mkdir(exist_ok=True)
        info = render_animation(
            best.trajectory, dt=physics.control_dt, radius=physics.radius, path=path,
            damaged=best.damaged, ground_contacts=best.ground_contacts,
            title=f"{key}: fitness {best.fitness:.1f}, {best.gait}",
        )  # fmt: skip
        echo(f"animation: {exp.relative(info.path)} ({info.frames} frames)")
    if not (exp.path / ANALYSIS_NAME).exists():
        analyze_experiment(exp)
        echo(f"gait analysis: {ANALYSIS_NAME}, figures/gait/")
    return []
