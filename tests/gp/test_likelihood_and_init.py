"""The log-likelihood ratio of rule choices, and the initial population drawn from a grammar."""

from __future__ import annotations

import math

import numpy as np

from snakebot.config import TreeLimits
from snakebot.gp import genotype_from_sexprs, grammar_population, ramped_population
from snakebot.gp.likelihood import choice_log_ratios
from snakebot.grammar import LearnedGrammar, context_free_grammar

G = context_free_grammar()


def hand_built() -> LearnedGrammar:
    """STM of the horizontal expression: 2.1 (STM1) with 1, 2.3 (VAR) with 3; nothing else
    learned, so every other choice falls back to uniform (G's probabilities)."""
    return LearnedGrammar({("horizontal", (), "STM"): {"2.1": 1, "2.3": 3}}, context_depth=0)


def learned_from_programs() -> LearnedGrammar:
    programs = [
        (genotype_from_sexprs("(* 0.5 (sin (+ (* 0.7 segment_id) time)))", "(* 0.5 ADF)"), 10.0),
        (genotype_from_sexprs("(sin (+ time 1.5708))", "(cos segment_id)"), 5.0),
    ]
    return LearnedGrammar.learn(programs, context_depth=1)


def test_identical_grammars_give_a_ratio_of_zero():
    genotype = genotype_from_sexprs("(* 0.5 (sin (+ (* 0.7 segment_id) time)))", "(* 0.5 ADF)")
    learned = learned_from_programs()
    for grammar in (G, learned, hand_built()):
        for e in ("horizontal", "vertical"):
            ratios = choice_log_ratios(genotype.tree(e), e, grammar, grammar)
            assert ratios and all(r == 0.0 for r in ratios)


def test_a_hand_built_pair_gives_the_known_ratio():
    gstar = hand_built()
    tree = genotype_from_sexprs("(sin time)", "time").horizontal
    # derivation 1, 2.1, 3, 4.1, 2.3, 7.1: choices 2.1 (STM, 5 alternatives), 4.1 (OP1,
    # uniform in both), 2.3 (STM), 7.1 (VAR, uniform in both)
    ratios = choice_log_ratios(tree, "horizontal", gstar, G)
    assert np.allclose(
        ratios, [math.log(0.25 / 0.2), 0.0, math.log(0.75 / 0.2), 0.0], rtol=0, atol=1e-12
    )
    assert math.isclose(sum(ratios), math.log(1.25) + math.log(3.75), abs_tol=1e-12)
    # the subtree at preorder node 4 (STM -> VAR): its choices alone, with its context
    assert np.allclose(choice_log_ratios(tree, "horizontal", gstar, G, 4), [math.log(3.75), 0.0])
    # the other way round the signs flip; a choice G* forbids is -inf
    assert np.allclose(choice_log_ratios(tree, "horizontal", G, gstar), [-r for r in ratios])
    forbidden = genotype_from_sexprs("(+ time time)", "time").horizontal
    assert choice_log_ratios(forbidden, "horizontal", gstar, G)[0] == -math.inf


def stm_choices(genotypes, expression):
    """(statements above, rule id) of every STM choice of the trees."""
    out = []
    for g in genotypes:
        tree = g.tree(expression)
        above = tree.statements_above()
        for node, n_above in zip(tree.nodes(), above, strict=True):
            if node.alt.lhs == "STM":
                out.append((n_above, node.alt.rule_id))
    return out


def test_the_grammar_drawn_population_honours_a_learned_stop_probability():
    # STM: stop (2.3, VAR) with probability 0.7, recurse (2.1, STM1) with 0.3
    gstar = LearnedGrammar({("horizontal", (), "STM"): {"2.1": 3, "2.3": 7}}, context_depth=0)
    limits = TreeLimits(max_depth=8, max_size=60, init_min_depth=2, init_max_depth=6)
    rng = np.random.default_rng(np.random.SeedSequence(2107))
    n = 3000
    population = grammar_population(gstar, rng, n, limits)
    choices = stm_choices(population, "horizontal")
    # Below four statements above, the depth cap (6) allows both alternatives and the
    # size budget cannot bind (a chain of sin is 1 symbol a level): the choice is G*'s.
    free = [rule for above, rule in choices if above <= 4]
    stops = sum(rule == "2.3" for rule in free)
    share = stops / len(free)
    sigma = math.sqrt(0.7 * 0.3 / len(free))
    assert abs(share - 0.7) < 4 * sigma, (share, len(free))
    assert {rule for _, rule in choices} == {"2.1", "2.3"}  # nothing G* forbids
    roots = [rule for above, rule in choices if above == 0]
    assert len(roots) == n
    assert abs(sum(r == "2.3" for r in roots) / n - 0.7) < 4 * math.sqrt(0.21 / n)
    # every tree within the depth cap, none forced deeper than the grammar wants
    assert all(g.horizontal.depth <= limits.init_max_depth for g in population)
    # ramped half-and-half overrides it: its full half recurses wherever it can
    ramped = ramped_population(gstar, np.random.default_rng(1), 400, limits)
    ramped_roots = [r for a, r in stm_choices(ramped, "horizontal") if a == 0]
    assert sum(r == "2.3" for r in ramped_roots) / len(ramped_roots) < 0.55


def test_the_grammar_drawn_population_is_reproducible_and_within_limits():
    limits = TreeLimits(max_depth=5, max_size=12, init_min_depth=2, init_max_depth=4)
    a = grammar_population(G, np.random.default_rng(5), 50, limits)
    b = grammar_population(G, np.random.default_rng(5), 50, limits)
    assert [g.key() for g in a] == [g.key() for g in b]
    for g in a:
        for e in ("horizontal", "vertical"):
            assert g.tree(e).depth <= limits.init_max_depth
            assert g.tree(e).size <= limits.max_size
