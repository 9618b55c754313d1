"""`snakegp evolve` end to end on experiments/smoke.yaml."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import yaml
from evolution_helpers import SMOKE, invoke, store_rows

from snakebot.gp import load_genotype


def test_directory_holds_everything(smoke_evolve):
    out = smoke_evolve
    for name in [
        "config.yaml",
        "manifest.json",
        "store.sqlite",
        "summary.json",
        "figures/convergence.png",
        "figures/convergence.svg",
    ]:
        assert (out / name).is_file(), name
    manifest = json.loads((out / "manifest.json").read_text())
    for key in [
        "snakegp_version",
        "git_commit",
        "ode_version",
        "host",
        "random_streams",
        "physics",
        "started_at",
        "finished_at",
    ]:
        assert key in manifest, key
    assert manifest["physics"]["solver"] in ("step", "quickstep")
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["runs"]) == 2
    for run in summary["runs"]:
        for key in [
            "random_stream",
            "best_fitness",
            "last_generation",
            "termination",
            "gait",
            "best_xml",
            "best_sexp",
        ]:
            assert key in run, key
        assert load_genotype(out / run["best_xml"]) == load_genotype(out / run["best_sexp"])
        assert (out / "figures" / f"gait-{run['key']}.png").is_file()
    assert summary["summary"].startswith("sidewinding emerged in ")
    assert summary["evaluations_simulated"] <= summary["evaluations_requested"]


def test_best_fitness_is_recomputable_exactly(smoke_evolve):
    out = smoke_evolve
    summary = json.loads((out / "summary.json").read_text())
    for run in summary["runs"]:
        for kind in ("best_xml", "best_sexp"):
            result = invoke(
                "simulate", "--program", out / run[kind], "--config", out / "config.yaml", "--json"
            )
            assert result.exit_code == 0, result.output
            assert json.loads(result.output)["fitness"] == run["best_fitness"]


def test_store_statistics_are_consistent(smoke_evolve):
    rows = store_rows(smoke_evolve)
    config = yaml.safe_load((smoke_evolve / "config.yaml").read_text())
    population = config["evolution"]["population"]
    by_gen: dict = {}
    for row in rows["individuals"]:
        by_gen.setdefault((row[0], row[1]), []).append(row[6])
    for run_key, gen, best, _mean, _median, worst, *_ in rows["generations"]:
        fitness = by_gen[(run_key, gen)]
        assert len(fitness) == population
        assert best == max(fitness) and worst == min(fitness)
    # elitism: the best never gets worse
    for run_key in {r[0] for r in rows["generations"]}:
        bests = [r[2] for r in rows["generations"] if r[0] == run_key]
        assert bests == sorted(bests)


def test_refuses_existing_directory_and_replaces_with_force(smoke_evolve, tmp_path):
    result = invoke("evolve", "--config", SMOKE, "--out", smoke_evolve, "--quiet")
    assert result.exit_code == 2
    assert "--resume" in result.output and "--force" in result.output
    copy = tmp_path / "copy"
    first = invoke(
        "evolve", "--config", SMOKE, "--out", copy, "--quiet", "--runs", "1", "--workers", "1"
    )
    assert first.exit_code == 0
    again = invoke(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        copy,
        "--quiet",
        "--runs",
        "1",
        "--force",
        "--workers",
        "1",
    )
    assert again.exit_code == 0


def test_bad_config_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    for text, key in [
        ("evolution:\n  population: 0\n", "evolution.population"),
        ("runs: -1\n", "runs"),
        ("evolution:\n  popsize: 3\n", "popsize"),
        ("runs: three\n", "runs"),
        ("gp: [1, 2]\n", "gp"),
    ]:
        bad.write_text(text)
        out = tmp_path / "never"
        result = invoke("evolve", "--config", bad, "--out", out, "--quiet")
        assert result.exit_code == 2, text
        assert key in result.output
        assert "Traceback" not in result.output
        assert not out.exists()
    result = invoke("evolve", "--config", tmp_path / "missing.yaml", "--out", tmp_path / "x")
    assert result.exit_code == 2 and "missing.yaml" in result.output
    result = invoke("evolve", "--config", SMOKE, "--population", "0", "--out", tmp_path / "y")
    assert result.exit_code == 2 and "population" in result.output


def test_workers_do_not_change_results(smoke_evolve, tmp_path):
    one = tmp_path / "one"
    assert (
        invoke("evolve", "--config", SMOKE, "--out", one, "--workers", "1", "--quiet").exit_code
        == 0
    )
    assert store_rows(one) == store_rows(smoke_evolve)


def test_run_alone_equals_run_in_sweep(smoke_evolve, tmp_path):
    alone = tmp_path / "alone"
    assert (
        invoke(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            alone,
            "--first-run",
            "1",
            "--runs",
            "1",
            "--workers",
            "1",
            "--quiet",
        ).exit_code
        == 0
    )
    sweep = [r for r in store_rows(smoke_evolve)["individuals"] if r[0] == "run-01"]
    assert sweep and store_rows(alone)["individuals"] == sweep


def test_sigkill_mid_generation_then_resume_is_identical(tmp_path):
    config = yaml.safe_load(SMOKE.read_text())
    config["evolution"].update(max_generations=6, stagnation_generations=6, target_fitness=1e9)
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(config))
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    assert (
        invoke(
            "evolve", "--config", path, "--out", reference, "--workers", "1", "--quiet"
        ).exit_code
        == 0
    )
    total = len(store_rows(reference)["generations"])

    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "evolve",
        "--config",
        str(path),
        "--out",
        str(killed),
        "--workers",
        "2",
        "--quiet",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.monotonic() + 120
    committed = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if (killed / "store.sqlite").exists():
            try:
                committed = len(store_rows(killed)["generations"])
            except Exception:  # the database may be mid-creation
                committed = 0
            if committed >= 3:
                break
        time.sleep(0.02)
    assert proc.poll() is None, "the experiment finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = len(store_rows(killed)["generations"])
    assert 3 <= partial < total

    result = invoke("evolve", "--out", killed, "--resume", "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    assert store_rows(killed) == store_rows(reference)
    ref_summary = json.loads((reference / "summary.json").read_text())
    got_summary = json.loads((killed / "summary.json").read_text())
    assert got_summary["runs"] == ref_summary["runs"]


def test_report_rebuilds_without_simulating(smoke_evolve, tmp_path, monkeypatch):
    from snakebot import _core

    before = (smoke_evolve / "summary.json").read_text()
    (smoke_evolve / "figures" / "convergence.png").unlink()

    def forbidden(*args, **kwargs):
        raise AssertionError("report must not simulate")

    monkeypatch.setattr(_core, "simulate", forbidden)
    monkeypatch.setattr(_core, "simulate_batch", forbidden)
    result = invoke("report", smoke_evolve)
    assert result.exit_code == 0, result.output
    assert (smoke_evolve / "figures" / "convergence.png").is_file()
    assert (smoke_evolve / "summary.json").read_text() == before
    assert invoke("report", tmp_path / "nothing").exit_code == 2
