"""Issue 24, data loss and wedged states (items 1, 2, 3, 5, 6, 7, 10, 21), as a user meets them."""

from __future__ import annotations

import json
import subprocess
import sys
import time

from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot
from store_helpers import store_rows

from snakebot.store.directory import ExperimentDir


def _ok(result):
    assert result.exit_code == 0, (result.output, result.exception)
    return result


def _adapt(healthy, out, *extra):
    return run("adapt", "--from", healthy, "--config", SMOKE, "--out", out, "--workers", "1",
               "--quiet", *extra)  # fmt: skip


# -- item 1: an --out that is, holds or lies inside --from ------------------------------


def test_i1_adapt_never_writes_over_the_experiment_it_reads(healthy):
    before = tree_snapshot(healthy)
    for out in (healthy, healthy / "adapt", healthy.parent, healthy / "." / "best" / ".."):
        for extra in ((), ("--force",)):
            one_line_error(_adapt(healthy, out, *extra), "overlap")
    assert tree_snapshot(healthy) == before
    assert not (healthy / "adapt").exists()


def test_i1_a_symlink_to_the_healthy_experiment_is_the_same_directory(healthy, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(healthy)
    before = tree_snapshot(healthy)
    one_line_error(_adapt(healthy, link, "--force"), "overlap")
    assert tree_snapshot(healthy) == before


# -- item 2: --resume with other segments ----------------------------------------------


def test_i2_resume_keeps_the_segments_the_sweep_started_on(healthy, tmp_path):
    reference = tmp_path / "reference"
    _ok(_adapt(healthy, reference, "--segments", "3,10"))
    out = tmp_path / "a"
    _ok(_adapt(healthy, out, "--segments", "3,10", "--generations", "2"))
    with ExperimentDir.open(out, readonly=False) as exp:  # as if killed after generation 0
        exp.store._db.execute("DELETE FROM generations WHERE generation > 0")
        exp.store._db.execute("DELETE FROM individuals WHERE generation > 0")
        exp.store._db.execute("UPDATE runs SET status = 'running'")
    before = store_rows(out)
    for segments in ("1,2", "3,11"):
        one_line_error(run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet",
                           "--segments", segments), "segments 3,10")  # fmt: skip
    assert store_rows(out) == before
    # Without --segments (as Ctrl-C's hint says) or with the same ones, it resumes.
    _ok(run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet", "--workers", "1"))
    assert {r.damaged for r in ExperimentDir.open(out).store.runs()} == {(3, 10)}
    assert store_rows(out)["individuals"] == store_rows(reference)["individuals"]


def test_i2_resume_after_hand_chosen_segments_uses_them(healthy, tmp_path):
    out = tmp_path / "a"
    _ok(_adapt(healthy, out, "--segments", "1,2"))
    with ExperimentDir.open(out, readonly=False) as exp:
        exp.store._db.execute("DELETE FROM generations WHERE generation > 0")
        exp.store._db.execute("DELETE FROM individuals WHERE generation > 0")
        exp.store._db.execute("UPDATE runs SET status = 'running'")
    result = _ok(run("adapt", "--from", healthy, "--out", out, "--resume", "--quiet",
                     "--workers", "1"))  # fmt: skip
    assert "segments 1, 2" in result.stdout
    runs = ExperimentDir.open(out).store.runs()
    assert {r.damaged for r in runs} == {(1, 2)}


# -- item 10 and 21: kills while an experiment is created or replaced -------------------


def test_i10_a_creation_killed_before_its_store_existed_is_finished_by_a_rerun(tmp_path):
    out = tmp_path / "e"
    out.mkdir()
    (out / ".snakegp.lock").write_text("12345\n")
    (out / "config.yaml").write_text("half")
    (out / ".store.sqlite.new").write_bytes(b"SQLite format 3\x00" + b"\x00" * 80)
    _ok(run("evolve", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet", "--runs", "1"))
    assert not (out / ".store.sqlite.new").exists()
    assert json.loads((out / "summary.json").read_text())["finished_runs"] == 1


def test_i10_sigkill_at_every_moment_of_creation_leaves_a_state_the_command_accepts(tmp_path):
    """Kill `evolve` at increasing delays after it starts; whatever it left, the same
    command (or --resume once a store exists) finishes the experiment."""
    cmd = [sys.executable, "-m", "snakegp.main", "evolve", "--config", str(SMOKE), "--workers",
           "1", "--quiet", "--runs", "1", "--generations", "1"]  # fmt: skip
    reference = tmp_path / "reference"
    _ok(run(*cmd[3:], "--out", reference))
    seen = set()
    for k in range(12):
        out = tmp_path / f"k{k}"
        proc = subprocess.Popen([*cmd, "--out", str(out)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        deadline = time.monotonic() + 60
        while not out.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.001)
        time.sleep(0.004 * k)
        proc.kill()
        proc.wait()
        seen.add(tuple(sorted(p.name for p in out.iterdir())) if out.exists() else ())
        again = run(*cmd[3:], "--out", out)
        if again.exit_code != 0:
            one_line_error(again, "already holds an experiment")
            _ok(run("evolve", "--out", out, "--resume", "--quiet", "--workers", "1"))
        assert store_rows(out)["individuals"] == store_rows(reference)["individuals"]
    assert len(seen) >= 2, seen  # the kills met more than one state


def test_i21_a_kill_during_force_is_cleaned_up_by_the_next_run(healthy):
    parent = healthy.parent
    before = tree_snapshot(healthy)
    # killed while building the new experiment aside
    (parent / f".{healthy.name}.new-999999999").mkdir()
    # killed between its two renames: the old experiment is aside, none in place
    healthy.rename(parent / f".{healthy.name}.old-999999998")
    result = run("evolve", "--out", healthy, "--resume", "--quiet")
    _ok(result)
    kept = {name for name in before if not name.endswith(("-wal", "-shm"))}
    assert kept <= set(tree_snapshot(healthy))
    assert sorted(p.name for p in parent.iterdir() if p.name.startswith(".")) == []


def test_i21_force_on_a_symlinked_out_replaces_where_it_points(healthy, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(healthy)
    _ok(run("evolve", "--config", SMOKE, "--out", link, "--force", "--quiet", "--runs", "1",
            "--workers", "1"))  # fmt: skip
    assert link.is_symlink() and link.resolve() == healthy.resolve()
    assert json.loads((healthy / "summary.json").read_text())["finished_runs"] == 1
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []
