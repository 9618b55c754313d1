"""A command killed or interrupted at any moment leaves a state the next command
accepts: it finishes it, cleans it up, or names what is missing."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from hardening_helpers import SMOKE, adapt_smoke, one_line_error, run, succeeded, tree_snapshot
from store_helpers import store_rows

from snakebot.store.directory import ExperimentDir

# -- kills while an experiment is created or replaced ------------------------------------


def test_a_creation_killed_before_its_store_existed_is_finished_by_a_rerun(tmp_path):
    out = tmp_path / "e"
    out.mkdir()
    (out / ".snakegp.lock").write_text("12345\n")
    (out / "config.yaml").write_text("half")
    (out / ".store.sqlite.new").write_bytes(b"SQLite format 3\x00" + b"\x00" * 80)
    succeeded(
        run("evolve", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet", "--runs", "1")
    )
    assert not (out / ".store.sqlite.new").exists()
    assert json.loads((out / "summary.json").read_text())["finished_runs"] == 1


def test_sigkill_at_every_moment_of_creation_leaves_a_state_the_command_accepts(tmp_path):
    """Kill `evolve` at increasing delays after it starts; whatever it left, the same
    command (or --resume once a store exists) finishes the experiment."""
    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "evolve",
        "--config",
        str(SMOKE),
        "--workers",
        "1",
        "--quiet",
        "--runs",
        "1",
        "--generations",
        "1",
    ]
    reference = tmp_path / "reference"
    succeeded(run(*cmd[3:], "--out", reference))
    seen = set()
    for k in range(6):
        out = tmp_path / f"k{k}"
        proc = subprocess.Popen(
            [*cmd, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        deadline = time.monotonic() + 60
        while not out.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.001)
        time.sleep(0.008 * k)
        proc.kill()
        proc.wait()
        seen.add(tuple(sorted(p.name for p in out.iterdir())) if out.exists() else ())
        again = run(*cmd[3:], "--out", out)
        if again.exit_code != 0:
            one_line_error(again, "already holds an experiment")
            succeeded(run("evolve", "--out", out, "--resume", "--quiet", "--workers", "1"))
        assert store_rows(out)["individuals"] == store_rows(reference)["individuals"]
    assert len(seen) >= 2, seen  # the kills met more than one state


def test_a_kill_during_force_is_cleaned_up_by_the_next_run(healthy):
    parent = healthy.parent
    before = tree_snapshot(healthy)
    # killed while building the new experiment aside
    (parent / f".{healthy.name}.new-999999999").mkdir()
    # killed between its two renames: the old experiment is aside, none in place
    healthy.rename(parent / f".{healthy.name}.old-999999998")
    result = run("evolve", "--out", healthy, "--resume", "--quiet")
    succeeded(result)
    kept = {name for name in before if not name.endswith(("-wal", "-shm"))}
    assert kept <= set(tree_snapshot(healthy))
    assert sorted(p.name for p in parent.iterdir() if p.name.startswith(".")) == []


# -- runs a kill left unfinished ---------------------------------------------------------


def _interrupt(directory: Path, run_key: str) -> None:
    """What a kill during the last generations of ``run_key`` leaves: the run unfinished."""
    with ExperimentDir.open(directory, readonly=False) as exp:
        exp.store._db.execute(
            "UPDATE runs SET status = 'running', best_fitness = NULL WHERE run_key = ?",
            (run_key,),
        )


def test_an_unfinished_healthy_experiment_needs_allow_partial(healthy, tmp_path):
    _interrupt(healthy, "run-01")
    grammar = (healthy / "grammar.json").read_bytes()
    one_line_error(
        run("learn-grammar", "--from", healthy, "-q"), "1 of 2 runs", "run-01", "--allow-partial"
    )
    one_line_error(adapt_smoke(healthy, tmp_path / "a"), "1 of 2 runs", "--allow-partial")
    assert (healthy / "grammar.json").read_bytes() == grammar
    assert not (tmp_path / "a").exists()
    succeeded(run("learn-grammar", "--from", healthy, "-q", "--allow-partial"))
    assert len(json.loads((healthy / "grammar.json").read_text())["programs"]) == 1
    succeeded(adapt_smoke(healthy, tmp_path / "a", "--allow-partial"))


def test_report_on_a_run_killed_before_its_first_generation(healthy):
    with ExperimentDir.open(healthy, readonly=False) as exp:  # run-01 killed in generation 0
        exp.store._db.execute("DELETE FROM individuals WHERE run_key = 'run-01'")
        exp.store._db.execute("DELETE FROM generations WHERE run_key = 'run-01'")
        exp.store._db.execute("UPDATE runs SET status = 'running' WHERE run_key = 'run-01'")
    succeeded(run("report", healthy))
    summary = json.loads((healthy / "summary.json").read_text())
    assert [r.get("status") for r in summary["runs"]] == [None, "unfinished"]
    assert summary["finished_runs"] == 1


# -- Ctrl-C while the commands are imported ----------------------------------------------


def test_ctrl_c_during_start_up_is_one_line():
    # `evolve --help` spends its time importing the command's module and what it needs
    cmd = [sys.executable, "-c", "from snakegp.main import main; main()", "evolve", "--help"]

    def start():
        # The default SIGINT disposition (a job of a shell without job control ignores it).
        return subprocess.Popen(
            cmd,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            preexec_fn=lambda: signal.signal(  # noqa: PLW1509
                signal.SIGINT, signal.SIG_DFL
            ),
        )

    t0 = time.monotonic()
    proc = start()
    proc.communicate()
    took = time.monotonic() - t0
    interrupted = 0
    for k in range(5):
        proc = start()
        time.sleep(took * (0.3 + 0.12 * k))
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate()
        assert "Traceback" not in err, err
        assert len(err.strip().splitlines()) <= 1, err
        # -SIGINT: the signal came while Python was exiting (its handler reset), silently
        assert proc.returncode in (0, 130, -signal.SIGINT), (proc.returncode, err)
        interrupted += proc.returncode == 130
    assert interrupted >= 1
