"""G*+: G* learned online, P <- (1 - rate) P + rate P_generation, replayable exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from snakebot.config import TreeLimits
from snakebot.errors import StoreError
from snakebot.gp import genotype_from_sexprs, grammar_population, mutate
from snakebot.grammar import Grammar, counting, usage
from snakebot.grammar.learned import LearnedGrammar
from snakebot.grammar.online import OnlineGrammar, online_grammar

# G* learned from two programs: after the constant 3.1416 (context 9.1) STM was
# (sin time) once and 0.5 once.
GSTAR = LearnedGrammar.learn(
    [
        (genotype_from_sexprs("(+ 3.1416 (sin time))", "time"), 10.0),
        (genotype_from_sexprs("(+ 3.1416 0.5)", "time"), 20.0),
    ]
)
STM = ("2.1", "2.2", "2.3", "2.4", "2.5")
BEST = genotype_from_sexprs("(+ 3.1416 time)", "time")  # 2.3 after 9.1
OTHER = genotype_from_sexprs("(* time 0.5)", "time")  # never after 9.1; STM after 6.3 (*)


def stm(grammar: LearnedGrammar, context: tuple[str, ...] = ("9.1",)) -> list[float]:
    pd = grammar.distribution("horizontal", context, "STM")
    assert pd is not None
    return [pd[r] for r in STM]


def test_it_is_a_grammar_that_starts_as_gstar():
    online = OnlineGrammar(GSTAR, programs=1, rate=0.1)
    assert isinstance(online, Grammar) and online.name == "G*+"
    assert stm(online) == stm(GSTAR) == [0.5, 0.0, 0.0, 0.5, 0.0]
    # Before any update it draws exactly as G* does: the same trees from the same stream.
    limits = TreeLimits()
    ours = grammar_population(online, np.random.default_rng(5), 12, limits)
    theirs = grammar_population(GSTAR, np.random.default_rng(5), 12, limits)
    assert [g.key() for g in ours] == [g.key() for g in theirs]


def test_one_update_moves_visited_contexts_by_the_rate():
    online = OnlineGrammar(GSTAR, programs=1, rate=0.1)
    update = online.learn_generation([(BEST, 30.0), (OTHER, 5.0)])  # only the best is read
    assert update["programs"] == 1
    assert stm(online) == pytest.approx([0.45, 0.0, 0.1, 0.45, 0.0])
    # G*'s own table is untouched; so is a context the program did not visit.
    assert stm(GSTAR) == [0.5, 0.0, 0.0, 0.5, 0.0]
    visited = {(e, tuple(c), lhs) for e, c, lhs, _ in update["rows"]}
    assert ("horizontal", ("9.1",), "STM") in visited
    assert ("horizontal", ("6.3",), "STM") not in visited  # OTHER's
    assert online.distribution("horizontal", ("6.3",), "STM") is None
    json.dumps(update)  # a generation record holds it


def test_repeated_updates_converge_geometrically():
    rate = 0.25
    online = OnlineGrammar(GSTAR, programs=1, rate=rate)
    for _ in range(3):
        online.learn_generation([(BEST, 30.0)])
    kept = (1 - rate) ** 3
    assert stm(online) == pytest.approx([0.5 * kept, 0.0, 1 - kept, 0.5 * kept, 0.0])
    assert online.updates == 3


def test_a_context_gstar_never_learned_starts_from_its_fallback():
    online = OnlineGrammar(GSTAR, programs=1, rate=0.5)
    context = ("6.3",)  # after *: never in G*'s programs
    start, level = GSTAR.effective_distribution("horizontal", context, "STM")
    assert level == "context_free"
    online.learn_generation([(OTHER, 1.0)])
    moved = online.distribution("horizontal", context, "STM")
    target = {r: 1.0 if r == "2.3" else 0.0 for r in STM}  # time is 2.3
    assert moved == pytest.approx({r: 0.5 * start[r] + 0.5 * target[r] for r in STM})
    assert online.drift()["moved"] >= 1 and online.drift()["max_tv"] > 0


def test_the_n_best_distinct_programs_are_read():
    online = OnlineGrammar(GSTAR, programs=2, rate=1.0)
    update = online.learn_generation([(BEST, 30.0), (BEST.copy(), 30.0), (OTHER, 5.0)])
    assert update["programs"] == 2  # the copy of BEST is not a second program
    # rate 1: the generation's distribution itself; context 9.1 seen once (BEST)
    assert stm(online) == [0.0, 0.0, 1.0, 0.0, 0.0]


def test_the_fitness_reward_and_smoothing_are_gstars():
    gstar = LearnedGrammar.learn([(BEST, 10.0), (OTHER, 30.0)], reward="fitness", smoothing=1.0)
    online = OnlineGrammar(gstar, programs=2, rate=1.0)
    online.learn_generation([(genotype_from_sexprs("(+ 3.1416 0.5)", "time"), 3.0), (BEST, 1.0)])
    # (ARV + A) / sum: 2.3 got reward 1, 2.4 reward 3, smoothing 1 each
    assert stm(online) == pytest.approx([1 / 9, 1 / 9, 2 / 9, 4 / 9, 1 / 9])


def test_rate_zero_is_gstar_for_ever():
    online = OnlineGrammar(GSTAR, programs=3, rate=0.0)
    assert online.learn_generation([(BEST, 30.0)])["rows"] == []
    assert stm(online) == stm(GSTAR) and online.drift()["moved"] == 0


def test_replay_restores_the_table_exactly():
    live = OnlineGrammar(GSTAR, programs=2, rate=0.3)
    updates = [
        live.learn_generation([(BEST, 3.0), (OTHER, 2.0)]),
        live.learn_generation([(OTHER, 9.0)]),
    ]
    stored = [json.loads(json.dumps(u)) for u in updates]  # through the store's JSON
    again = online_grammar(GSTAR, 2, 0.3, stored)
    assert again.keys() == live.keys()
    for key in live.keys():
        assert again.distribution(*key) == live.distribution(*key)  # bit for bit
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    limits = TreeLimits()
    a = [mutate(BEST, live, rng_a, limits).key() for _ in range(20)]
    b = [mutate(BEST, again, rng_b, limits).key() for _ in range(20)]
    assert a == b


def test_a_stored_update_that_does_not_fit_is_a_store_error():
    online = OnlineGrammar(GSTAR, programs=1, rate=0.5)
    with pytest.raises(StoreError, match="online grammar"):
        online.replay({"rows": [["horizontal", ["9.1"], "STM", {"2.1": 1.0}]]})
    with pytest.raises(StoreError, match="online grammar"):
        online.replay({"rows": [["sideways", ["9.1"], "STM", {}]]})
    assert online.updates == 0 and stm(online) == stm(GSTAR)


def test_counting_copies_keep_their_own_counters_and_see_later_updates_apart():
    online = OnlineGrammar(GSTAR, programs=1, rate=1.0)
    before = counting(online)
    online.learn_generation([(BEST, 30.0)])
    after = counting(online)
    assert stm(before) == stm(GSTAR) and stm(after) == [0.0, 0.0, 1.0, 0.0, 0.0]
    rng = np.random.default_rng(0)
    mutate(BEST, after, rng, TreeLimits())
    assert usage(after)["choices"] > 0 and usage(online)["choices"] == 0


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="rate"):
        OnlineGrammar(GSTAR, programs=1, rate=1.5)
    with pytest.raises(ValueError, match="programs"):
        OnlineGrammar(GSTAR, programs=0, rate=0.1)
