"""Fitness of genotypes: angle tables, a cache keyed by their hash, the executor."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from snakebot.config import PhysicsConfig
from snakebot.execution import Executor, simulate_tables
from snakebot.gp import Genotype, evaluate
from snakebot.physics import TrialResult


@dataclass
class Evaluator:
    """Evaluates genotypes on one body; identical angle tables are simulated once."""

    executor: Executor
    physics: PhysicsConfig
    damaged: tuple[int, ...]
    batch_size: int
    cache: dict[str, TrialResult] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # The key covers everything a trial depends on besides the tables.
        self._salt = repr((self.physics, self.damaged)).encode()

    def tables(self, genotype: Genotype) -> tuple[np.ndarray, np.ndarray]:
        p = self.physics
        return evaluate(genotype, steps=p.control_steps, joints=p.joints, limit=p.angle_limit)

    def table_hash(self, pitch: np.ndarray, yaw: np.ndarray) -> str:
        digest = hashlib.blake2b(self._salt, digest_size=16)
        digest.update(pitch.tobytes())
        digest.update(yaw.tobytes())
        return digest.hexdigest()

    def evaluate(self, genotypes: Sequence[Genotype]) -> tuple[list[TrialResult], list[str], int]:
        """Results and table hashes in input order, and how many trials were simulated."""
        return self.evaluate_tables([self.tables(g) for g in genotypes])

    def evaluate_tables(
        self, tables: Sequence[tuple[np.ndarray, np.ndarray]]
    ) -> tuple[list[TrialResult], list[str], int]:
        """As :meth:`evaluate`, for (pitch, yaw) tables computed elsewhere."""
        hashes: list[str] = []
        todo: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for pitch, yaw in tables:
            key = self.table_hash(pitch, yaw)
            hashes.append(key)
            if key not in self.cache and key not in todo:
                todo[key] = (pitch, yaw)
        fresh = simulate_tables(
            self.executor, list(todo.values()), self.physics, self.damaged, self.batch_size
        )
        self.cache.update(zip(todo, fresh, strict=True))
        return [self.cache[k] for k in hashes], hashes, len(todo)
