"""The packaged BNF of Fig. 4 and the context-free grammar G."""

from __future__ import annotations

import numpy as np
import pytest

from snakebot.errors import ConfigError
from snakebot.grammar import (
    ContextFreeGrammar,
    Grammar,
    context_free_grammar,
    default_rules,
    parse_bnf,
)


def ids(lhs: str, expression: str) -> list[str]:
    return [a.rule_id for a in default_rules().alternatives(lhs, expression)]


def test_rule_ids_match_fig4():
    r = default_rules()
    assert r.start == "GP"
    assert ids("GP", "horizontal") == ["1"]
    assert ids("STM", "horizontal") == ["2.1", "2.2", "2.3", "2.4", "2.5"]
    assert [a.rhs for a in r.alternatives("STM", "vertical")] == [
        ("STM1",),
        ("STM2",),
        ("VAR",),
        ("CONST_x10",),
        ("CONST_PI",),
    ]
    assert r.rule("3").rhs == ("OP1", "STM")
    assert [a.rhs[0] for a in r.alternatives("OP1", "horizontal")] == [
        "sin",
        "cos",
        "nop",
        "-",
        "sqr",
        "sqrt",
    ]
    assert ids("OP1", "horizontal") == ["4.1", "4.2", "4.3", "4.4", "4.5", "4.6"]
    assert r.rule("5").rhs == ("OP2", "STM", "STM")
    assert [a.rhs[0] for a in r.alternatives("OP2", "vertical")] == ["+", "-", "*", "/"]
    assert r.int_range(r.rule("8")) == (0, 20)
    assert [a.rhs for a in r.alternatives("CONST_PI", "horizontal")] == [("3.1416",), ("1.5708",)]


def test_adf_only_in_vertical_grammar():
    assert ids("VAR", "horizontal") == ["7.1", "7.2"]
    assert ids("VAR", "vertical") == ["7.1", "7.2", "7.3"]
    assert default_rules().rule("7.3").rhs == ("ADF",)


def test_rules_with_alternatives():
    r = default_rules()
    assert r.choice_lhs("horizontal") == ("STM", "OP1", "OP2", "VAR", "CONST_PI")
    assert r.choice_lhs("vertical") == ("STM", "OP1", "OP2", "VAR", "CONST_PI")


def test_structure_minima():
    r = default_rules()
    assert r.min_size("GP", "horizontal") == 1
    assert r.min_depth("GP", "horizontal") == 1
    assert r.alt_min_size(r.rule("2.2"), "horizontal") == 3
    assert r.alt_min_size(r.rule("2.1"), "horizontal") == 2
    assert r.alt_min_depth(r.rule("2.2"), "horizontal") == 1
    assert r.alt_min_depth(r.rule("2.3"), "horizontal") == 0
    assert r.is_recursive(r.rule("2.1"), "vertical")
    assert not r.is_recursive(r.rule("2.4"), "vertical")


def test_bad_bnf_is_a_config_error():
    with pytest.raises(ConfigError, match="number 2 but the rule has 3"):
        parse_bnf("(1) GP ::= STM\n(2.1-2.2) STM ::= a | b | c\n")
    with pytest.raises(ConfigError, match="expected"):
        parse_bnf("GP -> STM\n")
    with pytest.raises(ConfigError, match="cannot derive"):
        parse_bnf("(1) GP ::= STM\n(2) STM ::= STM1\n(3) STM1 ::= STM\n")


def test_uniform_choice_and_allowed_subset():
    g = context_free_grammar()
    assert isinstance(g, Grammar) and g.name == "G"
    rng = np.random.default_rng(0)
    alts = g.alternatives("STM", "horizontal")
    counts = {a.rule_id: 0 for a in alts}
    for _ in range(5000):
        counts[g.choose("STM", (), "horizontal", rng).rule_id] += 1
    assert all(900 < c < 1100 for c in counts.values()), counts
    subset = (alts[2], alts[4])
    seen = {g.choose("STM", ("1",), "horizontal", rng, subset).rule_id for _ in range(200)}
    assert seen == {"2.3", "2.5"}


def test_same_seed_same_choices():
    g = ContextFreeGrammar()
    a = [g.choose("OP1", (), "vertical", np.random.default_rng(7)).rule_id for _ in range(3)]
    b = [g.choose("OP1", (), "vertical", np.random.default_rng(7)).rule_id for _ in range(3)]
    assert a == b
