"""Commands that write refuse what is not theirs, and --force keeps the old experiment
until the new one has committed a generation."""

from __future__ import annotations

import os
import subprocess
import sys
import uuid

from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot

QUIET = ["--workers", "1", "--quiet"]


def files(directory):
    return {k: v for k, v in tree_snapshot(directory).items() if not k.endswith(("-wal", "-shm"))}


def test_learn_grammar_refuses_an_adaptation_directory(healthy, tmp_path):
    sweep = tmp_path / "ad"
    done = run("adapt", "--from", healthy, "--out", sweep, "--runs", "1", "--generations", "1",
               *QUIET)  # fmt: skip
    assert done.exit_code == 0, done.output
    before = files(sweep)
    one_line_error(run("learn-grammar", "--from", sweep, "-q"), "adapt experiment", "evolve")
    assert files(sweep) == before  # the G* the sweep used is untouched


def test_learn_grammar_never_writes_into_another_experiment(healthy, healthy_master, tmp_path):
    other = tmp_path / "other"
    import shutil

    shutil.copytree(healthy_master, other)
    before = files(other)
    one_line_error(run("learn-grammar", "--from", healthy, "--out", other / "grammar", "-q"),
                   "lies in the experiment")  # fmt: skip
    one_line_error(run("learn-grammar", "--from", healthy, "--out", other / "sub" / "g", "-q"),
                   "lies in the experiment")  # fmt: skip
    assert files(other) == before
    one_line_error(run("learn-grammar", "--from", healthy, "--out", ""), "--out is empty")


INTERRUPTING = """\
import os
import signal


def init(grammar, rng, n, limits, /):
    os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, as it comes, before the first commit
    raise AssertionError("not reached")
"""


def test_ctrl_c_of_force_before_its_first_commit_keeps_the_old_experiment(healthy, tmp_path):
    name = f"ctrl_c_{uuid.uuid4().hex[:8]}"
    (tmp_path / f"{name}.py").write_text(INTERRUPTING)
    before = files(healthy)
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    done = subprocess.run(
        [sys.executable, "-m", "snakegp.main", "evolve", "--config", str(SMOKE), "--out",
         str(healthy), "--force", *QUIET, "--set", f"evolution.initialization={name}:init"],
        capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL,
        preexec_fn=lambda: __import__("signal").signal(2, __import__("signal").SIG_DFL),
    )  # fmt: skip
    assert done.returncode == 130, done.stderr[-2000:]
    line = done.stderr.strip().splitlines()[-1]
    assert "kept as it was" in line and "--resume" not in line, line
    assert files(healthy) == before
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


def test_a_failed_exports_leftover_does_not_block_force(healthy, tmp_path):
    (healthy / ".export.new-999999999").mkdir()  # what an export killed on a full disk left
    (healthy / ".summary.json.tmp").write_text("{")
    done = run("evolve", "--config", SMOKE, "--out", healthy, "--force", "--set", "runs=1",
               "--set", "evolution.max_generations=0", *QUIET)  # fmt: skip
    assert done.exit_code == 0, done.output
    assert not (healthy / ".export.new-999999999").exists()


def test_force_replaces_once_the_new_experiment_committed(healthy, tmp_path):
    done = run("evolve", "--config", SMOKE, "--out", healthy, "--force", "--set", "runs=1",
               "--set", "evolution.max_generations=1", *QUIET)  # fmt: skip
    assert done.exit_code == 0, done.output
    from snakebot.store.directory import ExperimentDir

    with ExperimentDir.open(healthy) as exp:
        assert [r.key for r in exp.store.runs()] == ["run-00"]
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


def test_adapt_resume_with_another_grammar_is_refused(healthy, tmp_path):
    sweep = tmp_path / "ad"
    done = run("adapt", "--from", healthy, "--out", sweep, "--runs", "1", "--generations", "1",
               *QUIET)  # fmt: skip
    assert done.exit_code == 0, done.output
    other = tmp_path / "other"
    assert run("learn-grammar", "--from", healthy, "--smoothing", "1", "--out", other,
               "-q").exit_code == 0  # fmt: skip
    before = files(sweep)
    result = run("adapt", "--from", healthy, "--out", sweep, "--resume", "--grammar",
                 other.with_suffix(".json"), *QUIET)  # fmt: skip
    one_line_error(result, "--gstar", "not the G* the sweep started with")
    assert files(sweep) == before


def test_an_emptied_config_yaml_on_resume_is_named_not_a_config_never_given(tmp_path):
    out = tmp_path / "exp"
    made = run("evolve", "--config", SMOKE, "--out", out, "--quiet",
               "--set", "evolution.max_generations=1", "--set", "runs=1")  # fmt: skip
    assert made.exit_code == 0, made.output
    (out / "config.yaml").write_text("")

    def kept(directory):  # SQLite's own -wal/-shm of a reading connection aside
        return {
            k: v for k, v in tree_snapshot(directory).items() if not k.endswith(("-wal", "-shm"))
        }

    before = kept(out)
    line = one_line_error(run("evolve", "--out", out, "--resume"), "config.yaml", "started with")
    assert "--config" not in line  # none was given
    assert kept(out) == before
    (out / "config.yaml").unlink()  # the store keeps the config the experiment started with
    assert run("evolve", "--out", out, "--resume", "--quiet").exit_code == 0


def test_a_full_disk_names_the_absolute_path_and_its_own_mount_point(tmp_path, monkeypatch):
    import errno
    from pathlib import Path

    from snakebot.errors import OutputError

    monkeypatch.chdir(tmp_path)
    message = str(OutputError.of(OSError(errno.ENOSPC, "No space left on device"), Path(".")))
    assert message.endswith(f"while writing {tmp_path}")
    mount = Path(message.removeprefix("no space left on ").split(" while writing ")[0])
    assert mount.is_mount() and tmp_path.resolve().is_relative_to(mount)
    assert [p for p in [tmp_path.resolve(), *tmp_path.resolve().parents] if p.is_mount()][
        0
    ] == mount
