"""The storage-free step, its observers and operators passed in by name.

A run made in memory (no store, no directory) with the step and observers is the run
`snakegp evolve` records; an in-memory history resumes it exactly; a researcher's own
mutation, named in the config, is what the run mutates with.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner
from evolution_helpers import SMOKE, invoke
from snakegp.main import main

from snakebot.config import (
    BUILT_IN_OPERATORS,
    ExperimentConfig,
    load_config,
    load_experiment_config,
)
from snakebot.errors import ConfigError
from snakebot.evolution import (
    HallOfFame,
    Logbook,
    Operators,
    RunMemory,
    first_generation,
    run_evolution,
    step,
)
from snakebot.evolution.loop import terminated
from snakebot.evolution.operators import BUILT_IN, tournament_selection
from snakebot.execution import InlineExecutor
from snakebot.experiments.adapt import adaptation_settings
from snakebot.experiments.evolve import evolve_specs
from snakebot.experiments.runner import run_evaluator
from snakebot.gp import Genotype, crossover, grammar_population, mutate_at, ramped_population
from snakebot.grammar import context_free_grammar
from snakebot.measures import BUILT_IN_FITNESS
from snakebot.store.directory import ExperimentDir

# -- a researcher's own operator: the config names it as test_open_step:vertical_mutation


MUTATED: list[str] = []  # the genotypes it mutated (this module's, in this process)


def vertical_mutation(genotype, grammar, rng, limits, /):
    """Grammar-guided subtree mutation of the vertical expression only (the built-in
    picks either expression with probability 1/2): the built-in's draws, repeated
    until they fall on the vertical one, so every draw is from the rng passed in."""
    MUTATED.append(genotype.key())
    while True:
        child, point = mutate_at(genotype, grammar, rng, limits)
        if point[0] == "vertical":
            return child, point


# -- helpers -------------------------------------------------------------------------------


def smoke(**evolution) -> ExperimentConfig:
    return load_config(ExperimentConfig, SMOKE, {"evolution": evolution} if evolution else None)


def without_times(record):
    return dataclasses.replace(record, wall_s=0.0, cpu_s=0.0)


def trial_rows(trials):
    return sorted(dataclasses.astuple(dataclasses.replace(t, cpu_s=0.0)) for t in trials)


def stored(directory, run_key):
    with ExperimentDir.open(directory) as exp:
        store = exp.store
        return (
            [without_times(r) for r in store.generations(run_key)],
            store.individuals(run_key),
            trial_rows(store.trials(run_key)),
            next(r for r in store.runs() if r.key == run_key),
        )


def in_memory(memory: RunMemory, run_key):
    return (
        [without_times(r) for r in memory.generations(run_key)],
        memory.individuals(run_key),
        trial_rows(memory.trials(run_key)),
    )


# -- the step, in memory ---------------------------------------------------------------------


def test_a_run_made_in_memory_is_the_run_evolve_records(smoke_evolve):
    config = smoke()
    ops = Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    memory, logbook, fame = RunMemory(), Logbook(), HallOfFame(3)
    for spec in evolve_specs(config):
        evaluator = run_evaluator(config, InlineExecutor(), spec)
        outcome = run_evolution(spec, evaluator, ops, [memory, logbook, fame])
        generations, individuals, trials, run = stored(smoke_evolve, spec.key)
        assert in_memory(memory, spec.key) == (generations, individuals, trials)
        assert (
            outcome.termination,
            outcome.best_fitness,
            outcome.best_generation,
            outcome.best_index,
            outcome.last_generation,
        ) == (
            run.termination,
            run.best_fitness,
            run.best_generation,
            run.best_index,
            run.last_generation,
        )
        assert logbook.column(spec.key, "best") == [r.best for r in generations]
    # the hall of fame: the fittest distinct full-fidelity genotypes of both runs, each
    # where it first reached its best fitness
    first_best: dict[str, tuple[float, str, int]] = {}
    with ExperimentDir.open(smoke_evolve) as exp:
        for run in exp.store.runs():
            for gen, rec in exp.store.individuals(run.key):
                key = Genotype.from_xml(rec.genotype_xml).key()
                known = first_best.get(key)
                if rec.fidelity == "full" and (known is None or rec.fitness > known[0]):
                    first_best[key] = (rec.fitness, run.key, gen)
    assert len(first_best) > 3 and len(fame.entries) == 3
    for entry in fame.entries:
        assert (entry.fitness, entry.run_key, entry.generation) == first_best[entry.genotype.key()]
    fittest = sorted((f for f, _, _ in first_best.values()), reverse=True)[:3]
    assert [e.fitness for e in fame.entries] == fittest


def test_a_notebook_steps_a_run_by_hand(smoke_evolve):
    """first_generation and step, called directly, make the generations evolve stored."""
    config = smoke()
    spec = evolve_specs(config)[0]
    ops = Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    evaluator = run_evaluator(config, InlineExecutor(), spec)
    generation = first_generation(spec.rng(0), ops, evaluator)
    made = [generation]
    while terminated(spec, ops.evo, generation.number, -np.inf, generation.number) is None:
        generation = step(generation, spec.rng(generation.number + 1), ops, evaluator)
        made.append(generation)
    generations, individuals, trials, _run = stored(smoke_evolve, spec.key)
    assert [without_times(g.record) for g in made] == generations
    assert [(g.number, r) for g in made for r in g.individuals()] == individuals
    assert trial_rows(t for g in made for t in g.trials) == trials


def test_an_in_memory_history_resumes_a_run_exactly(smoke_evolve):
    config = smoke()
    spec = evolve_specs(config)[1]
    grammar = context_free_grammar()
    ops = Operators.chosen(grammar, config.evolution, config.gp)
    short = dataclasses.replace(ops, evo=dataclasses.replace(ops.evo, max_generations=1))
    memory = RunMemory()
    first = run_evolution(spec, run_evaluator(config, InlineExecutor(), spec), short, [memory])
    assert first.last_generation == 1
    # a fresh evaluator: its caches come back from the history
    outcome = run_evolution(
        spec, run_evaluator(config, InlineExecutor(), spec), ops, [memory], history=memory
    )
    generations, individuals, trials, run = stored(smoke_evolve, spec.key)
    assert in_memory(memory, spec.key) == (generations, individuals, trials)
    assert (outcome.best_fitness, outcome.last_generation) == (
        run.best_fitness,
        run.last_generation,
    )


# -- operators by name -----------------------------------------------------------------------


def test_the_config_and_the_loop_know_the_same_built_in_operators():
    operators = {k: v for k, v in BUILT_IN_OPERATORS.items() if k != "fitness"}
    assert {kind: tuple(names) for kind, names in BUILT_IN.items()} == operators
    assert tuple(BUILT_IN_FITNESS) == BUILT_IN_OPERATORS["fitness"]  # snakebot.measures


def test_a_config_without_the_operator_keys_means_todays_operators():
    config = load_config(ExperimentConfig, SMOKE)  # smoke.yaml names no operator
    ops = Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    assert (ops.initialize, ops.select, ops.crossover, ops.mutate) == (
        ramped_population,
        tournament_selection,
        crossover,
        mutate_at,
    )
    # the adaptation's own keys choose its initialization and whether it crosses over
    evo = adaptation_settings(config)
    adapted = Operators.chosen(context_free_grammar(), evo, config.gp)
    assert (adapted.initialize, adapted.crossover) == (grammar_population, crossover)
    contrast = load_config(
        ExperimentConfig, SMOKE, {"adaptation": {"crossover": False, "initialization": "ramped"}}
    )
    evo = adaptation_settings(contrast)
    assert (evo.crossover, evo.initialization) == ("none", "ramped")
    assert Operators.chosen(context_free_grammar(), evo, config.gp).crossover is None


@pytest.mark.parametrize(
    "key, value, fragment",
    [
        ("mutation", "gaussian", "must be a built-in mutation (grammar)"),
        ("selection", "no_such_module_here:pick", "cannot import module 'no_such_module_here'"),
        ("crossover", "test_open_step:no_such_crossover", "has no attribute 'no_such_crossover'"),
        ("mutation", "test_open_step:MUTATED", "is a list, not a Python function"),
        ("initialization", "os.path:", "package.module:function"),
        ("mutation", "os:system", "is a builtin_function_or_method, not a Python function"),
        ("selection", "builtins:len", "not a Python function"),
        ("selection", "test_open_step:vertical_mutation", "cannot take the 3 arguments"),
    ],
)
def test_an_operator_that_cannot_be_had_is_a_config_error_naming_the_key(key, value, fragment):
    # The config checks the form only (reading a config runs no code); the operators
    # are had, imported and their signature checked, by what makes offspring.
    with pytest.raises(ConfigError) as caught:
        config = smoke(**{key: value})
        Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    assert f"'evolution.{key}'" in str(caught.value) and fragment in str(caught.value)


def test_evolve_refuses_an_unknown_operator_before_making_anything(tmp_path):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main,
        [
            "evolve",
            "--config",
            str(SMOKE),
            "--out",
            str(out),
            "--set",
            "evolution.mutation=nowhere:mutate",
            "--quiet",
        ],
    )
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "evolution.mutation" in lines[0]
    assert not out.exists()
    with pytest.raises(ConfigError, match="'adaptation.initialization'"):
        load_config(ExperimentConfig, SMOKE, {"adaptation": {"initialization": "nowhere"}})


def test_a_researchers_mutation_named_in_the_config_is_the_one_evolve_uses(tmp_path):
    settings = [
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=1",
        "--set",
        "evolution.mutation_probability=1.0",
        "--workers",
        "1",
        "--quiet",
    ]
    ours, default = tmp_path / "ours", tmp_path / "default"
    MUTATED.clear()
    done = invoke(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        ours,
        "--set",
        "evolution.mutation=test_open_step:vertical_mutation",
        *settings,
    )
    assert done.exit_code == 0, done.output
    assert invoke("evolve", "--config", SMOKE, "--out", default, *settings).exit_code == 0
    # the experiment records the name, so a resume mutates with the same operator
    assert load_experiment_config(ours / "config.yaml").evolution.mutation == (
        "test_open_step:vertical_mutation"
    )
    points = {}
    for directory in (ours, default):
        with ExperimentDir.open(directory) as exp:
            rows = exp.store.individuals("run-00")
        points[directory] = [rec.mutated for _, rec in rows if rec.origin == "mutation"]
    # every offspring of generation 1 was mutated, by it, on the vertical expression
    room = smoke().evolution.population - smoke().evolution.elitism
    assert len(MUTATED) == len(points[ours]) == room
    assert {expression for expression, _ in points[ours]} == {"vertical"}
    assert {expression for expression, _ in points[default]} == {"horizontal", "vertical"}
    with ExperimentDir.open(ours) as a, ExperimentDir.open(default) as b:
        assert a.store.individuals("run-00", 1) != b.store.individuals("run-00", 1)
