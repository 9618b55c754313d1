"""Selection: tournament on fitness, and the double tournament of parsimony pressure."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from snakebot.gp import Genotype

if TYPE_CHECKING:
    from snakebot.config import EvolutionConfig


def tournament(fitness: Sequence[float], rng: np.random.Generator, size: int = 2) -> int:
    """Index of the fittest of ``size`` individuals drawn with replacement; ties go to the
    first drawn."""
    contestants = rng.integers(len(fitness), size=size)
    best = int(contestants[0])
    for c in contestants[1:]:
        if fitness[int(c)] > fitness[best]:
            best = int(c)
    return best


@dataclass(frozen=True)
class Contestant:
    """What a selection that sees individuals is given of each, in population order:
    its genotype, its fitness, its size (the symbols of both expressions) and its depth
    (the deeper expression's)."""

    index: int
    genotype: Genotype
    fitness: float
    size: int
    depth: int

    @classmethod
    def of(cls, index: int, genotype: Genotype, fitness: float) -> Contestant:
        """The individual at ``index``, its size and depth computed from ``genotype``."""
        return cls(index, genotype, fitness, sum(genotype.sizes()), max(genotype.depths()))


def parsimony_problem(parsimony: float = 1.4, size_first: bool = False) -> str | None:
    """What is wrong with :func:`parsimony_tournament`'s parameters (None: nothing)."""
    if isinstance(parsimony, bool) or not isinstance(parsimony, int | float):
        return f"parsimony must be a number in [1, 2], got {parsimony!r}"
    if not 1 <= parsimony <= 2:
        return f"parsimony must be in [1, 2], got {parsimony!r}"
    if not isinstance(size_first, bool):
        return f"size_first must be true or false, got {size_first!r}"
    return None


def parsimony_tournament(
    individuals: Sequence[Contestant],
    rng: np.random.Generator,
    evo: EvolutionConfig,
    /,
    parsimony: float = 1.4,
    size_first: bool = False,
) -> int:
    """Luke and Panait's double tournament (parsimony pressure without a size penalty
    in the fitness): built in as ``evolution.selection: parsimony``.

    A parsimony tournament of two individuals picks the smaller (fewer symbols) with
    probability ``parsimony / 2`` (``parsimony`` in [1, 2]: 1 is no pressure, 2 always
    the smaller; equal sizes: the first drawn). Default variant, fitness first: two
    fitness tournaments of ``evo.tournament_size`` (:func:`tournament`) give the two
    qualifiers of the parsimony tournament. ``size_first``: ``evo.tournament_size``
    parsimony tournaments of two random individuals give the qualifiers of a fitness
    tournament (ties to the first). Every draw from ``rng``."""
    fitness = [i.fitness for i in individuals]

    def smaller(a: int, b: int) -> int:
        pick_smaller = rng.random() < parsimony / 2  # drawn whatever the sizes
        if individuals[a].size == individuals[b].size:
            return a
        small, large = (a, b) if individuals[a].size < individuals[b].size else (b, a)
        return small if pick_smaller else large

    if not size_first:
        a = tournament(fitness, rng, evo.tournament_size)
        b = tournament(fitness, rng, evo.tournament_size)
        return smaller(a, b)
    best = -1
    for _ in range(evo.tournament_size):
        a, b = (int(x) for x in rng.integers(len(individuals), size=2))
        qualifier = smaller(a, b)
        if best < 0 or fitness[qualifier] > fitness[best]:
            best = qualifier
    return best
