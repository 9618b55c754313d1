"""Commands that write refuse what is not theirs (an --out that is, holds or lies inside
what they read, a file they did not write, a resume with other inputs), and --force
keeps the old experiment until the new one has committed a generation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import uuid

from cli_helpers import fresh_module
from hardening_helpers import SMOKE, adapt_smoke, one_line_error, run, succeeded, tree_snapshot
from store_helpers import committed_generations, store_rows

from snakebot.store.directory import ExperimentDir

QUIET = ["--workers", "1", "--quiet"]


def files(directory):
    return {k: v for k, v in tree_snapshot(directory).items() if not k.endswith(("-wal", "-shm"))}


def test_adapt_never_writes_over_the_experiment_it_reads(healthy):
    before = tree_snapshot(healthy)
    for out in (healthy, healthy / "adapt", healthy.parent, healthy / "." / "best" / ".."):
        for extra in ((), ("--force",)):
            one_line_error(adapt_smoke(healthy, out, *extra), "overlap")
    assert tree_snapshot(healthy) == before
    assert not (healthy / "adapt").exists()


def test_adapt_refuses_an_out_that_is_a_symlink_to_its_from(healthy, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(healthy)
    before = tree_snapshot(healthy)
    one_line_error(adapt_smoke(healthy, link, "--force"), "overlap")
    assert tree_snapshot(healthy) == before


def test_learn_grammar_refuses_an_adaptation_directory(healthy, tmp_path):
    sweep = tmp_path / "ad"
    done = run(
        "adapt", "--from", healthy, "--out", sweep, "--runs", "1", "--generations", "1", *QUIET
    )
    assert done.exit_code == 0, done.output
    before = files(sweep)
    one_line_error(run("learn-grammar", "--from", sweep, "-q"), "adapt experiment", "evolve")
    assert files(sweep) == before  # the G* the sweep used is untouched


def test_learn_grammar_never_writes_into_another_experiment(healthy, healthy_master, tmp_path):
    other = tmp_path / "other"
    import shutil

    shutil.copytree(healthy_master, other)
    before = files(other)
    one_line_error(
        run("learn-grammar", "--from", healthy, "--out", other / "grammar", "-q"),
        "lies in the experiment",
    )
    one_line_error(
        run("learn-grammar", "--from", healthy, "--out", other / "sub" / "g", "-q"),
        "lies in the experiment",
    )
    assert files(other) == before
    one_line_error(run("learn-grammar", "--from", healthy, "--out", ""), "--out is empty")


def test_a_refused_out_is_left_as_it_was(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    one_line_error(run("evolve", "--config", SMOKE, "--out", foreign, "--quiet"), "not empty")
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]  # no lock file left


def test_replay_does_not_overwrite_without_force(healthy, tmp_path):
    out = tmp_path / "a.gif"
    out.write_bytes(b"mine")
    args = ("replay", "--from", healthy, "--run", "run-00", "--frames", "2", "--out", out)
    one_line_error(run(*args), "exists", "--force")
    assert out.read_bytes() == b"mine"
    succeeded(run(*args, "--force"))
    assert out.read_bytes()[:3] == b"GIF"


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
        [
            sys.executable,
            "-m",
            "snakegp.main",
            "evolve",
            "--config",
            str(SMOKE),
            "--out",
            str(healthy),
            "--force",
            *QUIET,
            "--set",
            f"evolution.initialization={name}:init",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        stdin=subprocess.DEVNULL,
        preexec_fn=lambda: __import__("signal").signal(2, __import__("signal").SIG_DFL),
    )
    assert done.returncode == 130, done.stderr[-2000:]
    line = done.stderr.strip().splitlines()[-1]
    assert "kept as it was" in line and "--resume" not in line, line
    assert files(healthy) == before
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


INTERRUPTING_LATER = """\
import os
import signal

from snakebot.evolution.operators import tournament_selection


def select(fitness, rng, evo, /):
    os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C while breeding generation 1: 0 is committed
    return tournament_selection(fitness, rng, evo)
"""


def test_ctrl_c_of_force_after_its_first_commit_keeps_the_new_experiment(healthy, tmp_path):
    # The first commit swapped the new experiment in and removed the old one: the
    # clean-up of Ctrl-C must keep the directory it replaced, and say it can be resumed
    # (before that commit, the half-made new one is what goes: the test above).
    name = f"ctrl_c_{uuid.uuid4().hex[:8]}"
    (tmp_path / f"{name}.py").write_text(INTERRUPTING_LATER)
    old = files(healthy)
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakegp.main",
            "evolve",
            "--config",
            str(SMOKE),
            "--out",
            str(healthy),
            "--force",
            *QUIET,
            "--set",
            "runs=1",
            "--set",
            "evolution.max_generations=1",
            "--set",
            f"evolution.selection={name}:select",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        stdin=subprocess.DEVNULL,
        preexec_fn=lambda: __import__("signal").signal(2, __import__("signal").SIG_DFL),
    )
    assert done.returncode == 130, done.stderr[-2000:]
    line = done.stderr.strip().splitlines()[-1]
    assert "every committed generation is kept" in line and "--resume" in line, line
    assert committed_generations(healthy) == 1
    with ExperimentDir.open(healthy) as exp:  # the new experiment (one run), not the old
        assert [r.key for r in exp.store.runs()] == ["run-00"]
    assert files(healthy) != old
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


def test_a_replacement_by_an_earlier_command_is_not_this_ones(healthy, tmp_path, monkeypatch):
    # Two commands in one process (a notebook, a test): what the first replaced is none of
    # the second's business, whose Ctrl-C before its first commit keeps the old experiment.
    succeeded(
        run(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            healthy,
            "--force",
            *QUIET,
            "--set",
            "runs=1",
            "--set",
            "evolution.max_generations=0",
        )
    )
    name = fresh_module(tmp_path, monkeypatch, "ctrl_c", INTERRUPTED_IN_PROCESS)
    before = files(healthy)
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        *QUIET,
        "--set",
        f"evolution.initialization={name}:init",
    )
    assert result.exit_code == 130, (result.output, result.exception)
    assert "kept as it was" in result.stderr.strip().splitlines()[-1], result.stderr
    assert files(healthy) == before
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


#: Ctrl-C as the entry point meets it, without a signal (the test's own process).
INTERRUPTED_IN_PROCESS = """\
def init(grammar, rng, n, limits, /):
    raise KeyboardInterrupt
"""


def test_a_failed_exports_leftover_does_not_block_force(healthy, tmp_path):
    (healthy / ".export.new-999999999").mkdir()  # what an export killed on a full disk left
    (healthy / ".summary.json.tmp").write_text("{")
    done = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=0",
        *QUIET,
    )
    assert done.exit_code == 0, done.output
    assert not (healthy / ".export.new-999999999").exists()


def test_force_replaces_once_the_new_experiment_committed(healthy, tmp_path):
    done = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=1",
        *QUIET,
    )
    assert done.exit_code == 0, done.output
    from snakebot.store.directory import ExperimentDir

    with ExperimentDir.open(healthy) as exp:
        assert [r.key for r in exp.store.runs()] == ["run-00"]
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(f".{healthy.name}.")]


def test_force_on_a_symlinked_out_replaces_where_it_points(healthy, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(healthy)
    succeeded(
        run(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            link,
            "--force",
            "--quiet",
            "--runs",
            "1",
            "--workers",
            "1",
        )
    )
    assert link.is_symlink() and link.resolve() == healthy.resolve()
    assert json.loads((healthy / "summary.json").read_text())["finished_runs"] == 1
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_adapt_resume_with_another_grammar_is_refused(healthy, tmp_path):
    sweep = tmp_path / "ad"
    done = run(
        "adapt", "--from", healthy, "--out", sweep, "--runs", "1", "--generations", "1", *QUIET
    )
    assert done.exit_code == 0, done.output
    other = tmp_path / "other"
    assert (
        run("learn-grammar", "--from", healthy, "--smoothing", "1", "--out", other, "-q").exit_code
        == 0
    )
    before = files(sweep)
    result = run(
        "adapt",
        "--from",
        healthy,
        "--out",
        sweep,
        "--resume",
        "--grammar",
        other.with_suffix(".json"),
        *QUIET,
    )
    one_line_error(result, "--gstar", "not the G* the sweep started with")
    assert files(sweep) == before


def test_adapt_resume_keeps_the_segments_the_sweep_started_on(healthy, tmp_path):
    reference = tmp_path / "reference"
    succeeded(adapt_smoke(healthy, reference, "--segments", "1,2"))
    out = tmp_path / "a"
    succeeded(adapt_smoke(healthy, out, "--segments", "1,2"))
    with ExperimentDir.open(out, readonly=False) as exp:  # as if killed after generation 0
        exp.store._db.execute("DELETE FROM generations WHERE generation > 0")
        exp.store._db.execute("DELETE FROM individuals WHERE generation > 0")
        exp.store._db.execute("UPDATE runs SET status = 'running'")
    before = store_rows(out)
    for segments in ("3,10", "1,3"):  # the evenly spread ones, another choice
        resumed = run(
            "adapt", "--from", healthy, "--out", out, "--resume", "--quiet", "--segments", segments
        )
        one_line_error(resumed, "started on damage 2: segments 1,2")
    assert store_rows(out) == before
    # Without --segments (as Ctrl-C's hint says) it resumes on the segments it began with.
    result = succeeded(
        run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet", "--workers", "1")
    )
    assert "segments 1, 2" in result.stdout
    assert {r.damaged for r in ExperimentDir.open(out).store.runs()} == {(1, 2)}
    assert store_rows(out)["individuals"] == store_rows(reference)["individuals"]


def test_an_emptied_config_yaml_on_resume_is_named_not_a_config_never_given(tmp_path):
    out = tmp_path / "exp"
    made = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--quiet",
        "--set",
        "evolution.max_generations=1",
        "--set",
        "runs=1",
    )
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
