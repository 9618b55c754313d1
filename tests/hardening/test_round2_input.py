"""Hardening, second round: resources, tracebacks and messages (cases i9, i11, i12,
i14-i20), as a user meets them."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import yaml
from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot

from snakebot.store.directory import ExperimentDir

#: A path component no file system accepts (NAME_MAX is 255 bytes everywhere).
LONG = "x" * 300


def _ok(result):
    assert result.exit_code == 0, (result.output, result.exception)
    return result


# -- case i9: worker processes and sizes bounded by the machine ---------------------------


def test_i9_workers_are_bounded_by_the_cores(tmp_path):
    limit = 4 * len(os.sched_getaffinity(0))  # the documented 4 per core snakegp may use
    out = tmp_path / "e"
    for command in (
        ("evolve", "--config", SMOKE, "--out", out, "--quiet"),
        ("reproduce", "--config", SMOKE, "--out", out, "--quiet"),
        ("evolve", "--config", SMOKE, "--out", out, "--quiet", "--dask", "local"),
    ):
        one_line_error(run(*command, "--workers", limit + 1), f"at most {limit} local worker")
        assert not out.exists()
    one_line_error(run("bench", "--workers", f"1,{limit + 1}", "--dask", "none"),
                   f"at most {limit} local worker")  # fmt: skip
    one_line_error(run("bench", "--workers", "100000", "--dask", "none"), "local worker")
    one_line_error(run("bench", "--programs", "99999999999"), "--programs must be in 1..")
    one_line_error(run("bench", "--evolve-population", "1"), "--evolve-population")
    one_line_error(run("bench", "--evolve-generations", "99999999999"), "--evolve-generations")


# -- case i11: names longer than a file system allows ------------------------------------


def test_i11_a_name_too_long_is_one_line(healthy, tmp_path):
    long = tmp_path / LONG
    for command in (
        ("evolve", "--config", SMOKE, "--out", long, "--quiet", "--workers", "1"),
        ("adapt", "--from", healthy, "--config", SMOKE, "--out", long, "--quiet"),
        ("reproduce", "--config", SMOKE, "--out", long, "--quiet"),
        ("report", long),
        ("export", long),
        ("learn-grammar", "--from", long),
        ("learn-grammar", "--from", healthy, "--out", healthy / LONG),
        ("replay", "--from", healthy, "--run", "run-00", "--out", f"{long}.gif"),
        ("analyze", "--from", long),
        ("analyze", "--program", healthy / "best" / "run-00.sexp", "--out", long),
        ("bench", "--out", long, "--programs", "1"),
        ("evolve", "--config", tmp_path / f"{LONG}.yaml", "--out", tmp_path / "e"),
    ):
        line = one_line_error(run(*command))
        assert "Traceback" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h"]


# -- case i12: a read-only experiment folder ---------------------------------------------


@pytest.fixture
def mounted(healthy, tmp_path):
    """A copy of the healthy experiment on a file system of its own, 20 MB (mounting
    one needs privileges: skipped without them)."""
    mount = tmp_path / "fs"
    mount.mkdir()
    tmpfs = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=20m", "tmpfs", str(mount)],
                           capture_output=True)  # fmt: skip
    if tmpfs.returncode != 0:
        pytest.skip("mounting a file system needs privileges this test run lacks")
    try:
        shutil.copytree(healthy, mount / "h")
        yield mount / "h"
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


@pytest.fixture
def read_only(mounted):
    subprocess.run(["mount", "-o", "remount,ro", str(mounted.parent)], check=True)
    return mounted


def test_i12_a_read_only_experiment_is_one_line(read_only):
    before = tree_snapshot(read_only)
    for command in (
        ("report", read_only),
        ("report", read_only, "--html"),
        ("export", read_only),
        ("learn-grammar", "--from", read_only, "-q"),
        ("analyze", "--from", read_only),
    ):
        assert "read-only" in one_line_error(run(*command)).lower()
    assert tree_snapshot(read_only) == before


# -- case i18: a full disk during --force --------------------------------------------------


def test_i18_a_full_disk_during_force_says_so(mounted):
    before = tree_snapshot(mounted)
    fill = mounted.parent / "fill"
    for keep_kib in (0, 8, 16, 32, 48):  # less than a new store needs
        fill.unlink(missing_ok=True)
        free = os.statvfs(mounted).f_bavail * os.statvfs(mounted).f_frsize
        with fill.open("wb") as fh:
            fh.truncate(0)
            fh.write(b"\0" * max(0, free - keep_kib * 1024))
        result = run("evolve", "--config", SMOKE, "--out", mounted, "--force", "--quiet",
                     "--workers", "1")  # fmt: skip
        one_line_error(result, "no space left on")
        assert tree_snapshot(mounted) == before
        assert sorted(p.name for p in mounted.parent.iterdir()) == ["fill", "h"]


# -- case i14: a run killed before its first generation ----------------------------------


def test_i14_report_on_a_run_with_no_generation(healthy):
    with ExperimentDir.open(healthy, readonly=False) as exp:  # run-01 killed in generation 0
        exp.store._db.execute("DELETE FROM individuals WHERE run_key = 'run-01'")
        exp.store._db.execute("DELETE FROM generations WHERE run_key = 'run-01'")
        exp.store._db.execute("UPDATE runs SET status = 'running' WHERE run_key = 'run-01'")
    _ok(run("report", healthy))
    summary = json.loads((healthy / "summary.json").read_text())
    assert [r.get("status") for r in summary["runs"]] == [None, "unfinished"]
    assert summary["finished_runs"] == 1


# -- case i15: a YAML complex key --------------------------------------------------------


@pytest.mark.parametrize("text", ["? [a, b]\n: 1\n", "notes:\n  ? {x: 1}\n  : 2\n"])
def test_i15_a_complex_yaml_key_is_one_line(tmp_path, text):
    config = tmp_path / "c.yaml"
    config.write_text(SMOKE.read_text() + text)
    one_line_error(run("evolve", "--config", config, "--out", tmp_path / "e", "--quiet"),
                   "not a name")  # fmt: skip
    one_line_error(run("simulate", "--serpenoid", "0.5,0.25,0.3,0.7,1.5", "--config", config),
                   "not a name")  # fmt: skip
    assert not (tmp_path / "e").exists()


# -- case i16: Ctrl-C while the commands are imported ------------------------------------


def test_i16_ctrl_c_during_start_up_is_one_line():
    # `evolve --help` spends its time importing the command's module and what it needs
    cmd = [sys.executable, "-c", "from snakegp.main import main; main()", "evolve", "--help"]

    def start():
        # The default SIGINT disposition (a job of a shell without job control ignores it).
        return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, preexec_fn=lambda: signal.signal(  # noqa: PLW1509
                                    signal.SIGINT, signal.SIG_DFL))  # fmt: skip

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


# -- cases i17, i19, i20: messages ---------------------------------------------------------


def test_i17_resume_names_real_options_and_reads_the_stored_config(healthy):
    config = healthy / "config.yaml"
    config.write_text(config.read_text().replace("seed: 3", "seed: 5"))
    line = one_line_error(run("evolve", "--out", healthy, "--resume", "--quiet"), "'seed'")
    assert "--batch-size" not in line
    config.unlink()  # the store holds the config: a resume needs no config.yaml
    _ok(run("evolve", "--out", healthy, "--resume", "--quiet"))
    _ok(run("report", healthy))


def test_i19_no_arguments_prints_the_help():
    result = run()
    assert result.exit_code == 0
    assert "Usage:" in result.stdout and "Error" not in result.output


def test_i20_report_on_a_file_says_it_is_a_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("mine")
    for command in (("report", path), ("export", path), ("top", path)):
        one_line_error(run(*command), "not a directory")
    assert path.read_text() == "mine"


def test_config_keys_need_not_be_strings_to_fail_cleanly(tmp_path):
    config = tmp_path / "c.yaml"
    data = yaml.safe_load(SMOKE.read_text())
    data[7] = "seven"
    config.write_text(yaml.safe_dump(data))
    one_line_error(run("evolve", "--config", config, "--out", tmp_path / "e", "--quiet"))


# -- found in this round's own hostile cases -------------------------------------------


def test_own_a_file_where_a_folder_goes_is_one_line(healthy):
    for folder in ("best", "figures"):
        copy = healthy.parent / f"h-{folder}"
        shutil.copytree(healthy, copy)
        shutil.rmtree(copy / folder)
        (copy / folder).write_text("mine")
        one_line_error(run("report", copy), f"{folder}: File exists")
        assert (copy / folder).read_text() == "mine"


def test_own_a_config_that_never_ends_is_refused(tmp_path):
    # /dev/zero is a path like any other: reading it whole would never end
    one_line_error(run("evolve", "--config", "/dev/zero", "--out", tmp_path / "e"),
                   "is a device")  # fmt: skip
    assert not (tmp_path / "e").exists()


def test_own_a_refused_out_is_left_as_it_was(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    one_line_error(run("evolve", "--config", SMOKE, "--out", foreign, "--quiet"), "not empty")
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]  # no lock file left


def test_own_bench_checks_its_out_before_timing(tmp_path):
    one_line_error(run("bench", "--out", tmp_path / "none" / "b.json", "--programs", "1",
                       "--dask", "none", "--workers", "1"), "no directory")  # fmt: skip


def test_own_a_pipeline_config_that_is_not_yaml(tmp_path):
    out = tmp_path / "p"
    out.mkdir()
    (out / "config.yaml").write_text("{{{")
    one_line_error(run("reproduce", "--config", SMOKE, "--out", out, "--quiet"),
                   "not valid YAML")  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml"]


def test_own_learn_grammar_into_an_experiment_takes_its_lock(healthy):
    grammar = (healthy / "grammar.json").read_bytes()
    with ExperimentDir.open(healthy, readonly=False):  # an evolve or reproduce writing it
        one_line_error(run("learn-grammar", "--from", healthy, "-q", "--smoothing", "1"),
                       "in use by snakegp")  # fmt: skip
    assert (healthy / "grammar.json").read_bytes() == grammar
