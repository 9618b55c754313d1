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
    outcome = run_evolution(spec, run_evaluator(config, InlineExecutor(), spec),
                            operators(whole, 4), [memory])  # fmt: skip
    records = memory.generations(spec.key)
    assert len(whole.learned) == len(records) == outcome.last_generation + 1
    assert [r.extra["favourite_first"]["boost"] for r in records] == whole.learned
    assert whole.learned == sorted(whole.learned) and whole.learned[-1] > 1.0

    # the same run stopped after generation 1 and resumed with a fresh grammar
    first, resumed = FavouriteFirst(), RunMemory()
    run_evolution(spec, run_evaluator(config, InlineExecutor(), spec), operators(first, 1),
                  [resumed])  # fmt: skip
    again = FavouriteFirst()
    finished = run_evolution(spec, run_evaluator(config, InlineExecutor(), spec),
                             operators(again, 4), [resumed], history=resumed)  # fmt: skip
    assert again.learned == whole.learned
    assert finished.best_xml == outcome.best_xml
    assert resumed.individuals(spec.key) == memory.individuals(spec.key)
