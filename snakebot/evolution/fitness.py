"""Fitness of genotypes: angle tables, a cache per fidelity keyed by their hash, the executor.

New individuals are measured at the *first* fidelity: the screen with
multi-fidelity evaluation, else full fidelity. :meth:`Evaluator.confirm`
measures chosen ones at full fidelity. Identical angle tables are measured once
per fidelity and run; every fresh measurement is kept in :attr:`fresh` until
the loop commits it with its generation, so a resumed run rebuilds exactly the
cache it had.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from snakebot.execution import Executor, simulate_tables
from snakebot.fidelity import Fidelity
from snakebot.gp import Genotype, angle_tables
from snakebot.physics import TrialResult
from snakebot.store.records import TrialRecord


@dataclass(frozen=True)
class Measured:
    """Results of a list of genotypes, in order, and what it took."""

    results: list[TrialResult]
    hashes: list[str]
    fidelity: str  # the fidelity level of these results
    simulated: int  # how many were measured now rather than found in the cache


@dataclass
class Evaluator:
    """Measures genotypes on one body (one run's cache)."""

    executor: Executor
    full: Fidelity
    damaged: tuple[int, ...]
    batch_size: int
    screen: Fidelity | None = None
    caches: dict[str, dict[str, TrialResult]] = field(default_factory=dict)
    fresh: list[tuple[str, str, TrialResult]] = field(default_factory=list)

    def __post_init__(self) -> None:
        # Within a run the fidelities are fixed, so one key per angle tables
        # serves every cache; the salt makes it unique across physics and damage.
        self._salt = self.first.cache_salt(self.damaged)
        for level in self.levels:
            self.caches.setdefault(level.name, {})

    @property
    def first(self) -> Fidelity:
        """The fidelity new individuals are measured at."""
        return self.screen or self.full

    @property
    def levels(self) -> list[Fidelity]:
        return [self.full] if self.screen is None else [self.screen, self.full]

    def tables(self, genotype: Genotype) -> tuple[np.ndarray, np.ndarray]:
        p = self.full.physics
        return angle_tables(genotype, p)

    def table_hash(self, pitch: np.ndarray, yaw: np.ndarray) -> str:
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

    def confirm(self, genotypes: Sequence[Genotype]) -> Measured:
        """Results at full fidelity (the cache answers for those measured before)."""
        return self.evaluate_tables([self.tables(g) for g in genotypes], self.full)

    def remember(self, trial: TrialRecord) -> None:
        """Put a committed measurement back in the cache (resuming a run)."""
        cache = self.caches.setdefault(trial.fidelity, {})
        cache.setdefault(
            trial.tables_hash,
            TrialResult(
                trial.fitness, trial.displacement_m, 0.0, 0.0, trial.direction_deg,
                trial.valid, trial.reason, 0,
            ),
        )  # fmt: skip

    def take_fresh(self, generation: int) -> list[TrialRecord]:
        """The measurements since the last call, as records of ``generation``."""
        out = [
            TrialRecord(
                level,
                key,
                generation,
                r.fitness,
                r.valid,
                r.reason,
                r.direction_deg,
                r.displacement_m,
                r.cpu_seconds,
            )  # fmt: skip
            for level, key, r in self.fresh
        ]
        self.fresh.clear()
        return out
