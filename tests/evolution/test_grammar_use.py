"""What the store records of how the grammar was used, and the diagnostics built on it.

Origins and parents of every individual of the smoke evolve and adapt sweeps, the
grammar's counters per generation, the pedigree shares of the final bests, the
two contrasts (no seed champions; mutation only) and the healthy evolve's
ramped half-and-half generation 0.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from evolution_helpers import SMOKE, invoke

from snakebot.config import ExperimentConfig, load_config
from snakebot.evolution.loop import RunSpec
from snakebot.gp import Genotype, ramped_population
from snakebot.grammar import EXPRESSIONS, context_free_grammar
from snakebot.records import IndividualRecord
from snakebot.report.mechanism import (
    first_appearance,
    founder_shares,
    main_line,
    new_best_operators,
)
from snakebot.results import tables
from snakebot.store.directory import ExperimentDir

ORIGINS_0 = {"champion", "init"}
ORIGINS = {"elite", "copy", "crossover", "mutation"}


def generations_of(directory: Path, run_key: str) -> list[list[IndividualRecord]]:
    with ExperimentDir.open(directory) as exp:
        out: list[list[IndividualRecord]] = []
        for gen, rec in exp.store.individuals(run_key):
            if gen == len(out):
                out.append([])
            out[gen].append(rec)
    return out


def run_keys(directory: Path) -> list[str]:
    with ExperimentDir.open(directory) as exp:
        return [r.key for r in exp.store.runs()]


def check_origins(directory: Path) -> int:
    """Every individual's origin, parents and mutation point are consistent; the count."""
    seen = 0
    for key in run_keys(directory):
        gens = generations_of(directory, key)
        for g, population in enumerate(gens):
            assert [r.idx for r in population] == list(range(len(population)))
            for rec in population:
                seen += 1
                genotype = Genotype.from_xml(rec.genotype_xml)
                if g == 0:
                    assert rec.origin in ORIGINS_0 and rec.parents == () and rec.mutated is None
                    continue
                assert rec.origin in ORIGINS, rec.origin
                assert all(0 <= p < len(gens[g - 1]) for p in rec.parents)
                parent = Genotype.from_xml(gens[g - 1][rec.parents[0]].genotype_xml)
                if rec.origin in ("elite", "copy"):
                    assert len(rec.parents) == 1 and rec.mutated is None
                    assert genotype == parent
                elif rec.origin == "crossover":
                    assert len(rec.parents) == 2 and rec.mutated is None
                    # one expression is crossed, the other is the main parent's
                    assert any(genotype.tree(e) == parent.tree(e) for e in EXPRESSIONS)
                else:  # mutation of a copy (one parent) or of a crossover child (two)
                    assert len(rec.parents) in (1, 2) and rec.mutated is not None
                    expression, node = rec.mutated
                    tree = genotype.tree(expression)
                    assert 1 <= node < len(tree.nodes())
                    if len(rec.parents) == 1:
                        other = EXPRESSIONS[1 - EXPRESSIONS.index(expression)]
                        assert genotype.tree(other) == parent.tree(other)
                        prefix = [n.alt.rule_id for n in tree.nodes()[:node]]
                        assert prefix == parent.derivation(expression)[:node]
            if g > 0:
                assert sum(r.origin == "elite" for r in population) >= 1
    return seen


def test_origins_are_recorded_for_every_individual(smoke_evolve, smoke_adapt):
    for directory in (smoke_evolve, smoke_adapt):
        seen = check_origins(directory)
        with ExperimentDir.open(directory) as exp:
            total = sum(exp.store.population_sizes().values())
        assert seen == total > 0
    rows = tables(smoke_adapt)["individuals"]
    assert {r["origin"] for r in rows} <= ORIGINS_0 | ORIGINS
    assert all((r["mutated_node"] is not None) == (r["origin"] == "mutation") for r in rows)
    assert all((r["mutated_expression"] != "") == (r["origin"] == "mutation") for r in rows)
    assert any(r["origin"] == "mutation" for r in rows)


def test_the_grammars_choices_and_fallbacks_are_recorded(smoke_evolve, smoke_adapt):
    for directory in (smoke_evolve, smoke_adapt):
        with ExperimentDir.open(directory) as exp:
            for run in exp.store.runs():
                records = exp.store.generations(run.key)
                for r in records:
                    counts = r.extra["usage"]
                    assert counts["choices"] >= 0
                    if run.arm == "G*":
                        assert set(counts) == {"choices", "unseen_context", "zero_mass", "uniform"}
                        falls = counts["unseen_context"] + counts["zero_mass"] + counts["uniform"]
                        assert falls <= counts["choices"]
                    else:
                        assert set(counts) == {"choices"}
                assert records[0].extra["usage"]["choices"] > 0  # generation 0 from G / G*
    rows = tables(smoke_adapt)["generations"]
    assert all(r["usage_choices"] is not None for r in rows)
    assert all((r["usage_zero_mass"] is None) == (r["arm"] == "G") for r in rows)


def test_mechanism_diagnostics(smoke_adapt):
    summary = json.loads((smoke_adapt / "summary.json").read_text())
    (level,) = summary["levels"]
    paired = level["paired"]
    assert paired["pairs"] == 2 and 0 <= paired["p_final"] <= 1
    assert set(paired["mdd_final"]) == {"4", "10", "20", "40"}
    diagnostics = summary["mechanism"]["2"]
    assert set(diagnostics) == {"G", "G*"}
    for arm in diagnostics.values():
        assert arm["runs"] == 2
        for run_shares in arm["ancestry"]["per_run"]:
            assert math.isclose(sum(run_shares.values()), 1.0, abs_tol=1e-12)
            assert set(run_shares) <= {"champion", "init"}
        mean = arm["ancestry"]["mean_share"]
        assert math.isclose(mean["champion"] + mean["init"], 1.0, abs_tol=1e-12)
        assert sum(arm["ancestry"]["final_best_made_by"].values()) == 2
        assert all(
            0 <= m <= level["last_generation"] for m in arm["ancestry"]["mutations_on_main_line"]
        )
        assert len(arm["diversity"]) == level["last_generation"] + 1
        assert arm["generation0"]["champion"]["n"] == 2 * 2  # 2 champions in each of 2 runs
        init = arm["likelihood"]["init"]
        assert init["choices"] > 0 and 0 <= init["share_above_log2"] <= 1
    # both arms start from the same champions on the same body
    assert (
        diagnostics["G"]["generation0"]["champion"] == diagnostics["G*"]["generation0"]["champion"]
    )
    # G*'s own choices are never ones it forbids, except where it fell back
    gstar = diagnostics["G*"]
    usage = gstar["usage"]["generation 0"]
    forbidden = (
        gstar["likelihood"]["init"]["share_forbidden"] * gstar["likelihood"]["init"]["choices"]
    )
    assert forbidden <= usage["zero_mass"] + usage["uniform"] + usage["unseen_context"] + 1e-9
    markdown = (smoke_adapt / "recovery.md").read_text()
    assert "Wilcoxon p final" in markdown and "How the grammar was used" in markdown


def rec(idx: int, origin: str, parents: tuple[int, ...] = (), fitness: float = 0.0):
    return IndividualRecord(idx, origin, "", "", fitness, True, "", 0.0, 0.0, parents=parents)


def test_founder_shares_of_a_hand_built_pedigree():
    gens = [
        [rec(0, "champion", fitness=5), rec(1, "init", fitness=1), rec(2, "init", fitness=2)],
        [rec(0, "elite", (0,), 5), rec(1, "crossover", (0, 1), 6), rec(2, "mutation", (2,), 1)],
        [rec(0, "elite", (1,), 6), rec(1, "mutation", (1, 2), 7), rec(2, "copy", (0,), 5)],
    ]
    assert founder_shares(gens, 0) == {"champion": 0.5, "init": 0.5}
    assert founder_shares(gens, 1) == {"champion": 0.25, "init": 0.75}
    assert founder_shares(gens, 2) == {"champion": 1.0}
    assert first_appearance(gens, 0) == "crossover"
    assert first_appearance(gens, 1) == "crossover+mutation"
    assert first_appearance(gens, 2) == "champion"
    assert new_best_operators(gens) == ["champion", "crossover", "crossover+mutation"]
    # a screened fitness above the recorded best (a confirmation stopped it) is no best
    stopped = IndividualRecord(3, "copy", "", "", 9.0, True, "", 0.0, 0.0, "screen", (0,))
    raced = [gens[0], [*gens[1], stopped], gens[2]]
    assert new_best_operators(raced, [5, 6, 7]) == ["champion", "crossover", "crossover+mutation"]
    assert main_line(gens, 1) == {"crossover+mutation": 1, "crossover": 1, "champion": 1}
    assert main_line(gens, 0) == {"elite": 1, "crossover": 1, "champion": 1}


def contrast_config(tmp_path: Path, **adaptation: object) -> Path:
    data = yaml.safe_load(SMOKE.read_text())
    data["adaptation"].update(adaptation)
    path = tmp_path / "contrast.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "contrast",
    [{"place_champions": False}, {"crossover": False, "mutation_probability": 1.0}],
    ids=["no-seed-champions", "mutation-only"],
)
def test_the_contrasts_run(smoke_evolve, smoke_adapt, tmp_path, contrast):
    config = contrast_config(tmp_path, **contrast)
    out = tmp_path / "contrast"
    result = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--config",
        config,
        "--out",
        out,
        "--workers",
        "1",
        "--quiet",
        "--grammar",
        smoke_evolve / "grammar.json",
    )
    assert result.exit_code == 0, result.output
    check_origins(out)
    effective = load_config(ExperimentConfig, out / "config.yaml")
    for key, value in contrast.items():
        assert getattr(effective.adaptation, key) == value
    for key in run_keys(out):
        gens = generations_of(out, key)
        if "place_champions" in contrast:
            assert {r.origin for r in gens[0]} == {"init"}
        else:
            assert any(r.origin == "champion" for r in gens[0])
            for population in gens[1:]:
                assert {r.origin for r in population} <= {"elite", "mutation"}
                assert all(len(r.parents) == 1 for r in population)
                assert sum(r.origin == "mutation" for r in population) == len(population) - 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["levels"] and summary["mechanism"]


def test_adaptation_draws_generation_0_from_the_grammar(smoke_adapt):
    config = load_config(ExperimentConfig, smoke_adapt / "config.yaml")
    assert config.adaptation.initialization == "grammar"


def test_the_healthy_evolve_keeps_ramped_half_and_half(smoke_evolve):
    """Generation 0 of every healthy run is ramped half-and-half from G drawn from the
    run's generation-0 stream, exactly as before the grammar-drawn option existed."""
    config = load_config(ExperimentConfig, smoke_evolve / "config.yaml")
    with ExperimentDir.open(smoke_evolve) as exp:
        runs = exp.store.runs()
    for run in runs:
        spec = RunSpec(run.key, run.ordinal, run.spec["seed"], tuple(run.spec["spawn_key"]))
        expected = ramped_population(
            context_free_grammar(), spec.rng(0), config.evolution.population, config.gp
        )
        stored = [
            Genotype.from_xml(r.genotype_xml) for r in generations_of(smoke_evolve, run.key)[0]
        ]
        assert stored == expected
        assert {r.origin for r in generations_of(smoke_evolve, run.key)[0]} == {"init"}
    assert np.all([r.spec["champions"] == 0 for r in runs])


def test_a_config_written_before_the_new_keys_still_resumes_as_it_meant():
    from snakebot.config import dump_yaml, to_mapping
    from snakebot.store.directory import config_difference

    data = to_mapping(load_config(ExperimentConfig, SMOKE))
    for key in ("initialization", "place_champions", "crossover"):
        del data["adaptation"][key]
    for version, meant in ((1, "ramped"), (2, "ramped"), (3, "ramped"), (4, "grammar")):
        started = yaml.safe_dump({**data, "config_version": version})
        config = load_config(ExperimentConfig, None, yaml.safe_load(started))
        assert config.adaptation.initialization == meant
        assert config.adaptation.place_champions and config.adaptation.crossover
        assert config_difference(started, dump_yaml(config)) is None
        other = "grammar" if meant == "ramped" else "ramped"
        changed = dump_yaml(
            load_config(
                ExperimentConfig,
                None,
                {
                    **data,
                    "config_version": version,
                    "adaptation": {**data["adaptation"], "initialization": other},
                },
            )
        )
        assert config_difference(started, changed) == "config key 'adaptation.initialization'"
    # the same experiment written in version 3 and in version 4 is the same experiment
    v3 = yaml.safe_dump({**data, "config_version": 3})
    v4 = dump_yaml(
        load_config(
            ExperimentConfig,
            None,
            {
                **data,
                "config_version": 4,
                "adaptation": {**data["adaptation"], "initialization": "ramped"},
            },
        )
    )
    assert config_difference(v3, v4) is None
    assert config_difference(v3, yaml.safe_dump({**data, "config_version": 4})) is not None


def _paper_v4() -> dict:
    """experiments/paper.yaml under the reading of the decisive run (config_version 4),
    as a mapping: what the contrasts and the G*+ rate sweeps start from."""
    from snakebot.config import with_version_defaults

    data = yaml.safe_load((SMOKE.parent / "paper.yaml").read_text())
    return with_version_defaults({**data, "config_version": 4})


def test_the_contrast_configs_depart_from_the_paper_in_one_key_each():
    experiments = SMOKE.parent
    paper = load_config(ExperimentConfig, None, _paper_v4())
    for name, departure in (
        ("contrast-no-champions", {"place_champions": False}),
        ("contrast-mutation-only", {"crossover": False, "mutation_probability": 1.0}),
    ):
        config = load_config(ExperimentConfig, experiments / f"{name}.yaml")
        assert config.adaptation.damage_levels == (1, 4) and config.adaptation.runs == 20
        assert config.adaptation.initialization == paper.adaptation.initialization == "grammar"
        for key, value in departure.items():
            assert getattr(config.adaptation, key) == value != getattr(paper.adaptation, key)
        assert config.physics == paper.physics and config.fidelity == paper.fidelity
        assert config.evolution == paper.evolution and config.gp == paper.gp
        assert config.config_version == 4  # the decisive run's reading


@pytest.mark.parametrize(("rate", "programs"), [(0.1, 1), (0.3, 1), (0.1, 5)])
def test_the_online_rate_configs_change_only_g_star_plus_learning(rate, programs):
    """experiments/online-rate-*.yaml, on top of the decisive run's healthy config (as
    adapt --config merges them): the G*+ arm alone at damage 4 and 8, 20 runs, the
    given rate and programs; everything else is the paper's adaptation."""
    from snakebot.config import merge

    paper = _paper_v4()
    raw = yaml.safe_load(
        (SMOKE.parent / f"online-rate-{rate}-programs-{programs}.yaml").read_text()
    )
    assert raw["config_version"] == paper["config_version"]
    config = load_config(ExperimentConfig, None, merge(paper, raw))
    base = load_config(ExperimentConfig, None, paper)
    ad = config.adaptation
    assert (ad.arms, ad.damage_levels, ad.runs) == (("G*+",), (4, 8), 20)
    assert (ad.online_rate, ad.online_programs) == (rate, programs)
    assert ad.online_rate != base.adaptation.online_rate
    assert (ad.population, ad.max_generations, ad.mutation_probability) == (
        base.adaptation.population,
        base.adaptation.max_generations,
        base.adaptation.mutation_probability,
    )
    assert config.physics == base.physics and config.fidelity == base.fidelity


def test_where_generation_0_s_best_came_from(smoke_adapt):
    """Each run's generation-0 best is counted by origin: a champion unless a program
    drawn from the grammar beat every champion at the recorded (full) fitness; a tie
    goes to the earlier individual (the champion), a screen-only fitness never counts."""
    import dataclasses

    from snakebot.report.mechanism import generation0_best_origin

    summary = json.loads((smoke_adapt / "summary.json").read_text())
    with ExperimentDir.open(smoke_adapt) as exp:
        for arm, made_by in (
            (a, d["generation0"]["best_made_by"]) for a, d in summary["mechanism"]["2"].items()
        ):
            assert sum(made_by.values()) == 2 and set(made_by) <= {"champion", "init"}
            expected: dict[str, int] = {}
            for run in (r for r in exp.store.finished_runs() if r.arm == arm):
                best = exp.store.generations(run.key)[0].best
                gen0 = [rec for gen, rec in exp.store.individuals(run.key, 0) if gen == 0]
                top = min(
                    (r for r in gen0 if r.fitness == best and r.fidelity == "full"),
                    key=lambda r: r.idx,
                )
                expected[top.origin] = expected.get(top.origin, 0) + 1
            assert made_by == dict(sorted(expected.items()))
        run = exp.store.finished_runs()[0]
        gen0 = [rec for gen, rec in exp.store.individuals(run.key, 0) if gen == 0]
    seed = next(r for r in gen0 if r.origin == "champion")
    made = next(r for r in gen0 if r.origin == "init")
    full = dict(fidelity="full")
    champion = dataclasses.replace(seed, idx=0, fitness=10.0, **full)
    better = dataclasses.replace(made, idx=5, fitness=12.0, **full)
    tied = dataclasses.replace(made, idx=5, fitness=10.0, **full)
    screened = dataclasses.replace(made, idx=5, fitness=12.0, fidelity="screen")
    assert generation0_best_origin([champion, better], 12.0) == "init"
    assert generation0_best_origin([tied, champion], 10.0) == "champion"
    assert generation0_best_origin([champion, screened], 10.0) == "champion"
