"""Defects that lost or corrupted results, each as a user would meet it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import yaml
from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot
from store_helpers import committed_generations, store_rows

from snakebot.store.directory import DirectoryLock, ExperimentDir


def write_config(path, **changes):
    data = yaml.safe_load(SMOKE.read_text())
    for key, value in changes.items():
        section, _, name = key.rpartition(".")
        (data.setdefault(section, {}) if section else data)[name] = value
    path.write_text(yaml.safe_dump(data))
    return path


def test_force_with_a_bad_config_keeps_the_old_experiment(healthy, tmp_path):
    before = tree_snapshot(healthy)
    bad = write_config(tmp_path / "bad.yaml", **{"physics.control_dt": 1.0e6})
    one_line_error(
        run("evolve", "--config", bad, "--out", healthy, "--force", "--quiet"), "physics.control_dt"
    )
    one_line_error(
        run(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            healthy,
            "--force",
            "--quiet",
            "--first-run",
            "99999999999999999999",
        ),
        "first_run",
    )
    assert tree_snapshot(healthy) == before
    # A good --force replaces it, and leaves nothing aside.
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        "--quiet",
        "--runs",
        "1",
        "--workers",
        "1",
    )
    assert result.exit_code == 0, result.output
    assert json.loads((healthy / "summary.json").read_text())["finished_runs"] == 1
    assert sorted(p.name for p in healthy.parent.iterdir() if p.name.startswith(".")) == []


def test_adapt_refuses_a_segment_or_damage_level_given_twice(healthy, tmp_path):
    for segments in ("3,3", "5,5"):
        one_line_error(
            run(
                "adapt",
                "--damaged",
                "2",
                "--segments",
                segments,
                "--from",
                healthy,
                "--config",
                SMOKE,
                "--out",
                tmp_path / "a",
                "--quiet",
            ),
            "twice",
        )
        assert not (tmp_path / "a").exists()
    one_line_error(
        run(
            "adapt",
            "--damaged",
            "2,2",
            "--from",
            healthy,
            "--config",
            SMOKE,
            "--out",
            tmp_path / "a",
            "--quiet",
        ),
        "twice",
    )


def _adapt_cmd(healthy, out, *extra):
    return [
        sys.executable,
        "-m",
        "snakegp.main",
        "adapt",
        "--damaged",
        "2",
        "--from",
        str(healthy),
        "--config",
        str(SMOKE),
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def test_resume_uses_the_inputs_the_sweep_started_with(healthy, tmp_path):
    reference = tmp_path / "reference"
    assert run(*_adapt_cmd(healthy, reference, "--workers", "1")[3:]).exit_code == 0
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        _adapt_cmd(healthy, killed, "--workers", "1"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and committed_generations(killed) < 2:
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    # Between the kill and the resume, the healthy experiment and G* are made again.
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        "--seed",
        "99",
        "--workers",
        "1",
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    assert run("learn-grammar", "--from", healthy, "--smoothing", "1", "-q").exit_code == 0
    result = run(
        "adapt", "--from", healthy, "--out", killed, "--resume", "--workers", "1", "--quiet"
    )
    assert result.exit_code == 0, result.output
    same = ("individuals", "generations", "runs")
    assert {k: store_rows(killed)[k] for k in same} == {k: store_rows(reference)[k] for k in same}


def test_an_old_sweep_without_a_snapshot_refuses_changed_sources(healthy, tmp_path):
    out = tmp_path / "a"
    assert run(*_adapt_cmd(healthy, out, "--workers", "1")[3:]).exit_code == 0
    with ExperimentDir.open(out, readonly=False) as exp:  # make it a sweep of the first kind
        exp.store._db.execute("DELETE FROM meta WHERE key IN ('healthy_champions', 'gstar')")
    assert run("learn-grammar", "--from", healthy, "--smoothing", "2", "-q").exit_code == 0
    one_line_error(
        run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet"), "changed since"
    )


def test_outputs_do_not_overwrite_experiment_files(healthy, tmp_path):
    before = tree_snapshot(healthy)
    for name in ("manifest", "summary"):
        one_line_error(
            run("learn-grammar", "--from", healthy, "--out", healthy / name, "-q"),
            f"{name}.json exists and is not a learned grammar",
        )
    one_line_error(
        run(
            "analyze",
            "--program",
            healthy / "best" / "run-00.sexp",
            "--config",
            SMOKE,
            "--out",
            healthy,
        ),
        "is an experiment directory",
    )
    one_line_error(
        run("bench", "--out", healthy / "summary.json", "--programs", "1"),
        "summary.json exists and is not a bench result",
    )
    assert tree_snapshot(healthy) == before
    # A command's own earlier output is replaced without --force.
    mine = tmp_path / "analysis"
    for _ in range(2):
        result = run(
            "analyze",
            "--program",
            healthy / "best" / "run-00.sexp",
            "--config",
            SMOKE,
            "--out",
            mine,
            "--json",
        )
        assert result.exit_code == 0, result.output
    (mine / "gait-analysis.json").write_text('{"kind": "evolve", "runs": []}')
    one_line_error(
        run(
            "analyze",
            "--program",
            healthy / "best" / "run-00.sexp",
            "--config",
            SMOKE,
            "--out",
            mine,
        ),
        "is not the gait analysis of a genotype",
    )
    result = run(
        "analyze",
        "--program",
        healthy / "best" / "run-00.sexp",
        "--config",
        SMOKE,
        "--out",
        mine,
        "--force",
    )
    assert result.exit_code == 0, result.output


def test_an_edited_config_is_refused_on_resume(healthy):
    config = healthy / "config.yaml"
    text = config.read_text()
    config.write_text(text.replace("substeps: 5", "substeps: 7", 1))
    one_line_error(
        run("evolve", "--out", healthy, "--resume", "--quiet"), "config key 'physics.substeps'"
    )
    config.write_text(text)
    assert run("evolve", "--out", healthy, "--resume", "--quiet").exit_code == 0


def test_one_experiment_one_writer(healthy):
    with ExperimentDir.open(healthy, readonly=False):  # another snakegp is writing it
        one_line_error(
            run("evolve", "--out", healthy, "--resume", "--quiet"), "is in use by snakegp (pid "
        )
        one_line_error(
            run("evolve", "--config", SMOKE, "--out", healthy, "--force", "--quiet"),
            "is in use by snakegp",
        )
    assert run("evolve", "--out", healthy, "--resume", "--quiet").exit_code == 0


def test_learn_grammar_into_an_experiment_takes_its_lock(healthy):
    grammar = (healthy / "grammar.json").read_bytes()
    with ExperimentDir.open(healthy, readonly=False):  # an evolve or reproduce writing it
        one_line_error(
            run("learn-grammar", "--from", healthy, "-q", "--smoothing", "1"), "in use by snakegp"
        )
    assert (healthy / "grammar.json").read_bytes() == grammar


def test_a_worker_outliving_its_killed_driver_does_not_keep_the_lock(tmp_path):
    # The driver takes the lock, forks a worker that lingers, and dies (as under
    # SIGKILL, no clean-up): the directory must be free while the worker lives.
    script = (
        "import os, sys, time\n"
        "from pathlib import Path\n"
        "from snakebot.store.directory import DirectoryLock\n"
        "lock = DirectoryLock.take(Path(sys.argv[1]))\n"
        "worker = os.fork()\n"
        "if worker == 0:\n"
        "    os.close(1), os.close(2)  # or the caller would wait for its output to end\n"
        "    time.sleep(60)\n"
        "    os._exit(0)\n"
        "print(worker, flush=True)\n"
        "os._exit(0)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, check=True
    )
    worker = int(done.stdout)
    try:
        os.kill(worker, 0)  # still alive, still holding what it inherited
        lock = DirectoryLock.take(tmp_path)
        lock.release()
    finally:
        os.kill(worker, signal.SIGKILL)
