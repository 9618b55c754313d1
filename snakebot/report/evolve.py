"""The report of an evolve experiment, rebuilt from its store alone: summary.json,
the runs table and the figures (Fig. 2a convergence, Fig. 2b/c gait top views)."""

from __future__ import annotations

from typing import Any

from snakebot.analysis.gait_class import GAIT_CLASSES
from snakebot.experiments.best_of_run import run_gait, saved_recording
from snakebot.records import RunRecord
from snakebot.report.tables import Column, Table
from snakebot.store.directory import ExperimentDir


def run_gaits(exp: ExperimentDir) -> dict[str, str]:
    """Each finished run's gait class (:func:`~snakebot.experiments.best_of_run.run_gait`)."""
    physics = exp.config().physics
    return {run.key: run_gait(exp, run, physics) for run in exp.store.finished_runs()}


def runs_table(exp: ExperimentDir) -> Table:
    """One row per run: its seed and spawn key, best fitness, last generation index,
    termination, gait and direction."""
    gaits = run_gaits(exp)
    table = Table(
        f"{exp.config().name}: best of each run",
        [
            Column("run", "run"),
            Column("key", "key"),
            Column("seed", "seed"),
            Column("spawn key", "spawn_key"),
            Column("best fitness", "best_fitness"),
            Column("last generation", "last_generation"),
            Column("termination", "termination"),
            Column("gait", "gait"),
            Column("direction (deg)", "direction_deg", 1),
        ],
    )
    for run in exp.store.runs():
        # the run's generator: SeedSequence(seed, spawn_key), as the export writes them
        seed = str(run.spec.get("seed"))
        spawn = ";".join(map(str, run.spec.get("spawn_key", [])))
        if not run.finished:
            last = len(exp.store.generations(run.key)) - 1
            table.add(run.ordinal, run.key, seed, spawn, None, last, "unfinished", None, None)
            continue
        table.add(
            run.ordinal,
            run.key,
            seed,
            spawn,
            run.best_fitness,
            run.last_generation,
            run.termination,
            gaits.get(run.key),
            run.result.get("direction_deg"),
        )
    return table


def summary_run(exp: ExperimentDir, run: RunRecord, gait: str | None = None) -> dict[str, Any]:
    """One run as summary.json lists it: its random stream (the experiment's seed as
    ``entropy`` and the run's spawn key; ``seed`` in a summary written before store
    schema 3), best fitness, last generation index (``generations`` before schema 4),
    termination, gait, direction and best-of-run files (only its key and progress if
    unfinished)."""
    if not run.finished:
        return {
            "run": run.ordinal,
            "key": run.key,
            "status": "unfinished",
            "last_generation": len(exp.store.generations(run.key)) - 1,
        }
    result = run.result
    return {
        "run": run.ordinal,
        "key": run.key,
        "random_stream": {"entropy": run.spec["seed"], "spawn_key": run.spec["spawn_key"]},
        "best_fitness": run.best_fitness,
        "last_generation": run.last_generation,
        "termination": run.termination,
        "gait": gait or result["gait"],
        "direction_deg": result["direction_deg"],
        "best_xml": result["best_xml"],
        "best_sexp": result["best_sexp"],
    }


def build_evolve_report(exp: ExperimentDir) -> dict[str, Any]:
    """Write summary.json and the figures of an evolve experiment; no simulation."""
    from snakebot.analysis.figures import convergence_figure, gait_top_view

    config = exp.config()
    runs = exp.store.runs()
    figures: list[str] = []
    curves = {run.key: [g.best for g in exp.store.generations(run.key)] for run in runs}
    curves = {key: curve for key, curve in curves.items() if curve}  # killed before generation 0
    gaits = run_gaits(exp)
    for run in runs:
        recording = saved_recording(exp, run, config.physics) if run.finished else None
        if recording is not None:
            paths = gait_top_view(
                recording["trajectory"],
                config.physics.radius,
                exp.path / "figures" / f"gait-{run.key}",
                every=10,
                damaged=tuple(int(d) for d in recording["damaged"]),
                title=f"{run.key}: fitness {run.best_fitness:.1f}, {gaits[run.key]}",
            )
            figures += [exp.relative(p) for p in paths]
    if curves:
        paths = convergence_figure(
            curves,
            exp.path / "figures" / "convergence",
            title=f"Fitness convergence of {len(curves)} runs",
            target=config.evolution.target_fitness,
        )
        figures = [exp.relative(p) for p in paths] + figures
    summary_runs = [summary_run(exp, run, gaits.get(run.key)) for run in runs]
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
        "gaits": {c: sum(r["gait"] == c for r in finished) for c in GAIT_CLASSES},
        "evaluations_requested": requested,
        "evaluations_simulated": simulated,
        "figures": figures,
    }
    exp.write_summary(summary)
    return summary
