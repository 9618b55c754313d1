"""What the file system refuses (a name too long, a read-only medium, a full disk, a
file where a folder goes) is one line naming the path and the reason, and changes
nothing."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest
from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot

#: A path component no file system accepts (NAME_MAX is 255 bytes everywhere).
LONG = "x" * 300


# -- names longer than a file system allows ----------------------------------------------


def test_a_name_too_long_is_one_line(healthy, tmp_path):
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


# -- a file system of its own: read-only, or full ----------------------------------------


@pytest.fixture
def mounted(healthy, tmp_path):
    """A copy of the healthy experiment on a file system of its own, 20 MB (mounting
    one needs privileges: skipped without them)."""
    mount = tmp_path / "fs"
    mount.mkdir()
    tmpfs = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=20m", "tmpfs", str(mount)], capture_output=True
    )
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


def test_a_read_only_experiment_is_one_line(read_only):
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


def test_a_full_disk_during_force_says_so(mounted):
    before = tree_snapshot(mounted)
    fill = mounted.parent / "fill"
    for keep_kib in (0, 8, 16, 32, 48):  # less than a new store needs
        fill.unlink(missing_ok=True)
        free = os.statvfs(mounted).f_bavail * os.statvfs(mounted).f_frsize
        with fill.open("wb") as fh:
            fh.truncate(0)
            fh.write(b"\0" * max(0, free - keep_kib * 1024))
        result = run(
            "evolve", "--config", SMOKE, "--out", mounted, "--force", "--quiet", "--workers", "1"
        )
        one_line_error(result, "no space left on")
        assert tree_snapshot(mounted) == before
        assert sorted(p.name for p in mounted.parent.iterdir()) == ["fill", "h"]


# -- a file where a folder goes ----------------------------------------------------------


def test_a_file_where_a_folder_goes_is_one_line(healthy):
    for folder in ("best", "figures"):
        copy = healthy.parent / f"h-{folder}"
        shutil.copytree(healthy, copy)
        shutil.rmtree(copy / folder)
        (copy / folder).write_text("mine")
        one_line_error(run("report", copy), f"{folder}: File exists")
        assert (copy / folder).read_text() == "mine"
