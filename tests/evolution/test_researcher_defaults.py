"""What a researcher expects: one gait class per run, fidelities apart,
adapt inheriting its healthy experiment, `--set`, `evolve` asking for a config, and
Ctrl-C before the first commit leaving nothing behind."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from evolution_helpers import SMOKE, invoke
from snakegp.main import main
from snakegp.render import Progress

from snakebot.config import load_experiment_config
from snakebot.evolution.loop import RunSpec
from snakebot.experiments.best_of_run import best_genotype, gait_of
from snakebot.fidelity import full_fidelity
from snakebot.gp import measure_genotype
from snakebot.grammar import load_learned_grammar
from snakebot.records import GenerationRecord
from snakebot.report.evolve import runs_table
from snakebot.results import hall_of_fame, tables
from snakebot.store.directory import ExperimentDir


def run(*args: object):
    """The CLI as a user runs it, stderr apart from stdout."""
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def one_line_error(result, *words: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.stderr
    assert "Traceback" not in result.output
    for word in words:
        assert word in lines[0], (word, lines[0])


@pytest.fixture
def healthy(smoke_evolve, tmp_path) -> Path:
    """A copy of the smoke evolve experiment with its learned grammar."""
    copy = tmp_path / "healthy"
    shutil.copytree(smoke_evolve, copy)
    assert invoke("learn-grammar", "--from", copy, "--quiet").exit_code == 0
    return copy


# -- evolve needs a config; --set is checked as the YAML is -----------------------------


def test_evolve_without_config_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_line_error(run("evolve", "--quiet"), "--config", "experiments/paper.yaml")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "setting, named",
    [
        ("evolution.population=abc", "evolution.population"),
        ("evolution.popul=3", "evolution.popul"),
        ("evolution", "SECTION.KEY=VALUE"),
        ("physics.solver=rk4", "physics.solver"),
        ("runs=[1", "runs"),
        ("physics=3", "physics"),
        ("seed=", "seed"),
    ],
)
def test_bad_set_is_one_line_naming_the_key(tmp_path, setting, named):
    out = tmp_path / "out"
    one_line_error(run("evolve", "--config", SMOKE, "--set", setting, "--out", out), named)
    assert not out.exists()


def test_set_twice_or_beside_its_option_is_refused(tmp_path):
    out = tmp_path / "out"
    twice = run("evolve", "--config", SMOKE, "--set", "seed=1", "--set", "seed=2", "--out", out)
    one_line_error(twice, "seed")
    both = run("evolve", "--config", SMOKE, "--set", "seed=1", "--seed", "2", "--out", out)
    one_line_error(both, "seed")
    assert not out.exists()


def test_set_means_what_the_same_key_in_the_yaml_file_means(tmp_path):
    data = yaml.safe_load(SMOKE.read_text())
    data["physics"]["control_steps"] = 20
    data["fidelity"] = {"trials": 2}
    edited = tmp_path / "edited.yaml"
    edited.write_text(yaml.safe_dump(data))
    gait = ["simulate", "--serpenoid", "0.6,0.3,2,0.5,1.57", "--json"]
    by_file = run(*gait, "--config", edited)
    by_set = run(
        *gait, "--config", SMOKE, "--set", "physics.control_steps=20", "--set", "fidelity.trials=2"
    )
    plain = run(*gait, "--config", SMOKE)
    assert by_file.exit_code == by_set.exit_code == 0
    assert json.loads(by_set.stdout) == json.loads(by_file.stdout)
    assert json.loads(by_set.stdout)["fitness"] != json.loads(plain.stdout)["fitness"]


# -- adapt inherits the --from experiment ------------------------------------------------


def test_adapt_without_config_takes_the_healthy_experiments_settings(healthy, tmp_path):
    out = tmp_path / "adapt"
    result = run(
        "adapt",
        "--from",
        healthy,
        "--out",
        out,
        "--workers",
        "1",
        "--quiet",
        "--set",
        "adaptation.max_generations=0",
    )
    assert result.exit_code == 0, result.output
    assert f"settings from {healthy / 'config.yaml'}" in result.stdout
    ours, theirs = load_experiment_config(out / "config.yaml"), ExperimentDir.open(healthy)
    with theirs:
        source = theirs.config()
    assert ours.physics == source.physics and ours.fidelity == source.fidelity
    assert ours.evolution == source.evolution and ours.runs == source.runs
    assert ours.adaptation.runs == source.adaptation.runs == 2  # smoke's, not the paper's 20
    assert ours.adaptation.max_generations == 0


def test_adapt_under_another_physics_is_an_error_unless_asked_for(healthy, tmp_path):
    out = tmp_path / "adapt"
    refused = run("adapt", "--from", healthy, "--out", out, "--set", "physics.substeps=10")
    one_line_error(refused, "physics.substeps", "--other-physics")
    assert not out.exists()
    paper = tmp_path / "paper-physics.yaml"  # a config that leaves the physics out keeps it
    paper.write_text("adaptation:\n  runs: 1\n  max_generations: 0\n")
    kept = run("adapt", "--from", healthy, "--out", out, "--config", paper, "--quiet")
    assert kept.exit_code == 0, kept.output
    with ExperimentDir.open(healthy) as exp:
        assert load_experiment_config(out / "config.yaml").physics == exp.config().physics
    other = tmp_path / "other"
    asked = run(
        "adapt",
        "--from",
        healthy,
        "--out",
        other,
        "--set",
        "physics.substeps=10",
        "--set",
        "adaptation.runs=1",
        "--set",
        "adaptation.max_generations=0",
        "--other-physics",
        "--quiet",
    )
    assert asked.exit_code == 0, asked.output
    assert load_experiment_config(other / "config.yaml").physics.substeps == 10


# -- Ctrl-C before the first commit -------------------------------------------------------


@pytest.mark.parametrize("command", ["evolve", "adapt"])
def test_ctrl_c_before_the_first_commit_saves_nothing_and_removes_it(
    command, healthy, tmp_path, monkeypatch
):
    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt  # what Ctrl-C raises, once the store and snapshot exist

    monkeypatch.setattr(ExperimentDir, "write_manifest", interrupted)
    out = tmp_path / "out"
    args = ["evolve", "--config", SMOKE] if command == "evolve" else ["adapt", "--from", healthy]
    result = run(*args, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 130
    assert result.stderr.strip().startswith("Interrupted before anything was committed")
    assert "--resume" not in result.stderr
    assert not out.exists()


def test_ctrl_c_after_a_commit_keeps_it_and_says_how_to_continue(tmp_path, monkeypatch):
    from snakebot.store.database import Store

    commit = Store.commit_generation

    def commit_then_interrupt(self, *args, **kwargs):
        commit(self, *args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(Store, "commit_generation", commit_then_interrupt)
    out = tmp_path / "out"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--workers",
        "1",
        "--quiet",
        "--parallel-runs",
        "1",
    )
    assert result.exit_code == 130
    assert "--resume" in result.stderr and (out / "store.sqlite").is_file()


# -- one gait class per run; fidelities apart ---------------------------------------------


def test_a_runs_gait_class_is_one_value_everywhere(smoke_evolve, tmp_path):
    copy = tmp_path / "evolve"
    shutil.copytree(smoke_evolve, copy)
    assert invoke("analyze", "--from", copy).exit_code == 0
    db = sqlite3.connect(copy / "store.sqlite")
    view = {k: (g, d) for k, g, d in db.execute("SELECT run_key, gait, direction_deg FROM v_runs")}
    db.close()
    summary = {
        r["key"]: (r["gait"], r["direction_deg"])
        for r in json.loads((copy / "summary.json").read_text())["runs"]
    }
    analysis = {
        r["run"]: (r["gait"], r["direction_deg"])
        for r in json.loads((copy / "gait-analysis.json").read_text())["runs"]
    }
    exported = {r["run_key"]: (r["gait"], r["direction_deg"]) for r in tables(copy)["runs"]}
    with ExperimentDir.open(copy) as exp:
        table = runs_table(exp)
        shown = {row[1]: (row[7], row[8]) for row in table.rows}
        config = exp.config()
        for run_record in exp.store.finished_runs():
            # the direction of the trials that define the recorded fitness, and the class
            # computed from it with the heading-0 recording's tracks
            genotype = best_genotype(exp, run_record)
            measured = measure_genotype(full_fidelity(config), genotype, run_record.damaged)
            assert measured.fitness == run_record.best_fitness
            assert measured.direction_deg == view[run_record.key][1]
            saved = exp.load_recording(run_record.key)
            assert saved is not None
            assert view[run_record.key][0] == gait_of(
                genotype,
                saved["trajectory"],
                saved["ground_contacts"].astype(bool),
                measured.direction_deg,
                measured.displacement_m,
                config.physics,
            )
    assert view == summary == analysis == exported == shown


def test_top_ranks_full_fidelity_fitnesses_unless_told(smoke_evolve):
    full = hall_of_fame(smoke_evolve, k=1000)
    screen = hall_of_fame(smoke_evolve, k=1000, fidelity="screen")
    everything = hall_of_fame(smoke_evolve, k=1000, fidelity="all")
    assert full and screen  # smoke screens new individuals (the default fidelity)
    assert {r["fidelity"] for r in full} == {"full"}
    assert {r["fidelity"] for r in screen} == {"screen"}
    assert {r["fidelity"] for r in everything} == {"full", "screen"}
    shown = run("top", smoke_evolve, "--json", "-k", "1000")
    assert shown.exit_code == 0 and json.loads(shown.stdout) == full
    screens = run("top", smoke_evolve, "--json", "--fidelity", "screen", "-k", "1000")
    assert json.loads(screens.stdout) == screen


def test_the_logbook_gives_each_fidelitys_statistics_apart(smoke_evolve):
    rows = tables(smoke_evolve)
    for g in rows["generations"]:
        here = (g["run_key"], g["generation"])
        members = [i for i in rows["individuals"] if (i["run_key"], i["generation"]) == here]
        for level in ("full", "screen"):
            values = np.array([i["fitness"] for i in members if i["fidelity"] == level])
            assert g[f"n_{level}"] == values.size
            if values.size:
                assert g[f"mean_{level}"] == float(np.mean(values))
                assert g[f"std_{level}"] == float(np.std(values))
                assert g[f"worst_{level}"] == float(values.min())
                assert g[f"best_{level}"] == float(values.max())
            else:
                assert g[f"mean_{level}"] is None
        assert g["n_full"] + g["n_screen"] == len(members)
        assert g["best_full"] == g["best"]  # the top is always measured at full fidelity
    assert any(g["n_screen"] for g in rows["generations"])


# -- the small items -----------------------------------------------------------------------


def _record(generation: int) -> GenerationRecord:
    return GenerationRecord(generation, 1.0, 1.0, 1.0, 1.0, 1.0, 10, 10, 0, 1.0, {}, {})


def test_the_eta_comes_from_the_pace_after_the_first_generation():
    now = [0.0]
    progress = Progress(1, 11, quiet=True, clock=lambda: now[0])
    spec = RunSpec("run-00", 0, 0, (0, 0))
    now[0] = 100.0  # the first generation also paid for starting the workers
    progress.on_generation(spec, _record(0))
    assert progress.eta_s() is None  # no pace yet: no promise
    now[0] = 110.0
    progress.on_generation(spec, _record(1))
    assert progress.eta_s() == pytest.approx(9 * 10.0)  # 9 left at 10 s each, not 9 x 55 s


def test_seeds_are_shown_as_the_seed_and_the_spawn_key(smoke_evolve):
    with ExperimentDir.open(smoke_evolve) as exp:
        table = runs_table(exp)
    keys = [c.key for c in table.columns]
    assert keys[2:4] == ["seed", "spawn_key"]
    assert [row[2:4] for row in table.rows] == [["3", "0;0"], ["3", "0;1"]]


def test_learn_grammar_warns_when_alternatives_become_impossible(smoke_evolve, tmp_path):
    bare = run("learn-grammar", "--from", smoke_evolve, "--out", tmp_path / "g0", "--quiet")
    smooth = run(
        "learn-grammar",
        "--from",
        smoke_evolve,
        "--out",
        tmp_path / "g1",
        "--quiet",
        "--smoothing",
        "1",
    )
    assert bare.exit_code == smooth.exit_code == 0
    never, total = load_learned_grammar(tmp_path / "g0.json").impossible()
    assert 0 < never < total
    assert load_learned_grammar(tmp_path / "g1.json").impossible()[0] == 0
    assert bare.stderr.startswith(f"warning: {never} of {total} alternatives have probability 0")
    assert smooth.stderr == ""


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--serpenoid", "0.6,0.3,2,0.5,1.57"],
        ["replay", "--horizontal", "time", "--vertical", "time", "--out", "{tmp}/a.gif"],
        ["analyze", "--horizontal", "time", "--vertical", "time", "--out", "{tmp}/an"],
        ["bench", "--out", "{tmp}/bench.json"],
        ["reproduce", "--config", str(SMOKE), "--out", "{tmp}/pipeline"],
        ["evolve", "--config", str(SMOKE), "--out", "{tmp}/evolve"],
    ],
    ids=lambda c: c[0],
)
def test_every_command_with_a_config_takes_set_and_checks_it(command, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in command]
    one_line_error(run(*args, "--set", "physics.substeps=many"), "physics.substeps")
    assert list(tmp_path.iterdir()) == []
