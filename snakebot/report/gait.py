"""Fig. 3 of every best-of-run of an experiment directory, and gait-analysis.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from snakebot.analysis.gait import analyze_recording
from snakebot.errors import StoreError
from snakebot.experiments.best_of_run import load_bests_of_runs
from snakebot.store.directory import ExperimentDir
from snakebot.store.files import dump_json, write_atomic

#: The experiment's analysis, beside its summary.json.
ANALYSIS_NAME = "gait-analysis.json"


def analyze_experiment(exp: ExperimentDir, run_key: str | None = None) -> dict[str, Any]:
    """Fig. 3 of every finished best-of-run of an evolve or adapt experiment directory.

    Reads the recorded trials (re-simulating one only if its recording is missing), writes
    ``DIR/figures/gait/<run>-loop`` and ``<run>-contacts`` (PNG, SVG) and
    ``DIR/gait-analysis.json``, and returns what that file holds. With ``run_key``, the
    one finished run only: its figures are written, gait-analysis.json (of every run)
    is left as it is.
    """
    config = exp.config()
    physics = config.physics
    finished = [r.key for r in exp.store.finished_runs()]
    if not finished:
        raise StoreError(f"{exp.path} has no finished run: nothing to analyse")
    if run_key is not None and run_key not in finished:
        raise StoreError(
            f"{exp.path} has no finished run {run_key!r} (finished: "
            f"{', '.join(finished[:8])}{', ...' if len(finished) > 8 else ''})"
        )
    out_dir = exp.path / "figures" / "gait"
    runs = []
    for best in load_bests_of_runs(exp, physics, run_key):
        metrics = analyze_recording(
            best.trajectory,
            best.ground_contacts,
            physics=physics,
            fitness=best.fitness,
            displacement_m=best.displacement_m,
            direction_deg=best.direction_deg,
            gait=best.gait,  # the run's class as stored
            out_dir=out_dir,
            name=best.key,
            damaged=best.damaged,
            title=f"{best.key} (fitness {best.fitness:.1f}, {best.gait})",
        )
        metrics["figures"] = [exp.relative(Path(p)) for p in metrics["figures"]]
        del metrics["name"]  # the run key says it
        runs.append({"run": best.key, "re_recorded": best.re_recorded, **metrics})
    unfinished = [r.key for r in exp.store.runs() if not r.finished]
    sidewinding = sum(r["gait"] == "sidewinding" for r in runs)
    analysis = {
        "kind": exp.kind,
        "experiment": config.name,
        "runs": runs,
        "unfinished_runs": unfinished,
        "summary": f"sidewinding (lateral, travelling, parallel tracks) in {sidewinding} of "
        f"{len(runs)} runs",
    }
    if run_key is None:
        write_atomic(exp.path / ANALYSIS_NAME, dump_json(analysis))
    return analysis
