"""Tournament selection."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def tournament(fitness: Sequence[float], rng: np.random.Generator, size: int = 2) -> int:
    """Index of the fittest of ``size`` individuals drawn with replacement; ties go to the
    first drawn."""
    contestants = rng.integers(len(fitness), size=size)
    best = int(contestants[0])
    for c in contestants[1:]:
        if fitness[int(c)] > fitness[best]:
            best = int(c)
    return best
