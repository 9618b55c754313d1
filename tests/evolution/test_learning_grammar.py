"""A researcher's own grammar that learns during a run, through the loop's generic hook.

Any grammar with ``record_key``, ``updates``, ``learn_generation`` and ``replay_all``
(:class:`snakebot.grammar.cfg.LearningGrammar`) learns after every generation; its
updates are kept in the generation records and replayed on resume, so a run resumed
from memory is the uninterrupted run. G*+ is one such grammar; this one is written here.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from evolution_helpers import SMOKE

from snakebot.config import ExperimentConfig, load_config
from snakebot.evolution import Operators, RunMemory, run_evolution
from snakebot.execution import InlineExecutor
from snakebot.experiments.evolve import evolve_specs
from snakebot.experiments.runner import run_evaluator
from snakebot.grammar.cfg import Alternative, ContextFreeGrammar, LearningGrammar


class FavouriteFirst(ContextFreeGrammar):
    """G, except that the first alternative of every choice gets weight ``boost``, and
    ``boost`` grows by the share of the generation's best program's size over 100."""

    record_key = "favourite_first"

    def __init__(self) -> None:
        super().__init__()
        self.boost = 1.0
        self.updates = 0
        self.learned: list[float] = []

    def choose(self, lhs, context, expression, rng, allowed=None) -> Alternative:
        alts = allowed if allowed is not None else self.rules.alternatives(lhs, expression)
        if len(alts) == 1:
            return alts[0]
        self.choices += 1
        weights = np.array([self.boost] + [1.0] * (len(alts) - 1))
        return alts[int(rng.choice(len(alts), p=weights / weights.sum()))]

    def learn_generation(self, ranked):
        best, _fitness = next(iter(ranked))
        update = {"boost": self.boost + best.horizontal.size / 100}
        self.replay_all([update])
        return update

    def replay_all(self, updates):
        for update in updates:
            if update:
                self.boost = float(update["boost"])
                self.learned.append(self.boost)
                self.updates += 1


def smoke() -> ExperimentConfig:
    return load_config(ExperimentConfig, SMOKE, {"evolution": {"max_generations": 4}})


def test_a_grammar_of_ones_own_learns_after_every_generation_and_resumes_exactly():
    config = smoke()
    spec = evolve_specs(config)[0]
    assert isinstance(FavouriteFirst(), LearningGrammar)
    assert not isinstance(ContextFreeGrammar(), LearningGrammar)

    def operators(grammar, generations):
        ops = Operators.chosen(grammar, config.evolution, config.gp)
        return dataclasses.replace(
            ops, evo=dataclasses.replace(ops.evo, max_generations=generations)
        )

    whole, memory = FavouriteFirst(), RunMemory()
    outcome = run_evolution(
        spec, run_evaluator(config, InlineExecutor(), spec), operators(whole, 4), [memory]
    )
    records = memory.generations(spec.key)
    assert len(whole.learned) == len(records) == outcome.last_generation + 1
    assert [r.extra["favourite_first"]["boost"] for r in records] == whole.learned
    assert whole.learned == sorted(whole.learned) and whole.learned[-1] > 1.0

    # the same run stopped after generation 1 and resumed with a fresh grammar
    first, resumed = FavouriteFirst(), RunMemory()
    run_evolution(
        spec, run_evaluator(config, InlineExecutor(), spec), operators(first, 1), [resumed]
    )
    again = FavouriteFirst()
    finished = run_evolution(
        spec,
        run_evaluator(config, InlineExecutor(), spec),
        operators(again, 4),
        [resumed],
        history=resumed,
    )
    assert again.learned == whole.learned
    assert finished.best_xml == outcome.best_xml
    assert resumed.individuals(spec.key) == memory.individuals(spec.key)


class FavouriteArm(FavouriteFirst):
    """FavouriteFirst as an arm of the sweep: its probabilities (for the likelihood
    diagnostics) and how far it moved (the boost)."""

    def __init__(self, rules) -> None:
        super().__init__()
        self.rules = rules

    def mass(self, lhs, context, expression, subset) -> float:
        alts = self.rules.alternatives(lhs, expression)
        weight = {a: (self.boost if i == 0 else 1.0) for i, a in enumerate(alts)}
        return sum(weight[a] for a in subset) / sum(weight.values())

    def drift(self):
        return {"updates": self.updates, "boost": self.boost}


def test_the_arms_are_the_configs_and_keep_their_run_keys():
    from snakebot.config import ARMS
    from snakebot.experiments.adapt import ARM_KINDS, arm_key

    assert tuple(ARM_KINDS) == ARMS
    assert [arm_key(arm) for arm in ARMS] == ["G", "Gstar", "Gstarplus"]


def test_a_new_arm_gets_its_diagnostics_without_any_report_code(smoke_adapt, tmp_path, monkeypatch):
    """An arm added beside G, G* and G*+ (its kind registered, as docs/architecture.md
    says) and run into a sweep's store gets every mechanism diagnostic: its learning
    replayed through the LearningGrammar protocol, generation by generation."""
    import shutil

    from snakebot.experiments import adapt
    from snakebot.experiments.runner import run_experiment
    from snakebot.report.mechanism import drift_table, mechanism, mechanism_table
    from snakebot.store.directory import ExperimentDir

    monkeypatch.setitem(
        adapt.ARM_KINDS,
        "G*fav",
        adapt.ArmKind(lambda rules, _gstar, _adaptation: FavouriteArm(rules)),
    )
    copy = tmp_path / "adapt"
    shutil.copytree(smoke_adapt, copy)
    damage = adapt.started_damage(copy)
    assert damage
    level = next(iter(damage))
    with ExperimentDir.open(copy, readonly=False) as exp:
        config = exp.config()
        snapshot = adapt.HealthySnapshot.stored(
            {key: exp.store.meta(key) for key in adapt.SNAPSHOT_KEYS}
        )
        assert snapshot is not None
        rules = snapshot.grammar().rules
        first = adapt.adapt_specs(config, {level: damage[level]}, snapshot)[0]
        spec = dataclasses.replace(
            first,
            key=f"d{level}-{adapt.arm_key('G*fav')}-run-00",
            arm="G*fav",
            ordinal=len(exp.store.runs()),
        )

        def operators_for(spec):
            grammar = adapt.arm_grammar(spec.arm, rules, snapshot.grammar(rules), config.adaptation)
            return Operators.chosen(
                grammar, adapt.adaptation_settings(config), config.gp, adapt.INITIALIZATION_KEY
            )

        run_experiment(exp, config, [spec], InlineExecutor(), operators_for)
        boosts = [r.extra["favourite_first"]["boost"] for r in exp.store.generations(spec.key)]
        diagnostics = mechanism(exp)

    ours = diagnostics[level]["G*fav"]
    assert ours["runs"] == 1 and set(diagnostics[level]) >= {"G", "G*", "G*fav"}
    # replayed: after each generation the grammar is where the run's records say
    assert [d["boost"] for d in ours["online"]["drift"]] == boosts and boosts[-1] > 1.0
    # and its choices were weighed with the boost of their time (G's weights give 0)
    made = ours["likelihood"]["init"]
    assert made["choices"] > 0 and made["mean"] == 0.0  # generation 0: boost 1, as G
    assert ours["likelihood"]["mutation"]["choices"] == 0 or (
        ours["likelihood"]["mutation"]["mean"] != 0.0
    )
    assert "G*fav" in [row[1] for row in mechanism_table(diagnostics).rows]
    drift = drift_table(diagnostics)
    assert drift is not None and "G*fav" in [row[1] for row in drift.rows]
