"""The healthy-Snakebot experiment (paper §2.3): independent GP runs from the grammar G."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from snakebot.config import ExperimentConfig
from snakebot.evolution.loop import OnGeneration, RunOutcome, RunSpec
from snakebot.evolution.operators import Operators
from snakebot.execution import Executor
from snakebot.experiments.grammars import configured_rules, grammar_copy
from snakebot.experiments.runner import operator_records, run_experiment
from snakebot.grammar import ContextFreeGrammar
from snakebot.store.directory import ExperimentDir, experiment_config_yaml
from snakebot.store.interruption import Interruption

#: spawn_key branch of the experiment seed used by healthy runs: run k uses (0, k).
EVOLVE_BRANCH = 0


def run_key(k: int) -> str:
    """The key of healthy run ``k``: ``run-03``."""
    return f"run-{k:02d}"


def evolve_specs(config: ExperimentConfig) -> list[RunSpec]:
    """The specs of the config's healthy runs (``first_run`` on, ``runs`` of them), each on
    its own branch of the experiment seed."""
    return [
        RunSpec(key=run_key(k), ordinal=k, seed=config.seed, spawn_key=(EVOLVE_BRANCH, k))
        for k in range(config.first_run, config.first_run + config.runs)
    ]


def run_evolve(
    config: ExperimentConfig,
    out: Path,
    executor: Executor,
    resume: bool = False,
    force: bool = False,
    on_generation: OnGeneration | None = None,
    on_run: Callable[[RunSpec, RunOutcome], None] | None = None,
    interruption: Interruption | None = None,
) -> ExperimentDir:
    """Run (or resume) the experiment into ``out``; its report is
    :func:`snakebot.report.build_report` of the returned directory. A grammar file
    (``grammar_file``) is checked before anything is written, and kept in the store.
    ``interruption``, the command's clean-up context, learns when ``force`` has
    replaced the experiment in ``out``."""
    rules = configured_rules(config)
    # A researcher's operators: found and digested without running them; imported
    # (running their module) only once the config is accepted: a new experiment's
    # before anything is made, a resumed one's after its config and code compared.
    records = operator_records(config.evolution, functions=config.grammar_functions)
    grammar = ContextFreeGrammar(rules)
    ops = None if resume else Operators.chosen(grammar, config.evolution, config.gp)
    exp = ExperimentDir.create(
        out,
        "evolve",
        experiment_config_yaml(config),
        resume,
        force,
        grammar_copy(rules),
        records,
        interruption,
    )
    try:
        ops = ops or Operators.chosen(grammar, config.evolution, config.gp)
        chosen = ops
        run_experiment(
            exp, config, evolve_specs(config), executor, lambda _spec: chosen, on_generation, on_run
        )
    except BaseException:
        exp.abandon()  # a new experiment that committed nothing leaves nothing
        exp.close()  # and its lock is free for the resume the message may suggest
        raise
    return exp
