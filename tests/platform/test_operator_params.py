"""Operator parameters in the config, checked against the callable's keywords when it is
loaded (only their form when a config is merely read), recorded with the operator; and
several mutation operators mixed by their rates."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from platform_helpers import SMOKE, one_line_error, run

from snakebot.config import (
    EvolutionConfig,
    ExperimentConfig,
    OperatorChoice,
    from_mapping,
    load_config,
    to_mapping,
)
from snakebot.errors import ConfigError
from snakebot.evolution.operators import MutationMix, Operators
from snakebot.grammar import context_free_grammar
from snakebot.store.database import Store

TINY = [
    "--set",
    "runs=1",
    "--set",
    "evolution.max_generations=1",
    "--workers",
    "1",
    "--quiet",
    "--set",
    "evolution.mutation_probability=1",
]


def evolution(**data):
    return from_mapping(EvolutionConfig, data, prefix="evolution.")


def test_the_forms_of_an_operator_key():
    plain = evolution(mutation={"name": "grammar"})
    assert plain.mutation == "grammar"  # no parameters: the plain name, as before
    given = evolution(mutation={"name": "a.b:c", "params": {"step": 2, "xs": [1, 2]}})
    assert given.mutation == OperatorChoice("a.b:c", (("step", 2), ("xs", (1, 2))))
    assert to_mapping(given)["mutation"] == {"name": "a.b:c", "params": {"step": 2, "xs": [1, 2]}}
    several = evolution(mutation=[{"name": "grammar", "rate": 3}, {"name": "a:b", "rate": 1}])
    assert to_mapping(several)["mutation"] == [
        {"name": "grammar", "rate": 3.0},
        {"name": "a:b", "rate": 1.0},
    ]
    assert evolution(mutation=[{"name": "grammar"}]).mutation == "grammar"
    again = from_mapping(EvolutionConfig, yaml.safe_load(yaml.safe_dump(to_mapping(several))))
    assert again == several


@pytest.mark.parametrize(
    "value, fragment",
    [
        ({"name": "a:b", "parms": {}}, "unknown config key 'evolution.mutation.parms'"),
        ({"name": "a:b", "params": [1]}, "'evolution.mutation.params' must be a mapping"),
        ({"name": "a:b", "params": {"s": {"x": 1}}}, "'evolution.mutation.params.s' must be"),
        ({"name": "a:b", "params": {"s": float("inf")}}, "must be finite"),
        ([{"name": "grammar", "rate": 0}], "'evolution.mutation[0].rate' must be > 0"),
        ([], "must name at least one operator"),
        ({"params": {}}, "'evolution.mutation.name' must be a string"),
    ],
)
def test_a_malformed_operator_value_is_one_line_naming_its_key(value, fragment):
    with pytest.raises(ConfigError, match=None) as caught:
        evolution(mutation=value)
    assert fragment in str(caught.value)


def test_a_list_is_for_mutations_only():
    with pytest.raises(ConfigError, match="'evolution.selection' must be a name"):
        evolution(selection=[{"name": "tournament"}])


def test_reading_a_config_checks_only_the_form_of_parameters():
    # a module that does not exist and a keyword nobody checked: reading it runs nothing
    config = load_config(
        ExperimentConfig,
        SMOKE,
        {"evolution": {"mutation": {"name": "nowhere.at_all:fn", "params": {"whatever": 1}}}},
    )
    assert config.evolution.mutation.kwargs == {"whatever": 1}


def test_parameters_are_checked_against_the_keywords_when_loaded(lab):
    config = load_config(
        ExperimentConfig,
        SMOKE,
        {"evolution": {"mutation": {"name": f"{lab}:stepped", "params": {"stepp": 2}}}},
    )
    with pytest.raises(ConfigError) as caught:
        Operators.chosen(context_free_grammar(), config.evolution, config.gp)
    assert str(caught.value) == (
        f"config key 'evolution.mutation.params': {lab}:stepped has no "
        "parameter 'stepp' (its keywords: step)"
    )
    with pytest.raises(ConfigError, match="grammar takes no parameters|no parameter 'x'"):
        evo = evolution(mutation={"name": "grammar", "params": {"x": 1}})
        Operators.chosen(context_free_grammar(), evo, config.gp)


def test_a_parameterised_mutation_end_to_end_recorded_and_resumed_only_alike(lab, tmp_path):
    out = tmp_path / "e"
    value = f"{{name: {lab}:stepped, params: {{step: 2}}}}"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.mutation={value}", *TINY
    )
    assert result.exit_code == 0, result.output
    written = yaml.safe_load((out / "config.yaml").read_text())
    assert written["evolution"]["mutation"] == {"name": f"{lab}:stepped", "params": {"step": 2}}
    store = Store.open(out, readonly=True)
    try:
        recorded = json.loads(store.meta("operators"))
        mutated = [i for _g, i in store.individuals("run-00") if i.origin == "mutation"]
    finally:
        store.close()
    assert recorded["evolution.mutation"]["params"] == {"step": 2}
    assert recorded["evolution.mutation"]["name"] == f"{lab}:stepped"
    assert mutated  # mutation_probability 1: every offspring
    other = f"{{name: {lab}:stepped, params: {{step: 3}}}}"
    refused = run(
        "evolve", "--out", out, "--resume", "--quiet", "--set", f"evolution.mutation={other}"
    )
    one_line_error(refused, "evolution.mutation")


def test_several_mutations_are_picked_by_their_rates_from_the_rng():
    mix = MutationMix((None, None), (3.0, 1.0))  # type: ignore[arg-type]
    rng = np.random.default_rng(5)
    picks = [mix.pick(rng) for _ in range(4000)]
    assert abs(picks.count(0) / 4000 - 0.75) < 0.03
    # one draw per pick, from the rng given: the same stream picks the same operators
    again = np.random.default_rng(5)
    assert [mix.pick(again) for _ in range(4000)] == picks


def test_several_mutations_end_to_end(lab, tmp_path):
    out = tmp_path / "mix"
    value = f"[{{name: grammar, rate: 1}}, {{name: '{lab}:keep', rate: 1}}]"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--set",
        f"evolution.mutation={value}",
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=2",
        *TINY[4:],
    )
    assert result.exit_code == 0, result.output
    store = Store.open(out, readonly=True)
    try:
        recorded = json.loads(store.meta("operators"))
        points = [i.mutated for _g, i in store.individuals("run-00") if i.origin == "mutation"]
    finally:
        store.close()
    assert set(recorded) == {"evolution.mutation[1]"}  # the built-in is not code to record
    # `keep` says no point, the grammar's mutation says where: both were picked
    assert None in points and any(p is not None for p in points)
