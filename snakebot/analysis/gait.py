"""The paper's Fig. 3 analysis of a gait: the central segment's loop and the contact tracks.

Fig. 3 is the paper's evidence that sidewinding is a rolling helix: (a) the
central segment goes round the centre of mass like a point on a wheel, and (b)
the body touches the ground along parallel diagonal lines. For one recorded
trial, :func:`analyze_recording` draws both figures and measures both: the loop
(:mod:`snakebot.analysis.central_loop`) and the tracks
(:mod:`snakebot.analysis.tracks`). :func:`analyze_experiment` does it for every
best-of-run of an experiment directory (through :mod:`snakebot.best_of_run`: unlike
the rest of this package, it reads experiment directories) and writes
``gait-analysis.json``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from snakebot.analysis.central_loop import central_loop
from snakebot.analysis.figures import central_segment_figure, contact_traces_figure
from snakebot.analysis.tracks import contact_track_angle, contact_tracks
from snakebot.best_of_run import finished_runs, load_bests_of_runs
from snakebot.config import PhysicsConfig
from snakebot.errors import StoreError
from snakebot.experiment import ExperimentDir
from snakebot.physics import Recording, gait_class
from snakebot.store import dump_json, write_atomic

#: The experiment's analysis, beside its summary.json.
ANALYSIS_NAME = "gait-analysis.json"


def analyze_recording(
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    *,
    physics: PhysicsConfig,
    fitness: float,
    displacement_m: float,
    direction_deg: float,
    out_dir: Path,
    name: str,
    damaged: Sequence[int] = (),
    title: str = "",
    min_footprints: int = 3,
) -> dict[str, Any]:
    """Write Fig. 3a and 3b of one trial and return its gait metrics.

    ``trajectory`` and ``ground_contacts`` are those of
    :class:`snakebot.physics.Recording`; ``fitness``, ``displacement_m`` and
    ``direction_deg`` are the trial's result (the simulator's, not recomputed).
    The figures are ``out_dir/<name>-loop`` (3a) and ``out_dir/<name>-contacts``
    (3b), PNG and SVG. Values that do not exist (no full loop turn, no track with
    a heading) are None, so the dict is plain JSON.
    """
    loop = central_loop(trajectory, physics.control_dt)
    tracks = contact_tracks(trajectory, ground_contacts, min_footprints)
    angle = contact_track_angle(trajectory, ground_contacts, min_footprints)
    heading = title or name
    figures = central_segment_figure(
        trajectory,
        Path(out_dir) / f"{name}-loop",
        dt=physics.control_dt,
        title=f"{heading}: central segment around the centre of mass",
    )
    figures += contact_traces_figure(
        trajectory,
        ground_contacts,
        physics.radius,
        Path(out_dir) / f"{name}-contacts",
        title=f"{heading}: ground contacts",
        min_footprints=min_footprints,
    )
    metrics: dict[str, Any] = {
        "name": name,
        "fitness": fitness,
        "displacement_m": displacement_m,
        "direction_deg": direction_deg,
        "gait": gait_class(direction_deg, displacement_m),
        "damaged": sorted({int(s) for s in damaged}),
        **loop.metrics(),
        "tracks": len(tracks),
        "full_body_tracks": sum(len(set(t.segments)) == physics.segments for t in tracks),
        "track_angle_deg": angle,
        "track_length_m": float(np.mean([t.length_m for t in tracks])) if tracks else None,
        "figures": [str(p) for p in figures],
    }
    return {key: _json_value(value) for key, value in metrics.items()}


def analyze_trial(
    recording: Recording,
    *,
    physics: PhysicsConfig,
    out_dir: Path,
    name: str,
    damaged: Sequence[int] = (),
    title: str = "",
) -> dict[str, Any]:
    """:func:`analyze_recording` of a trial just recorded with :func:`snakebot.physics.record`."""
    result = recording.result
    return analyze_recording(
        recording.trajectory,
        recording.ground_contacts,
        physics=physics,
        fitness=result.fitness,
        displacement_m=result.displacement_m,
        direction_deg=result.direction_deg,
        out_dir=out_dir,
        name=name,
        damaged=damaged,
        title=title,
    )


def analyze_experiment(exp: ExperimentDir) -> dict[str, Any]:
    """Fig. 3 of every finished best-of-run of an evolve or adapt experiment directory.

    Reads the recorded trials (re-simulating one only if its recording is missing), writes
    ``DIR/figures/gait/<run>-loop`` and ``<run>-contacts`` (PNG, SVG) and
    ``DIR/gait-analysis.json``, and returns what that file holds.
    """
    config = exp.config()
    physics = config.physics
    if not finished_runs(exp):
        raise StoreError(f"{exp.path} has no finished run: nothing to analyse")
    out_dir = exp.path / "figures" / "gait"
    runs = []
    for best in load_bests_of_runs(exp, physics):
        metrics = analyze_recording(
            best.trajectory,
            best.ground_contacts,
            physics=physics,
            fitness=best.fitness,
            displacement_m=best.displacement_m,
            direction_deg=best.direction_deg,
            out_dir=out_dir,
            name=best.key,
            damaged=best.damaged,
            title=f"{best.key} (fitness {best.fitness:.1f}, {best.gait})",
        )
        metrics["figures"] = [exp.relative(Path(p)) for p in metrics["figures"]]
        del metrics["name"]  # the run key says it
        runs.append({"run": best.key, "re_recorded": best.re_recorded, **metrics})
    unfinished = [r["run_key"] for r in exp.store.runs() if r["status"] != "finished"]
    with_tracks = sum(r["gait"] == "sidewinding" and r["tracks"] > 0 for r in runs)
    analysis = {
        "kind": exp.kind,
        "experiment": config.name,
        "runs": runs,
        "unfinished_runs": unfinished,
        "summary": f"sidewinding with contact tracks in {with_tracks} of {len(runs)} runs",
    }
    write_atomic(exp.path / ANALYSIS_NAME, dump_json(analysis))
    return analysis


def _json_value(value: Any) -> Any:
    """NaN (a value that does not exist) as None; numpy scalars as Python numbers."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
