"""Racing confirmation: its rule, its exactness, its determinism and what it may not do."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from snakegp.main import main
from store_helpers import kill_after, store_rows

from snakebot.config import ExperimentConfig, load_config
from snakebot.evolution.fitness import Evaluator
from snakebot.execution import make_executor
from snakebot.fidelity import Racing, full_fidelity, racing, screen_fidelity
from snakebot.gp import ramped_population
from snakebot.grammar.cfg import context_free_grammar

REPO = Path(__file__).resolve().parents[1]


def test_the_rule_stops_only_what_its_bound_says():
    rule = Racing(spread=0.2, z=2.0)
    # after 1 of 4 trials the bound is 2 x 0.2 x sqrt(3/4) = 0.346 of the threshold
    bound = 1 - 2 * 0.2 * math.sqrt(3 / 4)
    assert rule.hopeless([bound * 100 - 0.01], 4, 100.0)
    assert not rule.hopeless([bound * 100 + 0.01], 4, 100.0)
    # after 3 of 4 trials it is 2 x 0.2 x sqrt(1/12)
    late = 1 - 2 * 0.2 * math.sqrt(1 / 12)
    assert rule.hopeless([late * 100 - 0.1] * 3, 4, 100.0)
    assert not rule.hopeless([late * 100 + 0.1] * 3, 4, 100.0)
    # never with nothing measured, everything measured, or nothing to beat
    assert not rule.hopeless([], 4, 100.0)
    assert not rule.hopeless([0.0] * 4, 4, 100.0)
    assert not rule.hopeless([0.0], 4, -math.inf)
    assert not rule.hopeless([0.0], 4, 0.0)


def _config(tmp_path, **fidelity) -> ExperimentConfig:
    data = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    data["fidelity"] = {
        "trials": 3,
        "heading_step_deg": 30.0,
        "screen_substeps": 2,
        "racing": True,
        **fidelity,
    }
    path = tmp_path / "racing.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_config(ExperimentConfig, path)


def _movers(config: ExperimentConfig, count: int):
    rng = np.random.default_rng(7)
    return ramped_population(context_free_grammar(), rng, count, config.gp)


def test_a_completed_confirmation_is_the_non_racing_mean_bit_for_bit(tmp_path):
    config = _config(tmp_path)
    genotypes = _movers(config, 12)
    full, screen = full_fidelity(config), screen_fidelity(config)
    with make_executor(1) as executor:
        plain = Evaluator(executor, full, (), 2, screen)
        raced = Evaluator(executor, full, (), 2, screen, racing(config))
        expected = plain.confirm(genotypes).results
        got = raced.confirm(genotypes).results  # no threshold: every one completes
    assert all(r is not None for r in got)
    for a, b in zip(expected, got, strict=True):
        assert b is not None and a is not None
        assert (a.fitness, a.displacement_m, a.direction_deg, a.valid, a.reason) == (
            b.fitness,
            b.displacement_m,
            b.direction_deg,
            b.valid,
            b.reason,
        )
    stored = {level for level, _key, _r in raced.fresh}
    assert stored == {"full", "full#0", "full#1", "full#2"}  # every trial kept, marked


def test_a_threshold_stops_the_hopeless_and_keeps_their_trials(tmp_path):
    config = _config(tmp_path, racing_spread=0.05, racing_z=1.0)
    genotypes = _movers(config, 16)
    with make_executor(1) as executor:
        evaluator = Evaluator(
            executor, full_fidelity(config), (), 2, screen_fidelity(config), racing(config)
        )
        first = evaluator.confirm(genotypes)
        best = max(r.fitness for r in first.results if r is not None)
        again = evaluator.confirm(genotypes, threshold=best)  # the cache answers
        assert again.simulated == 0 and again.results == first.results
        fresh = Evaluator(
            executor, full_fidelity(config), (), 2, screen_fidelity(config), racing(config)
        )
        raced = fresh.confirm(genotypes, threshold=best)
    stopped = [i for i, r in enumerate(raced.results) if r is None]
    assert stopped, "nothing was stopped: the test shows nothing"
    for i, r in enumerate(raced.results):
        if r is not None:  # what completes is exact
            assert r.fitness == first.results[i].fitness  # type: ignore[union-attr]
    keys = [fresh.table_hash(*fresh.tables(g)) for g in genotypes]
    rule = racing(config)
    assert rule is not None
    for i in stopped:  # stopped by the rule on the trials it had, which are kept
        assert fresh.raced_out(keys[i])
        done = [
            fresh.caches[f"full#{j}"][keys[i]].fitness
            for j in range(3)
            if keys[i] in fresh.caches[f"full#{j}"]
        ]
        assert 1 <= len(done) < 3 and rule.hopeless(done, 3, best)


def _racing_yaml(tmp_path, generations: int = 5):
    data = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    # dWorldStep under the pyramid: with this seed it stops individuals (the point)
    data["physics"].update(solver="step", friction_directions="axes")
    data["fidelity"] = {
        "trials": 3,
        "heading_step_deg": 30.0,
        "screen_substeps": 2,
        "racing": True,
        "racing_spread": 0.05,
        "racing_z": 1.0,
    }
    data["evolution"].update(
        population=24,
        elitism=2,
        max_generations=generations,
        stagnation_generations=generations,
        target_fitness=1e9,
    )
    path = tmp_path / "racing.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def raced_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("racing")
    config = _racing_yaml(tmp)
    outs = {}
    for workers in ("1", "2"):
        out = tmp / f"w{workers}"
        result = CliRunner().invoke(
            main,
            ["evolve", "--config", str(config), "--out", str(out), "--workers", workers, "--quiet"],
        )
        assert result.exit_code == 0, result.output
        outs[workers] = out
    return tmp, config, outs


def test_racing_is_deterministic_whatever_the_worker_count(raced_runs):
    _tmp, _config_path, outs = raced_runs
    assert store_rows(outs["1"]) == store_rows(outs["2"])


def test_a_stopped_individual_is_never_an_elite_a_best_or_a_champion(raced_runs):
    _tmp, _config_path, outs = raced_runs
    rows = store_rows(outs["1"])
    trials = rows["trials"]
    completed = {(t[0], t[2]) for t in trials if t[1] == "full"}
    raced = {(t[0], t[2]) for t in trials if t[1] == "full#0"}
    stopped = raced - completed
    assert stopped, "no individual was stopped: the test shows nothing"
    individuals = rows["individuals"]  # run, generation, idx, origin, xml, hash, fitness, ...
    by_gen: dict[tuple[str, int], list[tuple]] = {}
    for r in individuals:
        by_gen.setdefault((r[0], r[1]), []).append(r)
    best = {(g[0], g[1]): g[2] for g in rows["generations"]}
    for (run, gen), members in by_gen.items():
        for r in members:
            if r[3] == "elite":  # an elite is carried from a confirmed individual
                assert r[11] == "full" and (run, r[5]) not in stopped
        confirmed = [r[6] for r in members if r[11] == "full"]
        assert best[run, gen] == max(confirmed)  # the logbook's best is a full fitness
    for run in rows["runs"]:
        assert run[3] in {r[6] for r in individuals if r[0] == run[0] and r[11] == "full"}


def test_racing_resumes_exactly_after_a_kill(raced_runs):
    tmp, config_path, outs = raced_runs
    killed = tmp / "killed"
    kill_after(["evolve", "--config", str(config_path), "--workers", "1", "--quiet"], killed, 3)
    again = CliRunner().invoke(main, ["evolve", "--out", str(killed), "--resume", "--quiet"])
    assert again.exit_code == 0, again.output
    assert store_rows(killed) == store_rows(outs["1"])


def test_without_a_screen_racing_changes_nothing(tmp_path):
    data = yaml.safe_load((REPO / "experiments" / "smoke.yaml").read_text())
    data["fidelity"] = {"racing": True, "screen_substeps": 0}
    path = tmp_path / "plain.yaml"
    path.write_text(yaml.safe_dump(data))
    config = load_config(ExperimentConfig, path)
    assert racing(config) is None and screen_fidelity(config) is None
