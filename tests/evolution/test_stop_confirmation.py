"""A run stops only on a best that holds at the reference (fidelity.stop_confirmation).

The hand-made cases make the reference agree or disagree with the full fidelity by
construction: a "reference" that is the full fidelity itself, and one on a body
without friction, where no gait goes anywhere.
"""

from __future__ import annotations

import dataclasses
import json

from evolution_helpers import SMOKE, invoke

from snakebot.config import ExperimentConfig, load_config
from snakebot.evolution import Operators, RunMemory, run_evolution
from snakebot.execution import InlineExecutor
from snakebot.experiments.evolve import evolve_specs
from snakebot.experiments.runner import run_evaluator
from snakebot.fidelity import full_fidelity
from snakebot.grammar import context_free_grammar
from snakebot.store.directory import ExperimentDir

#: Below the smoke runs' bests (11.7 and 26.2 at full fidelity): both cross it.
TARGET = 10.0


def smoke(**fidelity):
    overrides = {"evolution": {"target_fitness": TARGET, "max_generations": 4}}
    if fidelity:
        overrides["fidelity"] = fidelity
    return load_config(ExperimentConfig, SMOKE, overrides)


def run(config, reference="real", history=None, observers=(), max_generations=None):
    spec = evolve_specs(config)[1]
    ops = Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    if max_generations is not None:
        ops = dataclasses.replace(
            ops, evo=dataclasses.replace(ops.evo, max_generations=max_generations)
        )
    evaluator = run_evaluator(config, InlineExecutor(), spec)
    if reference == "agrees":  # the full fidelity itself, under the reference's name
        evaluator = dataclasses.replace(
            evaluator, reference=dataclasses.replace(full_fidelity(config), name="reference")
        )
    elif reference == "disagrees":  # no friction: every gait stays where it is
        full = full_fidelity(config)
        frictionless = dataclasses.replace(full.physics, friction_mu=0.0)
        evaluator = dataclasses.replace(
            evaluator, reference=dataclasses.replace(full, name="reference", physics=frictionless)
        )
    return run_evolution(spec, evaluator, ops, list(observers), history=history)


def test_without_confirmation_the_run_stops_at_the_first_crossing():
    outcome = run(smoke(stop_confirmation="full"))
    assert outcome.termination == f"fitness > {TARGET:g}"
    assert outcome.best_fidelity == "full" and outcome.reference_fitness is None


def test_a_reference_that_agrees_stops_where_the_full_fidelity_would():
    plain = run(smoke(stop_confirmation="full"))
    confirmed = run(smoke(), reference="agrees")
    assert confirmed.termination == plain.termination
    assert (confirmed.last_generation, confirmed.best_fitness) == (
        plain.last_generation,
        plain.best_fitness,
    )
    assert confirmed.best_fidelity == "reference"
    assert confirmed.reference_fitness == confirmed.best_fitness


def test_a_reference_that_disagrees_never_lets_the_run_stop_on_the_target():
    memory = RunMemory()
    outcome = run(smoke(), reference="disagrees", observers=[memory])
    assert not outcome.termination.startswith("fitness")
    spec_key = evolve_specs(smoke())[1].key
    checked = [rec for _gen, rec in memory.individuals(spec_key) if rec.fidelity == "reference"]
    assert checked, "the crossing bests were measured at the reference"
    assert all(rec.fitness <= TARGET for rec in checked)  # none held, so none stopped the run
    assert outcome.best_fitness <= TARGET  # a refuted best is ranked by its reference fitness
    assert outcome.reference_fitness is not None and outcome.reference_fitness <= TARGET
    bests = [r.best for r in memory.generations(spec_key)]
    assert max(bests) <= TARGET


def test_a_run_with_refuted_bests_resumes_exactly():
    whole = RunMemory()
    expected = run(smoke(), reference="disagrees", observers=[whole])
    part = RunMemory()
    run(smoke(), reference="disagrees", observers=[part], max_generations=1)
    resumed = run(smoke(), reference="disagrees", observers=[part], history=part)
    key = evolve_specs(smoke())[1].key

    def rows(memory):
        return (
            [dataclasses.replace(r, wall_s=0.0, cpu_s=0.0) for r in memory.generations(key)],
            memory.individuals(key),
        )

    assert rows(part) == rows(whole)
    assert (resumed.best_fitness, resumed.last_generation) == (
        expected.best_fitness,
        expected.last_generation,
    )


def test_evolve_records_at_which_fidelity_its_champions_were_confirmed(tmp_path):
    out = tmp_path / "exp"
    invoke("evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.target_fitness={TARGET}")
    with ExperimentDir.open(out) as exp:
        runs = exp.store.finished_runs()
        for r in runs:
            assert r.result["reference_fitness"] is not None
            if r.termination.startswith("fitness"):
                assert r.result["fidelity"] == "reference"
                assert r.best_fitness == r.result["reference_fitness"] > TARGET
        reference_rows = [
            rec
            for r in runs
            for _g, rec in exp.store.individuals(r.key)
            if rec.fidelity == "reference"
        ]
    assert reference_rows  # the crossing bests, measured at the reference, are stored
    assert json.loads(json.dumps(runs[0].result))  # plain data
