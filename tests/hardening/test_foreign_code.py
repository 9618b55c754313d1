"""Reading an experiment runs none of its code; making offspring runs only the code it
was made with.

A module that leaves a mark when it is imported stands for a researcher's (or a
stranger's) operator: every command that only reads an experiment must leave no mark;
evolve and adapt import it only once the config is accepted, record its digest, and a
resume refuses other code."""

from __future__ import annotations

import json
import shutil
import sys
import uuid

import pytest
from hardening_helpers import SMOKE, one_line_error, run, tree_snapshot

from snakebot.store.database import Store

TINY = ["--set", "runs=1", "--set", "evolution.max_generations=1", "--workers", "1", "--quiet"]

MODULE = """\
import pathlib

pathlib.Path({mark!r}).write_text("imported")


def mutate(genotype, grammar, rng, limits, /):
    from snakebot.gp import mutate_at

    return mutate_at(genotype, grammar, rng, limits)
"""


@pytest.fixture
def marking(tmp_path, monkeypatch):
    """(module name, mark file): a module on sys.path that writes the mark when imported."""
    name = f"mark_{uuid.uuid4().hex[:8]}"
    folder = tmp_path / "lab"
    folder.mkdir()
    mark = tmp_path / "imported.mark"
    (folder / f"{name}.py").write_text(MODULE.format(mark=str(mark)))
    monkeypatch.syspath_prepend(str(folder))
    yield name, mark, folder / f"{name}.py"
    sys.modules.pop(name, None)


def files(directory):
    """The experiment's files (SQLite's -wal and -shm come and go with connections)."""
    return {k: v for k, v in tree_snapshot(directory).items() if not k.endswith(("-wal", "-shm"))}


def edit_config(directory, key, value):
    path = directory / "config.yaml"
    path.write_text(path.read_text().replace(f"  {key}: grammar\n", f"  {key}: {value}\n", 1))
    assert value in path.read_text()


def test_an_edited_config_naming_code_is_refused_without_running_it(healthy, marking, tmp_path):
    name, mark, _file = marking
    edit_config(healthy, "mutation", f"{name}:mutate")
    before = files(healthy)
    line = one_line_error(run("report", healthy), "evolution.mutation")
    assert "config_version" not in line  # the key that differs, not the version
    one_line_error(
        run("learn-grammar", "--from", healthy, "--out", tmp_path / "g"), "evolution.mutation"
    )
    one_line_error(run("analyze", "--from", healthy), "evolution.mutation")
    replay = run("replay", "--from", healthy, "--run", "run-00", "--out", tmp_path / "r.gif")
    one_line_error(replay, "evolution.mutation")
    one_line_error(
        run("adapt", "--from", healthy, "--out", tmp_path / "ad", *TINY), "evolution.mutation"
    )
    one_line_error(run("evolve", "--out", healthy, "--resume", "--quiet"), "evolution.mutation")
    assert not mark.exists()  # nothing of the module ran
    assert files(healthy) == before
    assert not (tmp_path / "ad").exists()


def test_an_installed_module_named_in_an_edited_config_is_not_imported(healthy, capsys):
    edit_config(healthy, "mutation", "this:s")  # importing `this` prints the Zen of Python
    sys.modules.pop("this", None)
    result = run("report", healthy)
    one_line_error(result, "evolution.mutation")
    assert "Beautiful is better" not in result.output and "this" not in sys.modules


@pytest.fixture
def made_with_operator(marking, tmp_path):
    """An experiment made with a researcher's mutation (the module's mark removed after)."""
    name, mark, file = marking
    out = tmp_path / "ours"
    done = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        *TINY,
        "--set",
        f"evolution.mutation={name}:mutate",
    )
    assert done.exit_code == 0, done.output
    assert mark.exists()
    mark.unlink()
    sys.modules.pop(name, None)
    return out, name, mark, file


def test_commands_that_make_no_offspring_import_no_operator(made_with_operator, tmp_path):
    out, name, mark, _file = made_with_operator
    assert run("report", out).exit_code == 0
    assert run("learn-grammar", "--from", out, "-q").exit_code == 0
    assert run("analyze", "--from", out).exit_code == 0
    replay = run("replay", "--from", out, "--run", "run-00", "--out", tmp_path / "r.gif")
    assert replay.exit_code == 0, replay.output
    simulate = run("simulate", "--config", out / "config.yaml", "--serpenoid", "0,0,0,0,0")
    assert simulate.exit_code == 0, simulate.output
    assert run("export", out).exit_code == 0
    assert not mark.exists() and name not in sys.modules


def test_the_operators_code_is_recorded_and_a_resume_with_other_code_refused(
    made_with_operator,
):
    out, name, mark, file = made_with_operator
    store = Store.open(out, readonly=True)
    try:
        recorded = json.loads(store.meta("operators"))
    finally:
        store.close()
    import hashlib

    entry = recorded["evolution.mutation"]
    assert entry["name"] == f"{name}:mutate" and entry["file"] == str(file)
    assert entry["sha256"] == hashlib.sha256(file.read_bytes()).hexdigest()
    assert (out / "operators" / f"{name}.py").read_bytes() == file.read_bytes()
    before = files(out)
    file.write_text(file.read_text() + "\n# changed\n")
    line = one_line_error(run("evolve", "--out", out, "--resume", "--quiet"), "sha256")
    assert "evolution.mutation" in line
    assert not mark.exists()  # refused before the changed code ran
    assert files(out) == before


@pytest.mark.parametrize("value", ["builtins:len", "os:system"])
def test_a_builtin_is_no_operator(tmp_path, value):
    out = tmp_path / "out"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, *TINY, "--set", f"evolution.selection={value}"
    )
    one_line_error(result, "evolution.selection", "Python function")
    assert not out.exists()


def test_a_module_raising_keyboard_interrupt_on_import_is_its_failure(tmp_path, monkeypatch):
    folder = tmp_path / "lab"
    folder.mkdir()
    name = f"ki_{uuid.uuid4().hex[:8]}"
    (folder / f"{name}.py").write_text("raise KeyboardInterrupt\n")
    monkeypatch.syspath_prepend(str(folder))
    out = tmp_path / "out"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, *TINY, "--set", f"evolution.mutation={name}:f"
    )
    line = one_line_error(result, "evolution.mutation", "KeyboardInterrupt")
    assert "committed" not in line
    assert not out.exists()


def test_a_copied_experiment_with_operators_is_read_without_them(made_with_operator, tmp_path):
    # someone else's experiment, its module absent here: reading it still works
    out, name, _mark, file = made_with_operator
    copy = tmp_path / "theirs"
    shutil.copytree(out, copy)
    file.unlink()
    assert run("report", copy).exit_code == 0
    assert run("top", copy, "--json").exit_code == 0
    result = run("evolve", "--out", copy, "--resume", "--quiet")
    one_line_error(result, "evolution.mutation")
