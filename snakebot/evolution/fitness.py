"""Fitness of genotypes: angle tables, a cache per fidelity keyed by their hash, the executor.

New individuals are measured at the *first* fidelity: the screen with
multi-fidelity evaluation, else full fidelity. :meth:`Evaluator.confirm`
measures chosen ones at full fidelity. Identical angle tables are measured once
per fidelity and run; every fresh measurement is kept in :attr:`fresh` until
the loop commits it with its generation, so a resumed run rebuilds exactly the
cache it had.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from snakebot.execution import Executor, simulate_tables
from snakebot.fidelity import Fidelity, Racing, combine
from snakebot.gp import Genotype, angle_tables
from snakebot.physics import TrialResult
from snakebot.records import TrialRecord


@dataclass(frozen=True)
class Measured:
    """Results of a list of genotypes, in order, and what it took."""

    results: list[TrialResult]
    hashes: list[str]
    fidelity: str  # the fidelity level of these results
    simulated: int  # how many were measured now rather than found in the cache


@dataclass(frozen=True)
class Confirmed:
    """Full-fidelity results of a list of genotypes, None where racing stopped one."""

    results: list[TrialResult | None]
    simulated: int  # genotypes with at least one trial measured now


@dataclass
class Evaluator:
    """Measures genotypes on one body (one run's cache)."""

    executor: Executor
    full: Fidelity
    damaged: tuple[int, ...]
    batch_size: int
    screen: Fidelity | None = None
    racing: Racing | None = None
    # The fidelity a best crossing the target must hold at before its run stops
    # (fidelity.stop_confirmation: reference), or None to stop on the full fidelity.
    reference: Fidelity | None = None
    caches: dict[str, dict[str, TrialResult]] = field(default_factory=dict)
    fresh: list[tuple[str, str, TrialResult]] = field(default_factory=list)

    def __post_init__(self) -> None:
        # Within a run the fidelities are fixed, so one key per angle tables
        # serves every cache; the salt makes it unique across physics and damage.
        self._salt = self.first.cache_salt(self.damaged)
        for level in self.levels:
            self.caches.setdefault(level.name, {})
        if self.reference is not None:
            self.caches.setdefault(self.reference.name, {})

    @property
    def first(self) -> Fidelity:
        """The fidelity new individuals are measured at."""
        return self.screen or self.full

    @property
    def levels(self) -> list[Fidelity]:
        """The fidelities a new individual passes through: the screen (if any), then full."""
        return [self.full] if self.screen is None else [self.screen, self.full]

    def tables(self, genotype: Genotype) -> tuple[np.ndarray, np.ndarray]:
        """The (pitch, yaw) angle tables ``genotype`` runs, what a trial really depends on."""
        p = self.full.physics
        return angle_tables(genotype, p)

    def table_hash(self, pitch: np.ndarray, yaw: np.ndarray) -> str:
        """The cache key of a pair of angle tables on this run's body (physics and damage
        are in the salt): two genotypes with the same tables share one measurement."""
        digest = hashlib.blake2b(self._salt, digest_size=16)
        digest.update(pitch.tobytes())
        digest.update(yaw.tobytes())
        return digest.hexdigest()

    def evaluate(self, genotypes: Sequence[Genotype]) -> Measured:
        """Results at the first fidelity, in input order."""
        return self.evaluate_tables([self.tables(g) for g in genotypes])

    def evaluate_tables(
        self, tables: Sequence[tuple[np.ndarray, np.ndarray]], fidelity: Fidelity | None = None
    ) -> Measured:
        """As :meth:`evaluate`, for (pitch, yaw) tables computed elsewhere."""
        level = fidelity or self.first
        cache = self.caches[level.name]
        hashes: list[str] = []
        todo: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for pitch, yaw in tables:
            key = self.table_hash(pitch, yaw)
            hashes.append(key)
            if key not in cache and key not in todo:
                todo[key] = (pitch, yaw)
        fresh = simulate_tables(
            self.executor, list(todo.values()), level, self.damaged, self.batch_size
        )
        for key, result in zip(todo, fresh, strict=True):
            cache[key] = result
            self.fresh.append((level.name, key, result))
        return Measured([cache[k] for k in hashes], hashes, level.name, len(todo))

    def confirm(self, genotypes: Sequence[Genotype], threshold: float = -math.inf) -> Confirmed:
        """Results at full fidelity (the cache answers for those measured before).
        With racing, a genotype whose mean cannot reach ``threshold`` by the racing
        rule stops early and gets None."""
        if self.racing is None:
            measured = self.evaluate_tables([self.tables(g) for g in genotypes], self.full)
            return Confirmed(list(measured.results), measured.simulated)
        return self._race([self.tables(g) for g in genotypes], threshold, self.racing)

    def raced_out(self, key: str) -> bool:
        """Whether racing stopped the angle tables ``key`` (some trials, no result)."""
        first = f"{self.full.name}#0"
        return key not in self.caches[self.full.name] and key in self.caches.get(first, {})

    def _race(
        self, tables: Sequence[tuple[np.ndarray, np.ndarray]], threshold: float, rule: Racing
    ) -> Confirmed:
        """Full-fidelity trials one at a time for all the genotypes still racing. Each
        trial is cached and stored as level ``full#j``; a completed genotype gets
        exactly the non-racing result (the same trials, combined in the same order),
        stored with cpu_s 0 because its trials carry the cost."""
        full = self.caches[self.full.name]
        stages = self.full.single_trials()
        hashes = [self.table_hash(p, y) for p, y in tables]
        racing = {k: t for k, t in zip(hashes, tables, strict=True) if k not in full}
        touched: set[str] = set()
        for j, stage in enumerate(stages):
            cache = self.caches.setdefault(stage.name, {})
            todo = {k: t for k, t in racing.items() if k not in cache}
            fresh = simulate_tables(
                self.executor, list(todo.values()), stage, self.damaged, self.batch_size
            )
            for key, result in zip(todo, fresh, strict=True):
                cache[key] = result
                self.fresh.append((stage.name, key, result))
            touched.update(todo)
            for key in list(racing):
                trials = [self.caches[s.name][key] for s in stages[: j + 1]]
                if j + 1 == len(stages) or not trials[-1].valid:
                    result = self._completed(trials)
                    full[key] = result
                    self.fresh.append((self.full.name, key, result))
                    del racing[key]
                elif rule.hopeless([r.fitness for r in trials], len(stages), threshold):
                    del racing[key]
        return Confirmed([full.get(k) for k in hashes], len(touched))

    def _completed(self, trials: list[TrialResult]) -> TrialResult:
        """The full-fidelity result of a raced genotype (an invalid trial decides it
        at once, as it decides :func:`~snakebot.fidelity.combine`)."""
        if trials[-1].valid:
            result = combine(trials, self.full.headings_deg, self.full.aggregate)
        else:
            steps = sum(r.physics_steps for r in trials)
            result = dataclasses.replace(trials[-1], physics_steps=steps)
        return dataclasses.replace(result, cpu_seconds=0.0)

    def remember(self, trial: TrialRecord) -> None:
        """Put a committed measurement back in the cache (resuming a run)."""
        cache = self.caches.setdefault(trial.fidelity, {})
        cache.setdefault(
            trial.tables_hash,
            TrialResult(
                fitness=trial.fitness,
                displacement_m=trial.displacement_m,
                dx=trial.dx or 0.0,
                dy=trial.dy or 0.0,
                direction_deg=trial.direction_deg,
                valid=trial.valid,
                reason=trial.reason,
                physics_steps=0,
            ),
        )

    def take_fresh(self, generation: int) -> list[TrialRecord]:
        """The measurements since the last call, as records of ``generation``."""
        out = [
            TrialRecord(
                fidelity=level,
                tables_hash=key,
                generation=generation,
                fitness=r.fitness,
                valid=r.valid,
                reason=r.reason,
                displacement_m=r.displacement_m,
                direction_deg=r.direction_deg,
                cpu_s=r.cpu_seconds,
                dx=r.dx,
                dy=r.dy,
            )
            for level, key, r in self.fresh
        ]
        self.fresh.clear()
        return out
