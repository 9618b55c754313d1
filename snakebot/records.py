"""The records of an experiment: runs, generations, individuals, measured fitnesses.

Plain, typed and free of GP and physics: the evolution loop builds them (its logbook
and what a run leaves behind), and the store keeps them (:mod:`snakebot.store`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class RunRecord:
    """One run of an experiment, as the store knows it."""

    key: str
    ordinal: int
    spec: dict[str, Any]  # RunSpec.as_dict(): seed, spawn_key, damaged, arm, ...
    status: str  # "running" until the best-of-run files are written, then "finished"
    termination: str | None = None
    best_fitness: float | None = None
    best_generation: int | None = None
    best_index: int | None = None
    # the last generation index (the store's and the export's column "last_generation")
    last_generation: int | None = None
    result: dict[str, Any] = field(default_factory=dict)  # best files, direction, gait

    @property
    def finished(self) -> bool:
        """Whether the run finished (its best-of-run files are written)."""
        return self.status == "finished"

    @property
    def damaged(self) -> tuple[int, ...]:
        """The run's damaged segments (none: the healthy body)."""
        return tuple(int(s) for s in self.spec.get("damaged", []))

    @property
    def arm(self) -> str:
        """The run's arm, the grammar it varied programs with (``G``, ``G*``, ``G*+``;
        an evolve run's is ``G``). The store reads an older spec's ``grammar`` as it
        (:func:`snakebot.migrations.current_names`)."""
        return str(self.spec.get("arm", "G"))


@dataclass(frozen=True)
class TreeShape:
    """Size and depth of both expressions of a genotype (docs/gp.md)."""

    size_h: int
    depth_h: int
    size_v: int
    depth_v: int


@dataclass(frozen=True)
class IndividualRecord:
    """One individual of a generation as the store keeps it: its genotype, where it came
    from, and its fitness at ``fidelity`` with what the trial measured."""

    idx: int
    origin: str  # init | champion | elite | copy | crossover | mutation (snakebot.evolution.loop)
    genotype_xml: str
    tables_hash: str
    fitness: float
    valid: bool
    reason: str
    displacement_m: float
    direction_deg: float
    fidelity: str = "full"  # the fidelity of this fitness: "full", "screen" or "reference"
    parents: tuple[int, ...] = ()  # indices in the previous generation, the main parent first
    shape: TreeShape | None = None
    # a mutation's point: (expression, preorder index of the new subtree's root)
    mutated: tuple[str, int] | None = None


@dataclass(frozen=True)
class TrialRecord:
    """One measured fitness: what the evaluation cache holds."""

    fidelity: str
    tables_hash: str
    generation: int
    fitness: float
    valid: bool
    reason: str
    displacement_m: float
    direction_deg: float
    cpu_s: float
    # the displacement (m) as the trials' result holds it (turned back to heading 0 over
    # several headings): with the rest, the measures a fitness is a function of
    # (snakebot.measures); None in stores written before they were kept
    dx: float | None = None
    dy: float | None = None


@dataclass(frozen=True)
class GenerationRecord:
    """A generation's logbook line: its fitness statistics, what it cost (trials
    requested and simulated, seconds), the random state it ended with and ``extra``
    (the usage counts, the confirmations, what G*+ learned)."""

    generation: int
    best: float
    mean: float
    median: float
    worst: float
    diversity: float
    requested: int
    simulated: int
    invalid: int
    wall_s: float
    rng_state: dict[str, Any]
    extra: dict[str, Any]
    std: float | None = None
    cpu_s: float = 0.0  # CPU seconds of the trials simulated for this generation
    sizes: dict[str, float] | None = None  # size_h_mean, size_h_max, ... (ADDED_COLUMNS)
