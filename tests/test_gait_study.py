"""benchmarks/gait_study.py: its design and its declared rule, on hand-made summaries."""

from __future__ import annotations

import itertools

from benchmark_helpers import load_benchmark


def load():
    return load_benchmark("gait_study")


def summary(
    study,
    name="c-",
    *,
    runs=10,
    sidewinding=8,
    passed=9,
    artefacts=(0, 1, 1),
    fd_fh=None,
    cost=0.04,
    any_artefact=1,
):
    below = {str(level): 0.8 for level in study.DAMAGE_LEVELS}
    above = {str(level): 1.2 for level in study.DAMAGE_LEVELS}
    return {
        "name": name,
        "runs": runs,
        "sidewinding": sidewinding,
        "passed_target": passed,
        "artefacts": dict(zip(("reference", "finer", "other headings"), artefacts, strict=True)),
        "any_artefact": any_artefact,
        "core_s_per_requested": cost,
        "generation0_fd_fh": fd_fh or {"limp": above, "held": above, "locked": below},
    }


def test_the_design_is_a_resolution_iv_fraction_of_16_distinct_configurations():
    study = load()
    rows = study.design()
    assert len(rows) == 16 and len({study.config_name(r) for r in rows}) == 16
    assert {"A": -1, "B": -1, "C": -1, "D": -1, "E": -1, "F": -1} in rows  # today's
    for row in rows:
        assert row["E"] == row["A"] * row["B"] * row["C"]
        assert row["F"] == row["B"] * row["C"] * row["D"]
    columns = {k: [r[k] for r in rows] for k in study.FACTORS}
    for a, b in itertools.combinations(study.FACTORS, 2):  # mains clear of 2-factor terms
        product = [x * y for x, y in zip(columns[a], columns[b], strict=True)]
        assert all(
            sum(p * q for p, q in zip(product, columns[c], strict=True)) == 0 for c in study.FACTORS
        )


def test_the_rule_takes_each_criterion_as_declared():
    study = load()
    assert all(study.rule(summary(study)).values())
    assert study.damage_mode_hurting(summary(study)) == "locked"  # limp does not qualify
    assert not study.rule(summary(study, sidewinding=6))["i_sidewinding"]
    above = {str(level): 1.2 for level in study.DAMAGE_LEVELS}
    never = {"limp": above, "held": above, "locked": above}
    assert not study.rule(summary(study, fd_fh=never))["ii_damage_hurts"]
    assert not study.rule(summary(study, artefacts=(2, 0, 0)))["iii_robust"]
    assert not study.rule(summary(study, artefacts=(0, 3, 0)))["iii_robust"]
    assert not study.rule(summary(study, passed=7))["iv_passes"]


def test_the_choice_is_the_cheapest_that_meets_the_rule_else_the_default_is_kept():
    study = load()
    cheap, dear = summary(study, "c-A", cost=0.02), summary(study, "c-B", cost=0.05)
    choice = study.adopted([summary(study, "c-", sidewinding=0), dear, cheap])
    assert choice["adopted"] == "c-A" and choice["damage_mode"] == "locked"
    none = study.adopted(
        [summary(study, "c-", sidewinding=0), summary(study, "c-B", sidewinding=1)]
    )
    assert none["adopted"] is None and none["closest"] == "c-B"
    assert 0 <= study.score(summary(study)) <= 4


def test_the_committed_results_follow_the_declared_rule(tmp_path):
    """benchmarks/results/gait_study.json: its candidates and its choice are what the
    declared functions give on its own measured summaries, and its figure draws."""
    import json
    from pathlib import Path

    study = load()
    data = json.loads((Path(study.ROOT) / "benchmarks/results/gait_study.json").read_text())
    picked = [study.config_name(levels) for levels in study.candidates(data["configurations"])]
    assert picked == data["candidates"]
    confirmed = [s for s in data["confirmed"] if s["measured"]]
    assert {s["name"] for s in confirmed} == {"c-", *data["candidates"]}
    assert study.adopted(confirmed) == data["choice"]
    for s in confirmed:
        assert s["rule"] == study.rule(s) and s["runs"] == 10
    study.effects_figure(data, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").stat().st_size > 10_000


def test_kept_results_stand_only_for_the_study_s_own_scale(tmp_path):
    """A smoke check (--runs, --population, --generations) neither reads the committed
    results as its own measurements nor overwrites them."""
    import argparse

    study = load()
    out = tmp_path / "factorial" / "c-AE"
    at_scale = argparse.Namespace(runs=study.STUDY_RUNS, population=None, generations=None)
    assert study.kept_path(out, at_scale) == study.KEPT / "factorial" / "c-AE.json"
    for smoke in ({"runs": 2}, {"population": 10}, {"generations": 2}):
        args = argparse.Namespace(**{**vars(at_scale), **smoke})
        assert study.kept_path(out, args) is None
        levels = {k: (1 if k in "AE" else -1) for k in study.FACTORS}
        assert study.summarise(out, levels, args)["measured"] is False  # not the kept one
    assert study.summarise(out, {k: (1 if k in "AE" else -1) for k in study.FACTORS}, at_scale)[
        "measured"
    ]
