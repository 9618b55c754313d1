"""One genotype, one gait: `simulate`, `replay`, `analyze` and the stored best-of-run
say the same gait class, displacement and fitness of a best-of-run genotype measured
under its experiment's config (its fidelity measures 4 headings: a command that took
the heading-0 trial alone would show another displacement)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner
from snakegp.main import main

import snakebot.analysis.animation as animation_module
from snakebot.experiments.best_of_run import load_best_of_run
from snakebot.store.directory import ExperimentDir


def run(*args):
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result


@pytest.fixture
def rendered(monkeypatch):
    """What `replay` hands the renderer, one dict per animation (the real renderer runs)."""
    calls: list[dict] = []
    real = animation_module.render_animation

    def spy(trajectory, **kwargs):
        calls.append({"trajectory": trajectory, **kwargs})
        return real(trajectory, **kwargs)

    monkeypatch.setattr(animation_module, "render_animation", spy)  # replay imports it when it runs
    return calls


def test_simulate_replay_analyze_and_the_store_agree(tmp_path, smoke_experiment, rendered):
    copy = tmp_path / "smoke"  # `analyze --from` writes into the experiment
    shutil.copytree(smoke_experiment, copy)
    config = copy / "config.yaml"
    with ExperimentDir.open(copy) as exp:
        physics = exp.config().physics
        runs = exp.store.finished_runs()
        stored = {r.key: load_best_of_run(exp, r.key, physics) for r in runs}
        result_of = {r.key: r.result for r in runs}
    assert len(stored) == 2
    from_dir = {
        r["run"]: r for r in json.loads(run("analyze", "--from", copy, "--json").output)["runs"]
    }
    for key, best in stored.items():
        program = copy / "best" / f"{key}.sexp"
        simulated = json.loads(
            run("simulate", "--program", program, "--config", config, "--json").output
        )
        analysed = json.loads(
            run(
                "analyze",
                "--program",
                program,
                "--config",
                config,
                "--out",
                tmp_path / key,
                "--json",
            ).output
        )
        run(
            "replay",
            "--program",
            program,
            "--config",
            config,
            "--frames",
            2,
            "--out",
            tmp_path / f"{key}.gif",
        )
        run(
            "replay",
            "--from",
            copy,
            "--run",
            key,
            "--frames",
            2,
            "--out",
            tmp_path / f"{key}-from.gif",
        )
        of_program, of_run = rendered[-2:]

        assert best.gait == result_of[key]["gait"] and not best.re_recorded
        for shown in (simulated, analysed, from_dir[key]):
            assert shown["gait"] == best.gait, key
            assert shown["displacement_m"] == best.displacement_m, key
            assert shown["direction_deg"] == best.direction_deg, key
            assert shown["fitness"] == best.fitness, key
        # the analysis of the genotype is the analysis of the run, metric by metric
        for metric, value in from_dir[key].items():
            if metric not in ("run", "re_recorded", "figures"):
                assert analysed[metric] == value, (key, metric)
        # replay animates the recorded trial and titles it with the stored class
        assert np.array_equal(of_program["trajectory"], best.trajectory)
        assert np.array_equal(of_run["trajectory"], best.trajectory)
        assert of_program["title"] == f"fitness {best.fitness:.1f}, {best.gait}"
        assert of_run["title"] == f"{key}: {of_program['title']}"
