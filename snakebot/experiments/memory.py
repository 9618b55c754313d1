"""An evolve experiment in memory, in one call: ``snakebot.evolve(config)``.

The runs ``snakegp evolve`` makes for that config (the same specs, operators, grammar
file and evaluator, so the same generations bit for bit), kept by in-memory observers
instead of a store: nothing is written.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from snakebot.config import ExperimentConfig
from snakebot.evolution.loop import Callback, Observer, OnGeneration, RunOutcome, RunSpec
from snakebot.evolution.observers import Logbook, RunMemory
from snakebot.evolution.operators import Operators
from snakebot.evolution.sweep import run_sweep
from snakebot.execution import Executor, InlineExecutor
from snakebot.experiments.evolve import evolve_specs
from snakebot.experiments.grammars import configured_rules
from snakebot.experiments.runner import run_evaluator
from snakebot.gp import Genotype
from snakebot.gp.measuring import ConfigLike, as_config
from snakebot.grammar import ContextFreeGrammar
from snakebot.grammar.cfg import RuleSet


@dataclass(frozen=True)
class Evolved:
    """What :func:`evolve` made: each run's outcome, every generation (``memory``, a
    :class:`~snakebot.evolution.observers.RunMemory`: also a history to continue a run
    from), the logbook, and the grammar the genotypes are read with (``rules``)."""

    config: ExperimentConfig
    rules: RuleSet
    outcomes: dict[str, RunOutcome]
    memory: RunMemory
    logbook: Logbook

    @property
    def best(self) -> RunOutcome:
        """The fittest best-of-run (the first run's among equals)."""
        return max(self.outcomes.values(), key=lambda o: o.best_fitness)

    def genotype(self, run_key: str | None = None) -> Genotype:
        """The best-of-run genotype of ``run_key`` (default: :attr:`best`'s), read with
        the experiment's grammar."""
        outcome = self.outcomes[run_key] if run_key else self.best
        return Genotype.from_xml(outcome.best_xml, self.rules)


def evolve(
    config: ConfigLike,
    executor: Executor | None = None,
    on_generation: OnGeneration | None = None,
    on_run: Callable[[RunSpec, RunOutcome], None] | None = None,
    functions: Mapping[str, Callable[..., Any]] | None = None,
) -> Evolved:
    """Every run of the evolve experiment ``config`` (an ExperimentConfig, a YAML file or
    an experiment directory) in memory, its grammar file honoured; trials run on
    ``executor`` (default: in this process). Its operators and fitness are imported and
    checked first, as ``snakegp evolve`` does. ``functions`` binds symbols of the
    grammar file to Python callables (besides the config's ``grammar_functions``)."""
    experiment = as_config(config)
    rules = configured_rules(experiment, functions)
    ops = Operators.chosen(ContextFreeGrammar(rules), experiment.evolution, experiment.gp)
    memory, logbook = RunMemory(), Logbook()
    observers: list[Observer] = [memory, logbook]
    if on_generation is not None:
        observers.append(Callback(on_generation))
    outcomes: dict[str, RunOutcome] = {}

    def finished(spec: RunSpec, outcome: RunOutcome) -> None:
        outcomes[spec.key] = outcome
        if on_run is not None:
            on_run(spec, outcome)

    own = executor is None
    runner = executor or InlineExecutor()
    try:
        specs = evolve_specs(experiment)
        run_sweep(
            specs,
            lambda spec: run_evaluator(experiment, runner, spec),
            lambda _s: ops,
            1,
            observers,
            None,
            finished,
        )
    finally:
        if own:
            runner.close()
    ordered = {spec.key: outcomes[spec.key] for spec in specs}
    return Evolved(experiment, rules, ordered, memory, logbook)
