"""One mechanism replaces a directory (an export, an experiment under --force): built aside
as ``.NAME.new-PID``, swapped in by two renames (the old one at ``.NAME.old-PID``), and
what a killed replacement left undone by the next one.

The chosen semantics of whose leftovers recovery touches: those of a process that is
gone. This process counts as alive, so recovery never removes a replacement it is still
building (an experiment made aside until its first commit); a replacement clears this
process's own ``new`` and ``old`` names itself, since it replaces one target at a time.
"""

from __future__ import annotations

import os

import pytest

from snakebot.errors import OutputError
from snakebot.store import directory
from snakebot.store.files import (
    aside,
    process_alive,
    recover_siblings,
    replace_directory,
    swap_in,
)

DEAD = 2**22 + 12345  # above the kernel's pid_max default: no such process


def _fill_with(name: str, text: str):
    def fill(new):
        (new / name).write_text(text)

    return fill


def _siblings(target):
    return sorted(p.name for p in target.parent.iterdir() if p.name.startswith("."))


def test_this_process_is_alive_a_gone_one_is_not():
    assert process_alive(os.getpid())
    assert not process_alive(DEAD)
    assert process_alive(1)  # init: another user's process is alive too


def test_the_experiment_directory_uses_the_one_recovery():
    assert directory.recover_siblings is recover_siblings
    assert not hasattr(directory, "_alive")


def test_recovery_leaves_this_processs_own_siblings_alone(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    building = aside(target, "new")
    building.mkdir()
    recover_siblings(target)
    assert building.is_dir()


def test_recovery_removes_a_dead_half_built_replacement(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (tmp_path / f".out.new-{DEAD}").mkdir()
    (tmp_path / f".out.old-{DEAD}").mkdir()  # the target is in place: this is trash
    (tmp_path / f".out.new-{DEAD}x").mkdir()  # not a name of ours
    recover_siblings(target)
    assert _siblings(target) == [f".out.new-{DEAD}x"]


def test_recovery_puts_back_what_a_kill_between_the_renames_moved_aside(tmp_path):
    target = tmp_path / "out"
    old = tmp_path / f".out.old-{DEAD}"
    old.mkdir()
    (old / "kept.txt").write_text("old set")
    (tmp_path / f".out.new-{DEAD}").mkdir()
    recover_siblings(target)
    assert (target / "kept.txt").read_text() == "old set"
    assert _siblings(target) == []


def test_a_replacement_after_such_a_kill_starts_from_the_old_set(tmp_path):
    target = tmp_path / "out"
    old = tmp_path / f".out.old-{DEAD}"
    old.mkdir()
    (old / "a.txt").write_text("old set")

    def fill(new):
        assert (target / "a.txt").read_text() == "old set"  # put back before the build
        (new / "b.txt").write_text("new set")

    replace_directory(target, fill)
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]
    assert _siblings(target) == []


def test_a_failed_fill_leaves_the_old_set_and_nothing_beside_it(tmp_path):
    target = tmp_path / "out"
    replace_directory(target, _fill_with("a.txt", "first"))

    def fail(new):
        (new / "half.txt").write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError):
        replace_directory(target, fail)
    assert sorted(p.name for p in target.iterdir()) == ["a.txt"]
    assert _siblings(target) == []


def test_a_replacement_clears_this_processs_own_leftovers(tmp_path):
    target = tmp_path / "out"
    replace_directory(target, _fill_with("a.txt", "first"))
    stale = aside(target, "old")  # what a removal that failed half way left
    stale.mkdir()
    (stale / "a.txt").write_text("stale")
    replace_directory(target, _fill_with("b.txt", "second"))
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]
    assert _siblings(target) == []


def test_a_failed_second_rename_puts_the_old_target_back(tmp_path, monkeypatch):
    target = tmp_path / "out"
    target.mkdir()
    (target / "a.txt").write_text("old set")
    new = aside(target, "new")
    new.mkdir()
    real_rename = type(target).rename

    def rename(self, to):
        if self == new:
            raise OSError(5, "Input/output error")
        return real_rename(self, to)

    monkeypatch.setattr(type(target), "rename", rename)
    with pytest.raises(OSError):
        swap_in(new, target)
    assert (target / "a.txt").read_text() == "old set"
    assert not aside(target, "old").exists()
