"""The learned grammar G*: ARVs and PDs (Fig. 7), GetProduction, fallbacks, files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import chisquare

from snakebot.config import TreeLimits
from snakebot.errors import ConfigError
from snakebot.gp import (
    genotype_from_sexprs,
    mutate,
    random_genotype,
)
from snakebot.grammar import Grammar, default_rules, load_learned_grammar, save_grammar
from snakebot.grammar.compare import compare
from snakebot.grammar.files import to_csv, to_json
from snakebot.grammar.learned import LearnedGrammar, context_key, distance_from_uniform

# In context "9.1" (just after the constant 3.1416) the STM alternatives 2.1-2.5
# are applied 19, 0, 4, 24 and 9 times: Fig. 7's example.
TAILS = ["(sin time)"] * 19 + ["time"] * 4 + ["0.5"] * 24 + ["1.5708"] * 9
FIG7 = [
    (genotype_from_sexprs(f"(+ 3.1416 {tail})", "time"), 10.0 + i) for i, tail in enumerate(TAILS)
]


def stm_row(grammar: LearnedGrammar, context: tuple[str, ...]) -> list[float]:
    row = grammar.arv("horizontal", context, "STM")
    assert row is not None
    return [row[r] for r in ("2.1", "2.2", "2.3", "2.4", "2.5")]


def test_fig7_arv_and_pd():
    g = LearnedGrammar.learn(FIG7)
    assert isinstance(g, Grammar) and g.name == "G*"
    assert stm_row(g, ("9.1",)) == [19, 0, 4, 24, 9]
    pd = g.distribution("horizontal", ("9.1",), "STM")
    assert [round(pd[r], 2) for r in ("2.1", "2.2", "2.3", "2.4", "2.5")] == [
        0.34,
        0.00,
        0.07,
        0.43,
        0.16,
    ]
    assert sum(pd.values()) == pytest.approx(1.0)
    # the other contexts of these derivations
    assert stm_row(g, ("1",)) == [0, 56, 0, 0, 0]
    assert stm_row(g, ("6.1",)) == [0, 0, 0, 0, 56]
    assert g.arv("horizontal", ("2.5",), "CONST_PI") == {"9.1": 56, "9.2": 9}
    assert g.arv("horizontal", ("5",), "OP2") == {"6.1": 56, "6.2": 0, "6.3": 0, "6.4": 0}
    assert g.arv("horizontal", ("3",), "OP1")["4.1"] == 19
    assert g.arv("vertical", ("2.3",), "VAR") == {"7.1": 56, "7.2": 0, "7.3": 0}
    assert g.arv("horizontal", ("2.3",), "VAR") == {"7.1": 19 + 4, "7.2": 0}


def test_entries_only_for_rules_with_alternatives_and_list_zeros():
    g = LearnedGrammar.learn(FIG7)
    entries = g.entries()
    assert {e.lhs for e in entries} == {"STM", "OP1", "OP2", "VAR", "CONST_PI"}
    nine_one = [e for e in entries if e.context == ("9.1",) and e.lhs == "STM"]
    assert [(e.rule_id, e.rhs, e.arv) for e in nine_one] == [
        ("2.1", ("STM1",), 19),
        ("2.2", ("STM2",), 0),
        ("2.3", ("VAR",), 4),
        ("2.4", ("CONST_x10",), 24),
        ("2.5", ("CONST_PI",), 9),
    ]
    # every learned (expression, context, LHS) lists all of its alternatives
    for expression, context, lhs in g.keys():
        n = len(default_rules().alternatives(lhs, expression))
        rows = [
            e for e in entries if (e.expression, e.context, e.lhs) == (expression, context, lhs)
        ]
        assert len(rows) == n
        assert sum(e.pd for e in rows) == pytest.approx(1.0)


def test_context_depths_and_padding():
    assert context_key(["1", "2.2"], 0) == ()
    assert context_key([], 2) == ("^", "^")
    assert context_key(["1"], 3) == ("^", "^", "1")
    assert context_key(["1", "2.2", "5", "6.1"], 2) == ("5", "6.1")
    g2 = LearnedGrammar.learn(FIG7, context_depth=2)
    assert stm_row(g2, ("^", "1")) == [0, 56, 0, 0, 0]
    assert stm_row(g2, ("2.5", "9.1")) == [19, 0, 4, 24, 9]
    g0 = LearnedGrammar.learn(FIG7, context_depth=0)
    # context-free: all STM applications of the horizontal expressions
    assert stm_row(g0, ()) == [19, 56, 19 + 4, 24, 56 + 9]
    assert g0.keys()[0] == ("horizontal", (), "STM")


def test_fitness_reward_and_smoothing():
    programs = [
        (genotype_from_sexprs("time", "time"), 3.0),
        (genotype_from_sexprs("segment_id", "time"), 1.5),
    ]
    g = LearnedGrammar.learn(programs, reward="fitness")
    assert g.arv("horizontal", ("2.3",), "VAR") == {"7.1": 3.0, "7.2": 1.5}
    assert g.distribution("horizontal", ("2.3",), "VAR") == {"7.1": 2 / 3, "7.2": 1 / 3}
    s = LearnedGrammar.learn(programs, smoothing=1.0)
    assert s.arv("vertical", ("2.3",), "VAR") == {"7.1": 2, "7.2": 0, "7.3": 0}
    assert s.distribution("vertical", ("2.3",), "VAR") == pytest.approx(
        {"7.1": 3 / 5, "7.2": 1 / 5, "7.3": 1 / 5}
    )
    with pytest.raises(ConfigError, match="fitness reward needs finite fitness values >= 0"):
        LearnedGrammar.learn([(genotype_from_sexprs("time", "time"), -1.0)], reward="fitness")
    for bad in (
        dict(context_depth=-1),
        dict(context_depth=99),
        dict(reward="x"),
        dict(smoothing=-0.5),
    ):
        with pytest.raises(ConfigError):
            LearnedGrammar.learn(programs, **bad)
    with pytest.raises(ConfigError, match="no programs"):
        LearnedGrammar.learn([])


def test_get_production_frequencies_match_pd():
    g = LearnedGrammar.learn(FIG7)
    rng = np.random.default_rng(2024)
    order = ["2.1", "2.2", "2.3", "2.4", "2.5"]
    counts = dict.fromkeys(order, 0)
    rhs_of = {a.rhs: a.rule_id for a in default_rules().alternatives("STM", "horizontal")}
    n = 20000
    context = ("1", "2.2", "5", "6.1", "2.5", "9.1")  # the derivation prefix; K=1 reads "9.1"
    for _ in range(n):
        counts[rhs_of[g.get_production(context, "STM", "horizontal", rng)]] += 1
    assert counts["2.2"] == 0  # probability 0: never drawn
    observed = [counts[r] for r in order if r != "2.2"]
    expected = [n * x / 56 for x in (19, 4, 24, 9)]
    assert chisquare(observed, expected).pvalue > 0.01
    assert g.fallbacks == {"unseen_context": 0, "zero_mass": 0, "uniform": 0}
    assert g.choices == n


def test_fallbacks_are_counted():
    g = LearnedGrammar.learn(FIG7)
    rng = np.random.default_rng(0)
    # context "4.2" (after cos) never occurs: context-free distribution of STM
    cf = g.context_free_distribution("horizontal", "STM")
    assert cf["2.2"] == pytest.approx(56 / (19 + 56 + 23 + 24 + 65))
    seen = {g.choose("STM", ("4.2",), "horizontal", rng).rule_id for _ in range(300)}
    assert g.fallbacks["unseen_context"] == 300 and seen == {"2.1", "2.2", "2.3", "2.4", "2.5"}
    # context "1" learned only STM2; restricted to terminals it has no mass -> context-free
    alts = default_rules().alternatives("STM", "horizontal")
    terminals = tuple(a for a in alts if a.rule_id in ("2.3", "2.4", "2.5"))
    picks = {g.choose("STM", ("1",), "horizontal", rng, terminals).rule_id for _ in range(200)}
    assert picks == {"2.3", "2.4", "2.5"} and g.fallbacks["zero_mass"] == 200
    # vertical CONST_PI never learned at all: uniform
    assert g.effective_distribution("vertical", ("2.5",), "CONST_PI") == (
        {"9.1": 0.5, "9.2": 0.5},
        "uniform",
    )
    g.choose("CONST_PI", ("2.5",), "vertical", rng)
    assert g.fallbacks["uniform"] == 1 and g.fallbacks["unseen_context"] == 301
    # restricted to an alternative with no mass anywhere: uniform over the allowed
    stm2 = tuple(a for a in alts if a.rule_id in ("2.2", "2.3"))
    g.reset_counters()
    only_var = g.choose("STM", ("6.1",), "horizontal", rng, (stm2[1],))
    assert only_var.rule_id == "2.3" and g.choices == 0  # a single allowed: no choice made
    assert g.fallbacks == {"unseen_context": 0, "zero_mass": 0, "uniform": 0}


class Recorder:
    """A grammar that delegates to another and records each choice it makes."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.name = inner.name
        self.rules = inner.rules
        self.fallbacks = inner.fallbacks
        self.made: list[tuple[str, str, tuple[str, ...], str]] = []

    def alternatives(self, lhs, expression):
        return self.inner.alternatives(lhs, expression)

    def mass(self, lhs, context, expression, subset):
        return self.inner.mass(lhs, context, expression, subset)

    def choose(self, lhs, context, expression, rng, allowed=None):
        alt = self.inner.choose(lhs, context, expression, rng, allowed)
        self.made.append((expression, lhs, context, alt.rule_id))
        return alt


def positive(g: LearnedGrammar, made) -> bool:
    """Every choice made had PD > 0 in the distribution G* uses for its context: the
    context's own when learned, else (a context no program reached) the context-free one."""
    for expression, lhs, context, rule_id in made:
        pd, level = g.effective_distribution(expression, context, lhs)
        if level == "uniform" or pd[rule_id] <= 0:
            return False
    return True


def test_mutation_under_gstar_uses_only_positive_rules():
    g = LearnedGrammar.learn(FIG7)
    recorder = Recorder(g)
    rng = np.random.default_rng(7)
    changed = 0
    for parent, _fitness in FIG7[::5]:
        for _ in range(20):
            child = mutate(parent, recorder, rng, TreeLimits())
            changed += child != parent
    assert changed > 50 and len(recorder.made) > 100
    assert positive(g, recorder.made)
    assert g.fallbacks["zero_mass"] == 0 and g.fallbacks["uniform"] == 0
    learned = [m for m in recorder.made if g.arv(m[0], context_key(m[2], 1), m[1]) is not None]
    assert len(learned) > 100  # most choices were made in learned contexts
    # the same mutations under G soon choose rules of probability 0 (e.g. STM2 after 9.1)
    from snakebot.grammar import context_free_grammar

    uniform = Recorder(context_free_grammar())
    for _ in range(100):
        mutate(FIG7[0][0], uniform, rng)
    assert not positive(g, uniform.made)


def test_generation_uses_gstar():
    g = LearnedGrammar.learn(FIG7)
    recorder = Recorder(g)
    limits = TreeLimits()
    rng = np.random.default_rng(1)
    for _ in range(30):
        x = random_genotype(recorder, rng, limits)
        x.check()
        assert max(x.sizes()) <= limits.max_size and max(x.depths()) <= limits.max_depth
        # every learned program starts (+ 3.1416 ...) or, after 9.2, (+ 1.5708 ...)
        assert x.horizontal_sexpr().startswith(("(+ 3.1416 ", "(+ 1.5708 "))
        assert x.vertical_sexpr() == "time"
    assert positive(g, recorder.made)
    assert g.fallbacks["zero_mass"] == 0 and g.fallbacks["uniform"] == 0


def test_save_load_reproducible(tmp_path):
    a = LearnedGrammar.learn(FIG7, reward="fitness", smoothing=0.5, source="exp")
    b = LearnedGrammar.learn(FIG7, reward="fitness", smoothing=0.5, source="exp")
    assert to_json(a) == to_json(b) and to_csv(a) == to_csv(b)
    save_grammar(a, tmp_path / "g.json", tmp_path / "g.csv")
    loaded = load_learned_grammar(tmp_path / "g.json")
    assert to_json(loaded) == (tmp_path / "g.json").read_text()
    assert to_csv(loaded) == (tmp_path / "g.csv").read_text()
    data = json.loads((tmp_path / "g.json").read_text())
    assert data["context_depth"] == 1 and data["reward"] == "fitness"
    assert data["smoothing"] == 0.5 and data["source"] == "exp" and data["version"] == 1
    assert len(data["programs"]) == 56 and data["programs"][0]["fitness"] == 10.0
    assert data["programs"][0]["horizontal"] == "(+ 3.1416 (sin time))"
    row = next(e for e in data["entries"] if e["context"] == ["9.1"] and e["rule"] == "2.2")
    # fitness reward: the 56 programs' fitness values 10..65 add up to 2100
    assert row == {
        "expression": "horizontal",
        "context": ["9.1"],
        "lhs": "STM",
        "rule": "2.2",
        "rhs": "STM2",
        "arv": 0,
        "pd": round(0.5 / (2100 + 5 * 0.5), 6),
    }
    stm1 = next(e for e in data["entries"] if e["context"] == ["9.1"] and e["rule"] == "2.1")
    assert stm1["arv"] == sum(range(10, 29))  # the 19 (sin time) programs: fitness 10..28
    csv_lines = (tmp_path / "g.csv").read_text().splitlines()
    assert csv_lines[0] == "expression,context,lhs,rule,rhs,arv,pd"
    r1 = np.random.default_rng(3)
    r2 = np.random.default_rng(3)
    assert [random_genotype(a, r1) for _ in range(5)] == [
        random_genotype(loaded, r2) for _ in range(5)
    ]


def test_load_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such learned grammar file"):
        load_learned_grammar(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(ConfigError, match="not JSON"):
        load_learned_grammar(bad)
    bad.write_text('{"format": "other"}')
    with pytest.raises(ConfigError, match="not a learned grammar"):
        load_learned_grammar(bad)
    data = json.loads(to_json(LearnedGrammar.learn(FIG7)))
    data["entries"][0]["rule"] = "4.1"
    bad.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match="not an alternative of STM"):
        load_learned_grammar(bad)


def test_most_biased_and_compare():
    g = LearnedGrammar.learn(FIG7)
    ranked = g.most_biased()
    # OP1 after rule 3 was always sin: a 6-way choice made one way, TV = 5/6
    assert ranked[0] == (("horizontal", ("3",), "OP1"), pytest.approx(5 / 6))
    assert ranked[1][1] == pytest.approx(0.8)  # 5-way choices made one way
    pd = g.distribution("horizontal", ("9.1",), "STM")
    tv = distance_from_uniform(pd)
    assert tv == pytest.approx(0.5 * sum(abs(p - 0.2) for p in pd.values()))
    assert (("horizontal", ("9.1",), "STM"), tv) in ranked
    assert [d for _k, d in ranked] == sorted((d for _k, d in ranked), reverse=True)
    assert len(g.most_biased(3)) == 3
    same = compare(g, LearnedGrammar.learn(FIG7))
    assert all(c.distance == 0 for c in same)
    smooth = LearnedGrammar.learn(FIG7, smoothing=1.0)
    diff = compare(g, smooth)
    assert diff[0].distance > 0
    assert [c.distance for c in diff] == sorted((c.distance for c in diff), reverse=True)
    row = next(c for c in diff if c.key == ("horizontal", ("9.1",), "STM"))
    assert row.second["2.2"] == pytest.approx(1 / 61)
    assert row.distance == pytest.approx(
        0.5 * sum(abs(row.first[r] - row.second[r]) for r in row.first)
    )
    with pytest.raises(ConfigError, match="context depth 1 and 2"):
        compare(g, LearnedGrammar.learn(FIG7, context_depth=2))
