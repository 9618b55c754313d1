"""The third adaptation arm G*+ (G* learned online) in the sweep: seeds, subsets, resume."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from evolution_helpers import SMOKE, invoke
from store_helpers import kill_after, store_rows

from snakebot.config import ExperimentConfig, load_config
from snakebot.gp import Genotype
from snakebot.grammar.files import from_dict
from snakebot.grammar.online import RECORD_KEY, OnlineGrammar, online_grammar
from snakebot.store.directory import ExperimentDir

# A large rate, so that a table not restored exactly would show in the records.
RATE = ["--set", "adaptation.online_rate=0.5"]


def adapt(healthy: Path, out: Path, *extra: str):
    result = invoke(
        "adapt",
        "--from",
        healthy,
        "--config",
        SMOKE,
        "--out",
        out,
        "--workers",
        "2",
        "--quiet",
        *RATE,
        *extra,
    )
    assert result.exit_code == 0, result.output
    return out


def of_arm(rows: dict[str, list[tuple]], arm_key: str) -> dict[str, list[tuple]]:
    """The rows of one arm's runs (``Gstar`` is not ``Gstarplus``)."""
    return {
        table: [r for r in values if str(r[0]).split("-")[1] == arm_key]
        for table, values in rows.items()
    }


@pytest.fixture(scope="module")
def three_arms(smoke_adapt, smoke_evolve, tmp_path_factory) -> Path:
    # smoke_adapt learned G* into smoke_evolve: this sweep adapts from the same G*.
    out = tmp_path_factory.mktemp("three") / "adapt"
    return adapt(smoke_evolve, out, "--arms", "G,G*,G*+")


def test_a_three_arm_sweep_has_the_g_and_gstar_runs_of_a_two_arm_sweep(smoke_adapt, three_arms):
    two, three = store_rows(smoke_adapt), store_rows(three_arms)
    for arm_key in ("G", "Gstar"):
        assert of_arm(three, arm_key) == of_arm(two, arm_key)
        assert of_arm(three, arm_key)["generations"]  # not two empty lists
    keys = {r[0] for r in three["runs"]}
    assert keys == {f"d2-{a}-run-{k:02d}" for a in ("G", "Gstar", "Gstarplus") for k in (0, 1)}


def test_gstarplus_runs_share_the_seeds_and_start_as_gstar(three_arms):
    with ExperimentDir.open(three_arms) as exp:
        runs = {r.key: r for r in exp.store.runs()}
        for k in range(2):
            plus, gstar = runs[f"d2-Gstarplus-run-{k:02d}"], runs[f"d2-Gstar-run-{k:02d}"]
            assert plus.arm == "G*+" and plus.spec["spawn_key"] == gstar.spec["spawn_key"]
            # Generation 0 is drawn before anything is learned: G*'s, individual for individual.
            first = [r.genotype_xml for _, r in exp.store.individuals(plus.key, 0)]
            assert first == [r.genotype_xml for _, r in exp.store.individuals(gstar.key, 0)]
            records = exp.store.generations(plus.key)
            assert [RECORD_KEY in r.extra for r in records] == [True] * len(records)
            assert all(r.extra[RECORD_KEY]["programs"] == 1 for r in records)
            assert all(RECORD_KEY not in r.extra for r in exp.store.generations(gstar.key))


def test_the_stored_updates_are_the_table_learned_from_the_stored_populations(three_arms):
    """Relearning every generation from its stored individuals gives the stored updates."""
    config = load_config(ExperimentConfig, three_arms / "config.yaml")
    with ExperimentDir.open(three_arms) as exp:
        gstar = from_dict(json.loads(exp.store.meta("gstar")), label="G*")
        records = exp.store.generations("d2-Gstarplus-run-00")
        grammar = online_grammar(gstar, config.adaptation.online_programs, 0.5)
        for record in records:
            population = [
                r for _, r in exp.store.individuals("d2-Gstarplus-run-00", record.generation)
            ]
            # The top one is confirmed at full fidelity (what G*+ learns from, 1 program).
            ranked = sorted(population, key=lambda r: (r.fidelity != "full", -r.fitness, r.idx))
            learned = grammar.learn_generation(
                [(Genotype.from_xml(r.genotype_xml), r.fitness) for r in ranked]
            )
            assert json.loads(json.dumps(learned)) == record.extra[RECORD_KEY]
        assert grammar.drift()["moved"] > 0


def test_an_arm_subset_gives_the_same_gstarplus_runs(three_arms, smoke_evolve, tmp_path):
    alone = adapt(smoke_evolve, tmp_path / "alone", "--grammars", "G*+")
    rows = store_rows(alone)
    assert {r[0] for r in rows["runs"]} == {"d2-Gstarplus-run-00", "d2-Gstarplus-run-01"}
    assert rows == of_arm(store_rows(three_arms), "Gstarplus")
    summary = json.loads((alone / "summary.json").read_text())
    (level,) = summary["levels"]
    assert set(level["arms"]) == {"G*+"} and level["p_final"] is None  # no paper comparison


def test_a_gstarplus_run_killed_mid_way_resumes_bit_identical(three_arms, smoke_evolve, tmp_path):
    out = tmp_path / "killed"
    args = [
        "adapt",
        "--from",
        str(smoke_evolve),
        "--config",
        str(SMOKE),
        "--workers",
        "1",
        "--parallel-runs",
        "1",
        "--quiet",
        "--grammars",
        "G*+",
        *RATE,
    ]
    kill_after(args, out, 1)
    with ExperimentDir.open(out) as exp:
        committed = {r.key: len(exp.store.generations(r.key)) for r in exp.store.runs()}
        finished = {r.key for r in exp.store.finished_runs()}
    assert any(n > 0 and key not in finished for key, n in committed.items())  # mid-way
    result = invoke("adapt", "--from", smoke_evolve, "--out", out, "--resume", "--quiet")
    assert result.exit_code == 0, result.output
    assert store_rows(out) == of_arm(store_rows(three_arms), "Gstarplus")


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--arms", "G,H"], "--arms"),
        (["--arms", "G*+,G*+"], "--arms"),
        (["--arms", ""], "--arms"),
        (["--set", "adaptation.arms=[]"], "adaptation.arms"),
        (["--set", "adaptation.arms=[G, Gstar]"], "adaptation.arms[1]"),
        (["--set", "adaptation.online_rate=1.5"], "adaptation.online_rate"),
        (["--set", "adaptation.online_rate=-0.1"], "adaptation.online_rate"),
        (["--set", "adaptation.online_programs=0"], "adaptation.online_programs"),
        (["--set", "adaptation.online_programs=11"], "adaptation.online_programs"),  # > 10
        (["--arms", "G", "--set", "adaptation.arms=[G]"], "adaptation.arms"),
    ],
)
def test_bad_arms_and_online_settings_are_one_line_errors(smoke_evolve, tmp_path, extra, names):
    out = tmp_path / "x"
    result = invoke(
        "adapt", "--from", smoke_evolve, "--config", SMOKE, "--out", out, "--quiet", *extra
    )
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and "Traceback" not in result.output
    assert not out.exists()


def test_resuming_with_other_arms_is_refused_and_harms_nothing(three_arms, smoke_evolve, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(three_arms, copy)
    before = store_rows(copy)
    result = invoke(
        "adapt", "--from", smoke_evolve, "--out", copy, "--resume", "--quiet", "--grammars", "G,G*"
    )
    assert result.exit_code == 2 and "adaptation.arms" in result.output
    assert store_rows(copy) == before


def test_the_reports_show_every_arm_and_the_extension_apart(three_arms):
    summary = json.loads((three_arms / "summary.json").read_text())
    (level,) = summary["levels"]
    assert list(level["arms"]) == ["G", "G*", "G*+"]
    assert 0 <= level["p_final"] <= 1 and level["paired"]["pairs"] == 2  # the paper's: G* vs G
    assert [(c["arm"], c["against"]) for c in level["extension"]] == [("G*+", "G*"), ("G*+", "G")]
    mechanism = summary["mechanism"]["2"]
    assert set(mechanism) == {"G", "G*", "G*+"}
    drift = mechanism["G*+"]["online"]["drift"]
    assert [d["generation"] for d in drift] == [0, 1, 2] and drift[-1]["mean_tv"] > 0
    assert "online" not in mechanism["G*"]
    rows = (three_arms / "recovery.csv").read_text().splitlines()[1:]
    assert sorted(r.split(",")[2] for r in rows) == ["G", "G*", "G*+"]
    result = invoke("report", three_arms)
    assert result.exit_code == 0, result.output
    assert json.loads((three_arms / "summary.json").read_text()) == summary


def test_reproduce_counts_the_runs_of_every_arm(smoke_evolve, smoke_adapt, three_arms, tmp_path):
    from snakebot.experiments.adapt import sweep_size
    from snakebot.pipeline import Pipeline, _check_adapt

    three = load_config(ExperimentConfig, three_arms / "config.yaml")
    assert three.adaptation.arms == ("G", "G*", "G*+") and sweep_size(three, 1) == 3 * 2
    shutil.copytree(smoke_evolve, tmp_path / "out" / "healthy")
    shutil.copytree(smoke_adapt, tmp_path / "out" / "adapt")  # G and G* only
    pipeline = Pipeline(three, tmp_path / "out")
    assert _check_adapt(pipeline, {}) == f"{pipeline.adapt} has unfinished runs"
    shutil.rmtree(pipeline.adapt)
    shutil.copytree(three_arms, pipeline.adapt)
    assert _check_adapt(pipeline, {}) is None


@pytest.mark.parametrize("rate", [0.0, 1.0])
def test_the_learned_table_is_what_mutation_uses(smoke_adapt, smoke_evolve, tmp_path, rate):
    """Every offspring mutated: at rate 0 the G*+ runs are the G* runs, generation for
    generation; at rate 1 they leave them after generation 0 (drawn before learning)."""
    out = tmp_path / "rates"  # smoke_adapt learned G* into smoke_evolve
    result = invoke(
        "adapt",
        "--from",
        smoke_evolve,
        "--config",
        SMOKE,
        "--out",
        out,
        "--workers",
        "2",
        "--quiet",
        "--grammars",
        "G*,G*+",
        "--set",
        f"adaptation.online_rate={rate}",
        "--set",
        "adaptation.mutation_probability=1",
    )
    assert result.exit_code == 0, result.output
    with ExperimentDir.open(out) as exp:
        for k in range(2):
            plus = [
                (g, r.genotype_xml) for g, r in exp.store.individuals(f"d2-Gstarplus-run-{k:02d}")
            ]
            gstar = [(g, r.genotype_xml) for g, r in exp.store.individuals(f"d2-Gstar-run-{k:02d}")]
            assert [x for x in plus if x[0] == 0] == [x for x in gstar if x[0] == 0]
            later = [x for x in plus if x[0] > 0], [x for x in gstar if x[0] > 0]
            assert later[0] and (later[0] == later[1]) == (rate == 0)


def test_a_gstarplus_run_stepped_by_hand_learns_as_the_sweep_did(three_arms):
    """The storage-free step: first_generation and step with an OnlineGrammar make the
    sweep's G*+ run, its table's updates included."""
    from snakebot.evolution import Operators, first_generation, step
    from snakebot.evolution.loop import RunSpec
    from snakebot.execution import InlineExecutor
    from snakebot.experiments.adapt import adaptation_settings
    from snakebot.experiments.runner import run_evaluator

    config = load_config(ExperimentConfig, three_arms / "config.yaml")
    with ExperimentDir.open(three_arms) as exp:
        run = next(r for r in exp.store.runs() if r.key == "d2-Gstarplus-run-01")
        stored = exp.store.generations(run.key)
        individuals = exp.store.individuals(run.key)
        gstar = from_dict(json.loads(exp.store.meta("gstar")), label="G*")
        seeds = tuple(json.loads(exp.store.meta("healthy_champions")))
    spec = RunSpec(
        run.key,
        run.ordinal,
        run.spec["seed"],
        tuple(run.spec["spawn_key"]),
        tuple(run.damaged),
        "G*+",
        seeds,
    )
    online = OnlineGrammar(gstar, programs=config.adaptation.online_programs, rate=0.5)
    ops = Operators.chosen(online, adaptation_settings(config), config.gp)
    evaluator = run_evaluator(config, InlineExecutor(), spec)
    generation = first_generation(
        spec.rng(0), ops, evaluator, [Genotype.from_xml(x) for x in seeds]
    )
    made = [generation]
    for g in range(1, len(stored)):
        generation = step(generation, spec.rng(g), ops, evaluator)
        made.append(generation)
    assert [m.record.extra[RECORD_KEY] for m in made] == [r.extra[RECORD_KEY] for r in stored]
    by_hand = [(m.number, r.genotype_xml, r.fitness) for m in made for r in m.individuals()]
    assert by_hand == [(g, r.genotype_xml, r.fitness) for g, r in individuals]
    assert online.updates == len(stored)


def test_a_config_written_before_the_arms_existed_resumes_as_the_papers_two_arms():
    import yaml

    from snakebot.config import dump_yaml, to_mapping
    from snakebot.store.directory import config_difference

    data = to_mapping(load_config(ExperimentConfig, SMOKE))
    for key in ("arms", "online_programs", "online_rate"):
        del data["adaptation"][key]
    started = yaml.safe_dump(data)
    config = load_config(ExperimentConfig, None, yaml.safe_load(started))
    assert config.adaptation.arms == ("G", "G*")
    assert config_difference(started, dump_yaml(config)) is None
    three = dump_yaml(
        load_config(
            ExperimentConfig,
            None,
            {**data, "adaptation": {**data["adaptation"], "arms": ["G", "G*", "G*+"]}},
        )
    )
    assert config_difference(started, three) == "config key 'adaptation.arms'"
