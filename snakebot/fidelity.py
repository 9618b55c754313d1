"""How a fitness is measured: one trial, or the aggregate of several perturbed ones.

A :class:`Fidelity` is the physics of a trial, the headings the body starts at
(one trial per heading) and how their fitnesses are combined. An experiment
measures at *full* fidelity (its ``physics`` and ``fidelity.trials``) and, with
multi-fidelity evaluation, screens new individuals at a cheaper *screen*
fidelity first. The *reference* is the yardstick of the physics study
(docs/physics.md): dWorldStep at 1.25 ms, the mean of four headings.

Turning the whole body about the vertical is an exact symmetry of the ideal
physics; whatever it changes in a fitness is numerical (the integrator, chaos)
or the friction pyramid's preferred axes. A gait whose fitness survives it is
a property of the controller, not of the simulator.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from snakebot.config import ExperimentConfig, OperatorChoice, PhysicsConfig
from snakebot.errors import ConfigError
from snakebot.measures import fitness_choice, rescored
from snakebot.migrations import (
    FIDELITY_KEY_FIELDS,
    FIRST_KEY_FORMAT,
    KEY_FORMAT,
    PHYSICS_KEY_FIELDS,
    in_key,
)
from snakebot.physics import Recording, TrialResult, record, simulate_batch

Aggregate = Literal["mean", "min"]
#: The engines a trial runs in: the ODE core, or the same body in MuJoCo (an optional
#: extra, snakebot.mujoco_engine, imported when a MuJoCo trial runs).
Engine = Literal["ode", "mujoco"]
ENGINES: tuple[Engine, ...] = ("ode", "mujoco")

#: The study's reference: dWorldStep at this step, over REFERENCE_HEADINGS_DEG.
REFERENCE_DT_S = 0.00125
REFERENCE_HEADINGS_DEG = (0.0, 22.5, 45.0, 67.5)
#: A fitness that keeps less than this share of itself at the reference (or in MuJoCo)
#: is an artefact of the simulator (docs/physics.md): simulate --check-fidelity, the
#: pipeline's champion check and the benchmarks judge by it.
ARTEFACT_KEEP = 0.8


@dataclass(frozen=True)
class Fidelity:
    """The physics of one trial, the headings of its trials, and their aggregate."""

    name: str  # "full", "screen", "reference": the cache level of this fidelity
    physics: PhysicsConfig
    headings_deg: tuple[float, ...] = (0.0,)
    aggregate: Aggregate = "mean"
    engine: Engine = "ode"
    # evolution.fitness when it is not the core's distance (snakebot.measures)
    fitness: OperatorChoice | None = None

    def trial_physics(self) -> list[PhysicsConfig]:
        """One PhysicsConfig per trial: the physics turned to each heading."""
        return [
            dataclasses.replace(self.physics, initial_heading=math.radians(h))
            if h
            else self.physics
            for h in self.headings_deg
        ]

    @property
    def trials(self) -> int:
        """How many trials (headings) one measurement at this fidelity runs."""
        return len(self.headings_deg)

    def single_trials(self) -> list[Fidelity]:
        """Trial j of this fidelity as a fidelity of its own, named ``NAME#j`` (the
        level racing caches and stores that trial under)."""
        return [
            Fidelity(f"{self.name}#{j}", p, engine=self.engine, fitness=self.fitness)
            for j, p in enumerate(self.trial_physics())
        ]

    def describe(self) -> dict[str, Any]:
        """The physics and aggregate of this fidelity, as the manifest records them."""
        out = self._describe()
        if self.fitness is not None:
            out["fitness"] = self.fitness.as_data()
        return out

    def _describe(self) -> dict[str, Any]:
        p = self.physics
        if self.engine == "mujoco":
            from snakebot.mujoco_engine import MujocoSettings

            return {
                "engine": "mujoco",
                "dt_ms": 1000.0 * MujocoSettings().timestep,
                "rolling_model": "condim 6" if p.rolling_model != "none" else "none",
                "headings_deg": list(self.headings_deg),
                "aggregate": self.aggregate,
            }
        return {
            "solver": p.solver,
            "dt_ms": 1000.0 * p.control_dt / p.substeps,
            "rolling_model": p.rolling_model,
            "headings_deg": list(self.headings_deg),
            "aggregate": self.aggregate,
        }

    def cache_salt(self, damaged: Sequence[int]) -> bytes:
        """Everything a fitness at this fidelity depends on besides the angle tables, in
        the key format of :mod:`snakebot.migrations` that keeps the keys of the version
        that measured it."""
        damage = repr(tuple(damaged))
        if self.headings_deg == (0.0,) and _first_format(self.physics):
            # A single trial of the original physics keeps the key of the first store
            # format, so an experiment begun before fidelity levels resumes intact.
            return f"({_physics_repr(self.physics, FIRST_KEY_FORMAT)}, {damage})".encode()
        named = []
        for key_field in FIDELITY_KEY_FIELDS:
            value = getattr(self, key_field.name)
            if not in_key(key_field, value, KEY_FORMAT):
                continue
            if key_field.name == "physics":
                named.append(f"physics={_physics_repr(value, KEY_FORMAT)}")
            elif key_field.name == "fitness":
                named.append(f"fitness={value.name!r}, params={value.params!r}")
            else:
                named.append(f"{key_field.name}={value!r}")
        return f"(Fidelity({', '.join(named)}), {damage})".encode()


def measure(
    fidelity: Fidelity, pitches: np.ndarray, yaws: np.ndarray, damaged: Sequence[int]
) -> list[TrialResult]:
    """The fitness of each (pitch, yaw) pair of the (trials, steps, joints) arrays."""
    batch = simulate_batch
    if fidelity.engine == "mujoco":
        from snakebot.mujoco_engine import simulate_batch as batch
    per_heading = [batch(pitches, yaws, p, damaged) for p in fidelity.trial_physics()]
    if fidelity.fitness is not None:  # a fitness of the measures, trial by trial
        pairs = zip(per_heading, fidelity.trial_physics(), strict=True)
        per_heading = [rescored(trials, p, fidelity.fitness) for trials, p in pairs]
    return [
        combine([trials[i] for trials in per_heading], fidelity.headings_deg, fidelity.aggregate)
        for i in range(len(pitches))
    ]


def record_trial(
    fidelity: Fidelity, pitch: np.ndarray, yaw: np.ndarray, damaged: Sequence[int]
) -> Recording:
    """The trial of the tables at heading 0 of ``fidelity``'s physics, recorded in its
    engine (what figures, animations and gait classes are made from)."""
    if fidelity.engine == "mujoco":
        from snakebot import mujoco_engine

        return mujoco_engine.record(pitch, yaw, fidelity.physics, damaged)
    return record(pitch, yaw, fidelity.physics, damaged)


def with_engine(fidelity: Fidelity, engine: str) -> Fidelity:
    """``fidelity`` run in ``engine`` (``ode`` or ``mujoco``): the same physics, headings
    and aggregate. A one-line ConfigError for an unknown engine."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    return dataclasses.replace(fidelity, engine=engine)


def transfer_fidelity(physics: PhysicsConfig, fitness: OperatorChoice | None = None) -> Fidelity:
    """The second opinion of the champion check: ``physics`` in MuJoCo, the mean of the
    reference's four headings (docs/physics.md, "The body in MuJoCo"), of ``fitness``
    (an experiment's own)."""
    return Fidelity("mujoco", physics, REFERENCE_HEADINGS_DEG, "mean", "mujoco", fitness=fitness)


def combine(
    results: Sequence[TrialResult], headings_deg: Sequence[float], aggregate: Aggregate
) -> TrialResult:
    """One result from the trials of one genotype: invalid if any trial is; else the
    fitness and displacement aggregated, the direction and (dx, dy), turned back to
    heading 0, averaged."""
    if len(results) == 1:
        return results[0]
    steps = sum(r.physics_steps for r in results)
    cpu = sum(r.cpu_seconds for r in results)
    for r in results:
        if not r.valid:
            return dataclasses.replace(r, physics_steps=steps, cpu_seconds=cpu)
    pick = min if aggregate == "min" else _mean
    dx = dy = 0.0
    for r, h in zip(results, headings_deg, strict=True):
        c, s = math.cos(math.radians(h)), math.sin(math.radians(h))
        dx += c * r.dx + s * r.dy
        dy += -s * r.dx + c * r.dy
    n = len(results)
    return TrialResult(
        fitness=pick([r.fitness for r in results]),
        displacement_m=pick([r.displacement_m for r in results]),
        dx=dx / n,
        dy=dy / n,
        direction_deg=_mean([r.direction_deg for r in results]),
        valid=True,
        reason="",
        physics_steps=steps,
        cpu_seconds=cpu,
    )


@dataclass(frozen=True)
class Racing:
    """When a racing confirmation stops an individual (docs/physics.md, "Racing").

    After j of k trials with mean m, the mean of all k is m plus (k - j)/k times
    the difference between the mean of the k - j trials to come and m; with
    per-trial standard deviation s that difference has standard deviation
    s sqrt((k - j) / (k j)). The individual stops when m plus ``z`` of those stays
    below the threshold it must beat, s being ``spread`` x the threshold (the
    measured chaos floor is a share of the fitness, and the threshold is the
    fitness the question is about).
    """

    spread: float
    z: float

    def hopeless(self, fitnesses: Sequence[float], trials: int, threshold: float) -> bool:
        """Whether a mean of ``trials`` trials that began with ``fitnesses`` cannot
        reach ``threshold`` by this rule (never before the first or after the last)."""
        done = len(fitnesses)
        if not 0 < done < trials or not math.isfinite(threshold) or threshold <= 0:
            return False
        sd = self.spread * threshold * math.sqrt((trials - done) / (trials * done))
        return _mean(fitnesses) + self.z * sd < threshold


def racing(config: ExperimentConfig) -> Racing | None:
    """The experiment's racing rule, or None when confirmations measure every trial."""
    f = config.fidelity
    return Racing(f.racing_spread, f.racing_z) if f.racing and f.screening else None


def _mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values)


def full_fidelity(config: ExperimentConfig) -> Fidelity:
    """What an experiment's recorded fitnesses mean: its physics over its trials."""
    f = config.fidelity
    headings = tuple(j * f.heading_step_deg for j in range(f.trials))
    return Fidelity(
        "full",
        config.physics,
        headings,
        f.aggregate,
        fitness=fitness_choice(config.evolution.fitness),
    )


def screen_fidelity(config: ExperimentConfig) -> Fidelity | None:
    """The cheap first look of multi-fidelity evaluation, or None without it."""
    f = config.fidelity
    if not f.screening:
        return None
    changes: dict[str, Any] = {"substeps": f.screen_substeps}
    if f.screen_rolling_model != "same":
        changes["rolling_model"] = f.screen_rolling_model
    if f.screen_solver != "same":
        changes["solver"] = f.screen_solver
    return Fidelity(
        "screen",
        dataclasses.replace(config.physics, **changes),
        fitness=fitness_choice(config.evolution.fitness),
    )


def reference_fidelity(
    physics: PhysicsConfig, dt_s: float = REFERENCE_DT_S, fitness: OperatorChoice | None = None
) -> Fidelity:
    """The yardstick: ``physics`` stepped by dWorldStep at ``dt_s``, mean of four headings
    (of ``fitness``: an experiment's own, :func:`snakebot.measures.fitness_choice`)."""
    substeps = max(1, round(physics.control_dt / dt_s))
    return Fidelity(
        "reference",
        dataclasses.replace(physics, solver="step", substeps=substeps),
        REFERENCE_HEADINGS_DEG,
        "mean",
        fitness=fitness,
    )


def kept_share(fitness: float, recorded: float) -> float | None:
    """The share of a ``recorded`` fitness that ``fitness`` (measured elsewhere) keeps;
    None when nothing positive was recorded."""
    return fitness / recorded if recorded > 0 else None


def is_artefact(keeps: float | None) -> bool:
    """Whether a fitness that keeps the share ``keeps`` (:func:`kept_share`) is an
    artefact of the simulator (less than :data:`ARTEFACT_KEEP`)."""
    return keeps is not None and keeps < ARTEFACT_KEEP


def is_artefact_of(fitness: float, recorded: float) -> bool:
    """Whether ``fitness``, measured in a check, makes a gait whose ``recorded`` fitness
    it was an artefact: :func:`is_artefact` of :func:`kept_share`."""
    return is_artefact(kept_share(fitness, recorded))


@dataclass(frozen=True)
class ReferenceCheck:
    """A gait measured at the reference: each heading's trial and their combination."""

    fidelity: Fidelity
    trials: tuple[TrialResult, ...]
    result: TrialResult

    def keeps(self, fitness: float) -> float | None:
        """The share of ``fitness`` (measured elsewhere) that the reference keeps."""
        return kept_share(self.result.fitness, fitness)


def reference_check(
    physics: PhysicsConfig,
    pitch: np.ndarray,
    yaw: np.ndarray,
    damaged: Sequence[int],
    fitness: OperatorChoice | None = None,
) -> ReferenceCheck:
    """The (steps, joints) tables measured at :func:`reference_fidelity` of ``physics``
    (with the experiment's ``fitness``, :func:`snakebot.measures.fitness_choice`), one
    trial per heading, and the trials combined as the reference combines them."""
    reference = reference_fidelity(physics, fitness=fitness)
    trials = [
        measure(dataclasses.replace(reference, headings_deg=(h,)), pitch[None], yaw[None], damaged)[
            0
        ]
        for h in reference.headings_deg
    ]
    result = combine(trials, reference.headings_deg, reference.aggregate)
    return ReferenceCheck(reference, tuple(trials), result)


def _first_format(physics: PhysicsConfig) -> bool:
    """Whether the physics is one the first key format can name: every field added
    since then holds its neutral value."""
    return all(
        getattr(physics, f.name) == f.neutral
        for f in PHYSICS_KEY_FIELDS
        if f.since > FIRST_KEY_FORMAT
    )


def _physics_repr(physics: PhysicsConfig, key_format: int) -> str:
    """The physics as a key of ``key_format`` names it: as its dataclass repr did, with
    the fields that format names."""
    fields = ", ".join(
        f"{f.name}={getattr(physics, f.name)!r}"
        for f in PHYSICS_KEY_FIELDS
        if in_key(f, getattr(physics, f.name), key_format)
    )
    return f"PhysicsConfig({fields})"
