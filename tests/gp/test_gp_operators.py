"""Generation, typed crossover and typed mutation (property tests over seeds)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snakebot.config import TreeLimits
from snakebot.errors import ConfigError
from snakebot.gp import (
    FULL,
    GROW,
    Genotype,
    Node,
    check_derivable,
    crossover,
    derive,
    grid_tables,
    mutate,
    parse_sexpr,
    ramped_population,
    random_genotype,
    to_sexpr,
)
from snakebot.grammar import context_free_grammar

G = context_free_grammar()
LIMITS = TreeLimits()
SMALL = TreeLimits(max_depth=5, max_size=12, init_min_depth=2, init_max_depth=4)
seeds = st.integers(0, 2**32 - 1)
limit_sets = st.sampled_from([LIMITS, SMALL, TreeLimits(4, 7, 1, 4)])
PROPERTY = settings(max_examples=60, deadline=None)


def node_ids(*genotypes: Genotype) -> set[int]:
    return {id(n) for g in genotypes for e in ("horizontal", "vertical") for n in g[e].preorder()}


def check_genotype(g: Genotype, limits: TreeLimits) -> None:
    """Every property a genotype made by an operator must have."""
    g.check()  # derivable in its grammar, root GP, k in range
    for expression in ("horizontal", "vertical"):
        tree = g[expression]
        assert tree.size <= limits.max_size and tree.depth <= limits.max_depth
        assert Node.from_derivation(tree.steps(), expression) == tree
        assert parse_sexpr(to_sexpr(tree), expression) == tree
        assert tree.size == len(to_sexpr(tree).replace("(", " ").replace(")", " ").split())
    assert "7.3" not in g.derivation("horizontal")
    assert Genotype.from_xml(g.to_xml()) == g
    assert Genotype.from_xml(g.to_xml()).to_xml() == g.to_xml()
    pitch, yaw = grid_tables(g)
    for table in (pitch, yaw):
        assert table.shape == (180, 14) and table.dtype == np.float64
        assert table.flags.c_contiguous and np.isfinite(table).all()
        assert np.abs(table).max() <= np.pi / 4


@PROPERTY
@given(seed=seeds, limits=limit_sets, method=st.sampled_from([None, GROW, FULL]))
def test_generated_genotypes(seed, limits, method):
    g = random_genotype(G, np.random.default_rng(seed), limits, method=method)
    check_genotype(g, limits)
    assert random_genotype(G, np.random.default_rng(seed), limits, method=method) == g


@PROPERTY
@given(seed=seeds, depth=st.integers(1, 5))
def test_full_reaches_the_depth_everywhere_and_grow_stays_within(seed, depth):
    limits = TreeLimits(max_depth=8, max_size=60, init_min_depth=1, init_max_depth=6)
    rng = np.random.default_rng(seed)
    full = random_genotype(G, rng, limits, depth=depth, method=FULL)
    grow = random_genotype(G, rng, limits, depth=depth, method=GROW)
    for tree in (full.horizontal, full.vertical):
        leaves = [
            a
            for n, a in zip(tree.preorder(), tree.statements_above(), strict=True)
            if n.tag == "STM" and not G.rules.is_recursive(n.alt, "vertical")
        ]
        assert tree.depth == depth and set(leaves) == {depth - 1}
    assert grow.horizontal.depth <= depth and grow.vertical.depth <= depth


def test_generation_never_runs_out_of_terminals():
    # the tightest budgets: size 1 or depth 1 force a single terminal
    for limits in (TreeLimits(1, 60, 1, 1), TreeLimits(8, 1, 1, 8), TreeLimits(2, 2, 1, 2)):
        rng = np.random.default_rng(3)
        for _ in range(200):
            g = random_genotype(G, rng, limits, method=FULL)
            check_genotype(g, limits)
    with pytest.raises(ValueError, match="no GP tree fits"):
        derive(G, "horizontal", np.random.default_rng(0), max_depth=0, max_size=5)


def test_ramped_population_shapes():
    pop = ramped_population(G, np.random.default_rng(11), 100, LIMITS)
    assert len(pop) == 100
    assert len({g.key() for g in pop}) == 100  # small population: duplicates are redrawn
    depths = [max(g.depths()) for g in pop]
    assert min(depths) >= 1 and max(depths) <= LIMITS.init_max_depth
    assert set(depths[1::2]) == {2, 3, 4, 5, 6}  # full trees cover the whole ramp
    assert ramped_population(G, np.random.default_rng(11), 100, LIMITS) == pop
    for g in pop[:20]:
        check_genotype(g, LIMITS)


@PROPERTY
@given(seed=seeds, limits=limit_sets)
def test_crossover(seed, limits):
    rng = np.random.default_rng(seed)
    a, b = random_genotype(G, rng, limits), random_genotype(G, rng, limits)
    keys = a.key(), b.key()
    c, d = crossover(a, b, rng, limits)
    for child in (c, d):
        check_genotype(child, limits)
    assert (a.key(), b.key()) == keys  # parents untouched
    assert not node_ids(a, b) & node_ids(c)
    assert not node_ids(a, b) & node_ids(d)
    assert not node_ids(c) & node_ids(d)
    # one expression is crossed, the other is a copy of the same parent's
    same = [e for e in ("horizontal", "vertical") if c[e] == a[e] and d[e] == b[e]]
    assert same
    # material is conserved: the multiset of symbols is that of the parents
    for e in ("horizontal", "vertical"):
        assert a[e].size + b[e].size == c[e].size + d[e].size
    again = crossover(a, b, np.random.default_rng(seed + 1), limits)
    assert again == crossover(a, b, np.random.default_rng(seed + 1), limits)


def typed_swaps(a: Genotype, b: Genotype, limits: TreeLimits) -> set[tuple[str, str]]:
    """Keys of every offspring pair a typed swap of one expression can make (brute force)."""
    out = set()
    for e in ("horizontal", "vertical"):
        na, nb = a[e].nodes(), b[e].nodes()
        for i in range(1, len(na)):
            for j in range(1, len(nb)):
                if na[i].tag != nb[j].tag:
                    continue
                c = a.replace(e, a[e].replaced(i, nb[j].copy()))
                d = b.replace(e, b[e].replaced(j, na[i].copy()))
                if all(limits.fits(x[e]) for x in (c, d)):
                    out.add((c.key(), d.key()))
    return out


def test_crossover_makes_exactly_the_typed_swaps():
    a = Genotype(parse_sexpr("(sin time)"), parse_sexpr("(+ ADF 1)", "vertical"))
    b = Genotype(parse_sexpr("(* segment_id 2)"), parse_sexpr("(cos 3.1416)", "vertical"))
    allowed = typed_swaps(a, b, LIMITS)
    # an untyped swap such as sin <-> * would give "(* time)": not among them
    assert ("(* time) | (+ ADF 1)", "(sin segment_id 2) | (cos 3.1416)") not in allowed
    assert ("(sin segment_id) | (+ ADF 1)", "(* time 2) | (cos 3.1416)") in allowed
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(400):
        c, d = crossover(a, b, rng, LIMITS)
        check_genotype(c, LIMITS)
        check_genotype(d, LIMITS)
        seen.add((c.key(), d.key()))
    assert seen == allowed


def test_crossover_respects_limits_or_returns_copies():
    a = Genotype(parse_sexpr("(sin (sin (sin (sin 0.5))))"), parse_sexpr("0.5"))
    b = Genotype(
        parse_sexpr("(+ (+ (+ (+ time time) time) time) time)"), parse_sexpr("(+ time time)")
    )
    tight = TreeLimits(max_depth=5, max_size=9, init_min_depth=1, init_max_depth=5)
    allowed = typed_swaps(a, b, tight)
    copies = (a.key(), b.key())
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(300):
        c, d = crossover(a, b, rng, tight, max_tries=1)
        assert not node_ids(a, b) & node_ids(c, d)
        for child in (c, d):
            assert max(child.sizes()) <= 9 and max(child.depths()) <= 5
        seen.add((c.key(), d.key()))
    assert seen <= allowed | {copies}
    assert copies in seen  # some single tries failed and gave the parents back
    assert len(seen) > 3


@PROPERTY
@given(seed=seeds, limits=limit_sets)
def test_mutation(seed, limits):
    rng = np.random.default_rng(seed)
    g = random_genotype(G, rng, limits)
    key = g.key()
    m = mutate(g, G, rng, limits)
    check_genotype(m, limits)
    assert g.key() == key
    assert not node_ids(g) & node_ids(m)
    assert m.horizontal == g.horizontal or m.vertical == g.vertical
    assert mutate(g, G, np.random.default_rng(seed), limits) == mutate(
        g, G, np.random.default_rng(seed), limits
    )


class RecordingGrammar:
    """G, recording the contexts it is asked in."""

    name = "recording"

    def __init__(self) -> None:
        self.rules = G.rules
        self.fallbacks: dict[str, int] = {}
        self.calls: list[tuple[str, tuple[str, ...]]] = []

    def alternatives(self, lhs, expression):
        return G.alternatives(lhs, expression)

    def choose(self, lhs, context, expression, rng, allowed=None):
        self.calls.append((lhs, context))
        return G.choose(lhs, context, expression, rng, allowed)


def test_mutation_context_is_the_derivation_prefix():
    recorder = RecordingGrammar()
    g = Genotype(parse_sexpr("(+ (sin time) 3.1416)"), parse_sexpr("(* ADF 2)", "vertical"))
    exprs = ("horizontal", "vertical")
    asked = 0
    for seed in range(60):
        recorder.calls.clear()
        m = mutate(g, recorder, np.random.default_rng(seed), LIMITS)
        if not recorder.calls:
            continue  # e.g. only the k of a constant was redrawn
        asked += 1

        def consistent(derivation: list[str]) -> bool:
            return all(
                derivation[: len(c)] == list(c)
                and len(c) < len(derivation)
                and G.rules.rule(derivation[len(c)]).lhs == lhs
                for lhs, c in recorder.calls
            )

        # every context is the offspring's derivation up to the choice, and the rule
        # chosen there rewrites the lhs asked about
        assert any(consistent(m.derivation(e)) for e in exprs)
        # the first context is the parent's derivation up to the replaced node
        first = list(recorder.calls[0][1])
        assert any(g.derivation(e)[: len(first)] == first for e in exprs)
    assert asked > 30


def test_limits_validation():
    with pytest.raises(ConfigError, match="init_max_depth"):
        TreeLimits(max_depth=4, init_max_depth=6)
    with pytest.raises(ConfigError, match="'gp.max_size' must be an integer in 1..100000"):
        TreeLimits(max_size=0)
    assert TreeLimits() == TreeLimits(8, 60, 2, 6)
    # constructible (the generator copes), but not a config: no tree of depth 2 has 1 symbol
    with pytest.raises(ConfigError, match="'gp.max_size' \\(1\\) must be >= init_max_depth"):
        TreeLimits(max_size=1, init_min_depth=2, init_max_depth=2).validate()


def test_every_tree_is_checked_against_the_grammar():
    g = random_genotype(G, np.random.default_rng(0), LIMITS)
    check_derivable(g.vertical, "vertical")
    adf = parse_sexpr("ADF", "vertical")
    with pytest.raises(Exception, match="not a rule of the horizontal grammar"):
        check_derivable(adf, "horizontal")
