"""The best-of-run trials of an experiment directory, as recorded or recorded again.

Every finished run leaves ``best/RUN.xml`` (its best genotype) and ``best/RUN.npz``
(the recorded trial of that genotype, with the run's damage). Replays and the
gait analysis read the recording; when it is missing (an older directory, a
deleted file) the genotype is simulated again with the experiment's own physics
and the run's damage, which gives the same trial (a trial depends on nothing
else).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from snakebot.config import PhysicsConfig
from snakebot.errors import StoreError
from snakebot.experiment import ExperimentDir
from snakebot.gp import angle_tables, load_genotype
from snakebot.physics import gait_class, record


@dataclass(frozen=True)
class BestOfRun:
    """One finished run's best trial: the motion and what the store says of it."""

    key: str
    trajectory: np.ndarray  # (control_steps + 1, segments, 3), metres
    ground_contacts: np.ndarray  # (control_steps + 1, segments), bool
    damaged: tuple[int, ...]
    fitness: float
    displacement_m: float
    direction_deg: float
    re_recorded: bool  # True when the .npz was missing and the trial was simulated again

    @property
    def gait(self) -> str:
        return gait_class(self.direction_deg, self.displacement_m)


def finished_runs(exp: ExperimentDir) -> list[dict[str, Any]]:
    """The store's rows of the finished runs, in run order."""
    return [r for r in exp.store.runs() if r["status"] == "finished"]


def showcase_runs(exp: ExperimentDir) -> list[dict[str, Any]]:
    """The runs worth an animation: every run of an evolve experiment; for an
    adaptation sweep (up to 160 runs) the best run of each damage level and grammar."""
    runs = finished_runs(exp)
    if exp.kind != "adapt":
        return runs
    best: dict[tuple[int, str], dict[str, Any]] = {}
    for run in runs:
        group = (len(run["spec"]["damaged"]), run["spec"]["grammar"])
        if group not in best or run["best_fitness"] > best[group]["best_fitness"]:
            best[group] = run
    return [r for r in runs if r in best.values()]


def load_best_of_run(exp: ExperimentDir, run_key: str, physics: PhysicsConfig) -> BestOfRun:
    """The best trial of one finished run; StoreError naming the runs if there is none."""
    runs = {r["run_key"]: r for r in exp.store.runs()}
    run = runs.get(run_key)
    if run is None:
        known = ", ".join(runs) or "none"
        raise StoreError(f"{exp.path} has no run '{run_key}' (its runs: {known})")
    if run["status"] != "finished":
        raise StoreError(f"run '{run_key}' of {exp.path} is not finished: it has no best-of-run")
    return _best_of(exp, run, physics)


def load_bests_of_runs(exp: ExperimentDir, physics: PhysicsConfig) -> list[BestOfRun]:
    """The best trial of every finished run, in run order."""
    return [_best_of(exp, run, physics) for run in finished_runs(exp)]


def _best_of(exp: ExperimentDir, run: dict[str, Any], physics: PhysicsConfig) -> BestOfRun:
    key = run["run_key"]
    damaged = tuple(int(s) for s in run["spec"].get("damaged", []))
    saved = exp.load_recording(key)
    if saved is not None:
        result = run["result"] or {}
        return BestOfRun(
            key=key,
            trajectory=saved["trajectory"],
            ground_contacts=saved["ground_contacts"].astype(bool),
            damaged=tuple(int(s) for s in saved["damaged"]),
            fitness=float(run["best_fitness"]),
            displacement_m=float(result.get("displacement_m", np.nan)),
            direction_deg=float(result.get("direction_deg", np.nan)),
            re_recorded=False,
        )
    xml = exp.best_paths(key)["xml"]
    if not xml.is_file():
        raise StoreError(f"run '{key}' of {exp.path} has neither a recording nor {xml.name}")
    genotype = load_genotype(xml)
    pitch, yaw = angle_tables(genotype, physics)
    rec = record(pitch, yaw, physics, damaged)
    return BestOfRun(
        key=key,
        trajectory=rec.trajectory,
        ground_contacts=rec.ground_contacts,
        damaged=damaged,
        fitness=rec.result.fitness,
        displacement_m=rec.result.displacement_m,
        direction_deg=rec.result.direction_deg,
        re_recorded=True,
    )
