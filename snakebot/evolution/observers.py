"""Observers of a run that keep what they see in memory: for a notebook, or a test.

Each is an :class:`~snakebot.evolution.loop.Observer`: pass any of them to
:func:`~snakebot.evolution.loop.run_evolution` (``observers=[...]``), or call its
``generation(spec, generation)`` yourself after each
:func:`~snakebot.evolution.loop.step`::

    logbook, fame, memory = Logbook(), HallOfFame(5), RunMemory()
    outcome = run_evolution(spec, evaluator, ops, [logbook, fame, memory])
    logbook.column(spec.key, "best")       # the convergence curve
    fame.entries[0].genotype               # the fittest distinct genotype
    run_evolution(longer, evaluator2, ops2, [memory], history=memory)  # continue it

The experiments' store is the observer (and the history) that keeps a run on disk
(:mod:`snakebot.experiments.runner`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from snakebot.evolution.loop import Generation, RunSpec
from snakebot.gp import Genotype
from snakebot.records import GenerationRecord, IndividualRecord, TrialRecord


@dataclass
class Logbook:
    """Every generation's logbook line (best, mean, median, ..., extra), by run key."""

    records: dict[str, list[GenerationRecord]] = field(default_factory=dict)

    def started(self, spec: RunSpec) -> None:
        """Start the run's list of lines."""
        self.records.setdefault(spec.key, [])

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Keep the generation's logbook line."""
        self.records.setdefault(spec.key, []).append(generation.record)

    def column(self, run_key: str, name: str) -> list[float]:
        """One statistic of a run's generations, in order (``"best"``: its curve)."""
        return [getattr(r, name) for r in self.records[run_key]]


@dataclass(frozen=True)
class Fame:
    """A genotype of the hall of fame and where it first reached its fitness."""

    fitness: float
    genotype: Genotype
    run_key: str
    generation: int


class HallOfFame:
    """The ``size`` fittest distinct genotypes (by :meth:`Genotype.key`) the observed
    runs made, among the fitnesses measured at ``fidelity`` (full: a screen's fitness
    is not comparable with it), each with the first generation that reached it."""

    def __init__(self, size: int = 10, fidelity: str = "full") -> None:
        self.size = size
        self.fidelity = fidelity
        self._fame: dict[str, Fame] = {}

    @property
    def entries(self) -> list[Fame]:
        """The fittest first; ties in the order they entered."""
        return list(self._fame.values())

    def started(self, spec: RunSpec) -> None:
        """Nothing to keep at the start."""
        pass

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Enter the generation's individuals measured at ``fidelity`` that beat their
        genotype's known fitness, then keep the ``size`` fittest."""
        for ind in generation.population:
            known = self._fame.get(key := ind.genotype.key())
            if ind.fidelity == self.fidelity and (known is None or ind.fitness > known.fitness):
                self._fame[key] = Fame(ind.fitness, ind.genotype, spec.key, generation.number)
        ranked = sorted(self._fame.items(), key=lambda item: -item[1].fitness)  # stable
        self._fame = dict(ranked[: self.size])


class RunMemory:
    """Every generation of the observed runs, as the store would keep them: an
    observer, and a :class:`~snakebot.evolution.loop.RunHistory` to resume a run from
    (``run_evolution(..., history=memory)``)."""

    def __init__(self) -> None:
        self._generations: dict[str, list[GenerationRecord]] = {}
        self._individuals: dict[str, list[tuple[int, IndividualRecord]]] = {}
        self._trials: dict[str, list[TrialRecord]] = {}

    def started(self, spec: RunSpec) -> None:
        """Start the run's lists (kept empty until its first generation)."""
        for kept in (self._generations, self._individuals, self._trials):
            kept.setdefault(spec.key, [])

    def generation(self, spec: RunSpec, generation: Generation) -> None:
        """Keep the generation's logbook line, individuals and trials."""
        self.started(spec)
        self._generations[spec.key].append(generation.record)
        self._individuals[spec.key] += [(generation.number, r) for r in generation.individuals()]
        self._trials[spec.key] += generation.trials

    def generations(self, run_key: str) -> list[GenerationRecord]:
        """The run's logbook lines, in order (a copy)."""
        return list(self._generations.get(run_key, []))

    def individuals(
        self, run_key: str, generation: int | None = None
    ) -> list[tuple[int, IndividualRecord]]:
        """``(generation, individual)`` pairs of the run, of one generation when given."""
        rows = self._individuals.get(run_key, [])
        return [(g, r) for g, r in rows if generation is None or g == generation]

    def trials(self, run_key: str) -> list[TrialRecord]:
        """Every fitness measured for the run, in order (a copy)."""
        return list(self._trials.get(run_key, []))
