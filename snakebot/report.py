"""Summary, tables and figures of an experiment directory, rebuilt from its store alone."""

from __future__ import annotations

from typing import Any

from snakebot.experiment import ExperimentDir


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
