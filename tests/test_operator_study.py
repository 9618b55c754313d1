"""The operator study (benchmarks/operator_study.py, experiments/study.yaml): its
constant-only mutation changes one constant and nothing else, from the rng passed in,
runs end to end as a researcher's operator, and the comparison is paired by run."""

from __future__ import annotations

import numpy as np
from benchmark_helpers import BENCHMARKS, load_benchmark
from cli_helpers import REPO, SMOKE, run

from snakebot.config import ExperimentConfig, load_config
from snakebot.gp.genotype import genotype_from_sexprs
from snakebot.grammar import ContextFreeGrammar
from snakebot.grammar.cfg import default_rules


def test_constant_point_changes_one_constant_only():
    lab = load_benchmark("lab_operators")
    g = genotype_from_sexprs("(+ (* 0.7 time) 3.1416)", "(sin (* 1.2 segment_id))")
    grammar = ContextFreeGrammar(default_rules())
    changed = set()
    for seed in range(40):
        child, point = lab.constant_point(g, grammar, np.random.default_rng(seed), None)
        assert point is not None
        expression, index = point
        assert child.sizes() == g.sizes() and child.depths() == g.depths()
        before = g.tree(expression).nodes()
        after = child.tree(expression).nodes()
        differ = [
            i
            for i, (a, b) in enumerate(zip(before, after, strict=True))
            if (a.alt, a.k) != (b.alt, b.k)
        ]
        assert differ == [index]  # exactly the node at the point, a constant
        other = "vertical" if expression == "horizontal" else "horizontal"
        assert child.tree(other) == g.tree(other)
        changed.add(child.sexprs())
    assert len(changed) > 10  # the draws come from the rng: many different children
    again = lab.constant_point(g, grammar, np.random.default_rng(3), None)
    assert (
        again[0].sexprs()
        == lab.constant_point(g, grammar, np.random.default_rng(3), None)[0].sexprs()
    )
    bare = genotype_from_sexprs("(sin time)", "(nop segment_id)")
    same, none = lab.constant_point(bare, grammar, np.random.default_rng(0), None)
    assert none is None and same == bare


def test_constant_point_runs_as_a_researchers_operator(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    out = tmp_path / "c"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--quiet",
        "--set",
        "runs=1",
        "--set",
        "evolution.mutation=lab_operators:constant_point",
        "--set",
        "evolution.mutation_probability=1.0",
    )
    assert result.exit_code == 0, result.output
    assert (out / "operators").is_dir()


def test_the_preset_gives_every_run_the_same_budget():
    config = load_config(ExperimentConfig, REPO / "experiments" / "study.yaml")
    evo = config.evolution
    assert evo.stagnation_generations >= evo.max_generations  # no run stops early
    assert evo.target_fitness >= 1000  # out of reach of the body (the best known is ~150)
    assert config.runs >= 10  # at least 10 pairs: the Wilcoxon test can reach p < 0.01


def test_the_comparison_pairs_by_run():
    study = load_benchmark("operator_study")
    a = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    b = [x + 5 for x in a]
    result = study.compare(a, b)
    assert result["pairs"] == 6 and result["mean_difference"] == 5.0
    assert result["wilcoxon_p"] == 2 / 2**6  # all six pairs one way: the smallest p
    assert 0.5 < result["a12"] < 1.0
