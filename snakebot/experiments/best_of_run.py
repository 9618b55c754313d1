"""The best-of-run trials of an experiment: written when a run ends, read by replays.

Every finished run leaves ``best/RUN.xml`` and ``best/RUN.sexp`` (its best
genotype) and ``best/RUN.npz`` (the recorded trial of that genotype, with the
run's damage, at heading 0 of the experiment's physics). Replays and the gait
analysis read the recording; when it is missing (an older directory, a deleted
file) the genotype is simulated again with the experiment's own physics and
the run's damage, which gives the same trial (a trial depends on nothing else).

A run's gait class is computed once, when it ends (:func:`finish_run`), by
:func:`snakebot.analysis.gait_class.trial_gait`, the rule
:func:`snakebot.gp.phenotype.recorded_trial` applies to any program: ``snakegp
simulate`` of a best-of-run genotype under its experiment's config shows the class
and displacement the store holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from snakebot.analysis.gait_class import GAIT_CLASSES, trial_gait
from snakebot.config import ExperimentConfig, PhysicsConfig
from snakebot.errors import SnakegpError, StoreError
from snakebot.evolution.loop import RunOutcome, RunSpec
from snakebot.experiments.grammars import experiment_rules
from snakebot.gp import (
    Genotype,
    angle_tables,
    genotype_file_text,
    load_genotype,
)
from snakebot.physics import Recording, record
from snakebot.reading import read_text
from snakebot.records import RunRecord
from snakebot.store.directory import ExperimentDir, genotype_digest


def record_best(
    exp: ExperimentDir,
    run_key: str,
    genotype: Genotype,
    physics: PhysicsConfig,
    damaged: tuple[int, ...],
) -> Recording:
    """Write a run's best-of-run genotype files and its recorded trial."""
    rec = _recorded(genotype, physics, damaged)
    exp.write_best_files(
        run_key,
        {kind: genotype_file_text(genotype, f".{kind}") for kind in ("xml", "sexp")},
        {
            "trajectory": rec.trajectory,
            "ground_contacts": rec.ground_contacts,
            "joint_angles": rec.joint_angles,
            "damaged": np.array(damaged, int),
            "genotype_sha256": np.array(genotype_digest(genotype.to_xml())),
        },
    )
    return rec


def saved_recording(
    exp: ExperimentDir, run: RunRecord, physics: PhysicsConfig
) -> dict[str, np.ndarray] | None:
    """A finished run's saved recording if it is sound and of this run (its shape, its
    damage, its genotype); None otherwise (a reader then simulates it again)."""
    shape = (physics.control_steps + 1, physics.segments)
    saved = exp.load_recording(run.key, shape, best_genotype(exp, run).to_xml())
    if saved is None or tuple(int(s) for s in saved["damaged"]) != tuple(run.damaged):
        return None
    return saved


def gait_of(
    genotype: Genotype,
    trajectory: np.ndarray,
    ground_contacts: np.ndarray,
    direction_deg: float,
    displacement_m: float,
    physics: PhysicsConfig,
) -> str:
    """The gait class of a recorded trial of ``genotype`` (:func:`trial_gait` of its
    tables; no simulation)."""
    pitch, yaw = angle_tables(genotype, physics)
    return trial_gait(pitch, yaw, trajectory, ground_contacts, direction_deg, displacement_m)


def _recorded(genotype: Genotype, physics: PhysicsConfig, damaged: tuple[int, ...]) -> Recording:
    """A best-of-run's trial: heading 0 of the experiment's physics, the run's damage."""
    return record(*angle_tables(genotype, physics), physics, damaged)


def finish_run(
    exp: ExperimentDir, spec: RunSpec, outcome: RunOutcome, config: ExperimentConfig
) -> None:
    """Best-of-run files and the run's row; the run is 'finished' only after both."""
    genotype = Genotype.from_xml(outcome.best_xml, experiment_rules(exp))
    rec = record_best(exp, spec.key, genotype, config.physics, spec.damaged)
    # The class of the trials that define the recorded fitness (their mean direction and
    # displacement), with the tracks of the heading-0 recording: computed once, here.
    gait = gait_of(
        genotype,
        rec.trajectory,
        rec.ground_contacts,
        outcome.direction_deg,
        outcome.displacement_m,
        config.physics,
    )
    paths = exp.best_paths(spec.key)
    exp.store.finish_run(
        spec.key,
        outcome.termination,
        outcome.best_fitness,
        outcome.best_generation,
        outcome.best_index,
        outcome.last_generation,
        {
            "best_xml": exp.relative(paths["xml"]),
            "best_sexp": exp.relative(paths["sexp"]),
            "direction_deg": outcome.direction_deg,
            "displacement_m": outcome.displacement_m,
            "gait": gait,
            **_confirmation(outcome),
        },
    )


def _confirmation(outcome: RunOutcome) -> dict[str, Any]:
    """At which fidelity the best-of-run's fitness was measured, and its fitness at the
    reference, for the runs measured there (fidelity.stop_confirmation: reference)."""
    if outcome.reference_fitness is None:
        return {}
    return {"fidelity": outcome.best_fidelity, "reference_fitness": outcome.reference_fitness}


@dataclass(frozen=True)
class BestOfRun:
    """One finished run's best trial: the motion (heading 0 of the experiment's physics)
    and what the store says of it (its fitness, at the experiment's full fidelity)."""

    key: str
    trajectory: np.ndarray  # (control_steps + 1, segments, 3), metres
    ground_contacts: np.ndarray  # (control_steps + 1, segments), bool
    damaged: tuple[int, ...]
    fitness: float
    displacement_m: float
    direction_deg: float
    re_recorded: bool  # True when the .npz was missing and the trial was simulated again
    gait: str  # the run's gait class, as stored (run_gait)


def best_genotype(exp: ExperimentDir, run: RunRecord) -> Genotype:
    """A finished run's best individual: index ``best_index`` of its last generation
    in the store (``best_generation`` is when that fitness was first reached; elites
    carry it to the end), or best/RUN.xml if the store lacks it; read with the
    experiment's grammar."""
    rules = experiment_rules(exp)
    for _gen, ind in exp.store.individuals(run.key, run.last_generation):
        if ind.idx == run.best_index and ind.fitness == run.best_fitness:
            return Genotype.from_xml(ind.genotype_xml, rules, label=f"{run.key} best-of-run")
    path = exp.best_paths(run.key)["xml"]
    if not path.is_file():
        raise StoreError(
            f"{exp.path}: neither the store nor best/{path.name} holds the best-of-run of {run.key}"
        )
    return load_genotype(path, rules)


def restore_best_files(exp: ExperimentDir) -> list[str]:
    """Write again every finished run's best-of-run genotype file that is missing (the
    store holds the genotype); returns the files restored. The recording (.npz) is
    not restored here: that takes a simulation, which readers do when they need it."""
    restored = []
    for run in exp.store.finished_runs():
        paths = exp.best_paths(run.key)
        genotype = best_genotype(exp, run)
        texts = {kind: genotype_file_text(genotype, f".{kind}") for kind in ("xml", "sexp")}
        wrong = {kind: text for kind, text in texts.items() if _text(paths[kind]) != text}
        if wrong:  # missing, damaged, or another genotype's
            exp.write_best_files(run.key, wrong, None)
            restored += [exp.relative(paths[kind]) for kind in wrong]
    return restored


def _text(path: Path) -> str | None:
    try:
        return read_text(path, "genotype")
    except SnakegpError:
        return None


def run_gait(exp: ExperimentDir, run: RunRecord, physics: PhysicsConfig) -> str:
    """A finished run's gait class, as its row in the store says (what summary, report,
    export, views, analysis and figures all show); only a store of a version that
    labelled gaits by direction alone ('lateral') is classified again, from its
    recording."""
    gait = run.result.get("gait")
    if gait in GAIT_CLASSES:
        return str(gait)
    return recorded_gait(exp, run, physics) or str(gait)


def recorded_gait(exp: ExperimentDir, run: RunRecord, physics: PhysicsConfig) -> str | None:
    """The gait class of a finished run from its saved recording (no simulation); None
    when the recording is missing."""
    saved = saved_recording(exp, run, physics)
    if saved is None:
        return None
    return gait_of(
        best_genotype(exp, run),
        saved["trajectory"],
        saved["ground_contacts"].astype(bool),
        float(run.result.get("direction_deg", np.nan)),
        float(run.result.get("displacement_m", np.nan)),
        physics,
    )


def showcase_runs(exp: ExperimentDir) -> list[RunRecord]:
    """The runs worth an animation: every run of an evolve experiment; for an
    adaptation sweep (up to 160 runs) the best run of each damage level and arm."""
    runs = exp.store.finished_runs()
    if exp.kind != "adapt":
        return runs
    best: dict[tuple[int, str], RunRecord] = {}
    for run in runs:
        group = (len(run.damaged), run.arm)
        if group not in best or (run.best_fitness or 0) > (best[group].best_fitness or 0):
            best[group] = run
    return [r for r in runs if r in best.values()]


def load_best_of_run(exp: ExperimentDir, run_key: str, physics: PhysicsConfig) -> BestOfRun:
    """The best trial of one finished run; StoreError naming the runs if there is none."""
    runs = {r.key: r for r in exp.store.runs()}
    run = runs.get(run_key)
    if run is None:
        known = ", ".join(runs) or "none"
        raise StoreError(f"{exp.path} has no run '{run_key}' (its runs: {known})")
    if not run.finished:
        raise StoreError(f"run '{run_key}' of {exp.path} is not finished: it has no best-of-run")
    return _best_of(exp, run, physics)


def load_bests_of_runs(
    exp: ExperimentDir, physics: PhysicsConfig, run_key: str | None = None
) -> list[BestOfRun]:
    """The best trial of every finished run (or of run ``run_key`` alone), in run order."""
    runs = exp.store.finished_runs()
    if run_key is not None:
        runs = [run for run in runs if run.key == run_key]
    return [_best_of(exp, run, physics) for run in runs]


def _best_of(exp: ExperimentDir, run: RunRecord, physics: PhysicsConfig) -> BestOfRun:
    genotype = best_genotype(exp, run)
    saved = saved_recording(exp, run, physics)
    if saved is not None:
        trajectory, contacts = saved["trajectory"], saved["ground_contacts"].astype(bool)
        direction = float(run.result.get("direction_deg", np.nan))
        displacement = float(run.result.get("displacement_m", np.nan))
        return BestOfRun(
            key=run.key,
            trajectory=trajectory,
            ground_contacts=contacts,
            damaged=tuple(int(s) for s in saved["damaged"]),
            fitness=float(run.best_fitness or 0.0),
            displacement_m=displacement,
            direction_deg=direction,
            re_recorded=False,
            gait=run_gait(exp, run, physics),
        )
    rec = _recorded(genotype, physics, run.damaged)
    r = rec.result
    return BestOfRun(
        key=run.key,
        trajectory=rec.trajectory,
        ground_contacts=rec.ground_contacts,
        damaged=run.damaged,
        fitness=float(run.best_fitness or 0.0),
        displacement_m=float(run.result.get("displacement_m", r.displacement_m)),
        direction_deg=float(run.result.get("direction_deg", r.direction_deg)),
        re_recorded=True,
        gait=run_gait(exp, run, physics),
    )
