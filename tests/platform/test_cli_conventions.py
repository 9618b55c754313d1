"""One convention for the experiment directory: ``--resume DIR`` is ``--out DIR --resume``."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main

REPO_ROOT = Path(__file__).resolve().parents[2]
SMOKE = REPO_ROOT / "experiments" / "smoke.yaml"


def run(*args: object):
    return CliRunner().invoke(main, [str(a) for a in args])


def generations(out) -> list[tuple]:
    db = sqlite3.connect(out / "store.sqlite")
    try:
        return db.execute(
            "SELECT run_key, generation, best FROM generations ORDER BY 1, 2"
        ).fetchall()
    finally:
        db.close()


def test_resume_dir_continues_as_out_dir_resume_does(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    for out in (one, two):
        made = run(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            out,
            "--quiet",
            "--set",
            "runs=1",
            "--set",
            "evolution.max_generations=1",
        )
        assert made.exit_code == 0, made.output
    # both resumes continue to the stored config's own end (it says 1 generation), so
    # both give the same store whichever spelling was used
    assert run("evolve", "--resume", one, "--quiet").exit_code == 0
    assert run("evolve", "--out", two, "--resume", "--quiet").exit_code == 0
    assert generations(one) == generations(two)


def test_resume_dir_and_another_out_are_refused(tmp_path):
    result = run("evolve", "--resume", tmp_path / "a", "--out", tmp_path / "b")
    assert result.exit_code == 2 and "name two directories" in result.output
    alone = run("evolve", "--resume", "--quiet")
    assert alone.exit_code == 2 and "--resume needs --out DIR" in alone.output


def test_every_read_only_command_reads_the_experiment_from_dir_and_the_old_spelling_too(
    tmp_path,
):
    out = tmp_path / "e"
    made = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--quiet",
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=1",
    )
    assert made.exit_code == 0, made.output
    new = run("top", "--from", out, "--json")
    old = run("top", out, "--json")
    assert new.exit_code == old.exit_code == 0
    assert json.loads(new.stdout) == json.loads(old.stdout) != []
    assert new.stderr == ""  # the convention says nothing
    assert old.stderr.strip().splitlines() == [
        "note: 'snakegp top DIR' is spelt 'snakegp top --from DIR' now; the old spelling "
        "still works"
    ]
    for command in ("report", "export", "top"):
        both = run(command, out, "--from", out)
        assert both.exit_code == 2 and "give the experiment once" in both.output
        neither = run(command)
        assert neither.exit_code == 2 and "--from DIR" in neither.output


def test_read_only_commands_leave_no_sqlite_side_files(tmp_path):
    out = tmp_path / "e"
    made = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--quiet",
        "--set",
        "runs=1",
        "--set",
        "evolution.max_generations=1",
    )
    assert made.exit_code == 0, made.output
    before = sorted(p.name for p in out.iterdir())
    assert not [n for n in before if n.endswith(("-wal", "-shm"))]
    for args in (
        ["top", "--from", out],
        ["report", "--from", out],
        ["analyze", "--from", out],
        ["analyze", "--from", out, "--run", "run-00"],
        ["export", "--from", out, "--out", tmp_path / "x"],
    ):
        result = run(*args)
        assert result.exit_code == 0, (args, result.output)
        left = [p.name for p in out.iterdir() if p.name.endswith(("-wal", "-shm"))]
        assert left == [], (args, left)


def test_analyze_run_is_one_run_and_names_an_unknown_one(tmp_path):
    out = tmp_path / "e"
    made = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--quiet",
        "--set",
        "runs=2",
        "--set",
        "evolution.max_generations=1",
    )
    assert made.exit_code == 0, made.output
    one = run("analyze", "--from", out, "--run", "run-01", "--json")
    assert one.exit_code == 0, one.output
    assert [r["run"] for r in json.loads(one.stdout)["runs"]] == ["run-01"]
    assert not (out / "gait-analysis.json").exists()  # the whole-experiment file is untouched
    unknown = run("analyze", "--from", out, "--run", "run-07")
    assert unknown.exit_code == 2 and "no finished run 'run-07'" in unknown.output
    alone = run("analyze", "--run", "run-00", "--program", "x.xml")
    assert alone.exit_code == 2 and "give --from too" in alone.output


def test_the_grammar_options_have_names_that_cannot_be_confused():
    shown = run("adapt", "--help").output
    for new in ("--gstar", "--arms", "--grammar-file"):
        assert new in shown
    for old in ("--grammars", "--bnf", "--grammar "):
        assert old not in shown  # hidden: still accepted, never suggested
    assert "--grammar-file" in run("evolve", "--help").output


def test_the_old_spellings_work_alike_and_say_the_new_one(tmp_path):
    bnf = REPO_ROOT / "snakebot" / "grammar" / "snakebot.bnf"
    outs = {}
    for spelling in ("--grammar-file", "--bnf"):
        out = tmp_path / spelling.strip("-")
        result = run(
            "evolve",
            "--config",
            SMOKE,
            "--out",
            out,
            spelling,
            bnf,
            "--quiet",
            "--set",
            "runs=1",
            "--set",
            "evolution.max_generations=1",
        )
        assert result.exit_code == 0, result.output
        outs[spelling] = (result, generations(out))
    assert outs["--bnf"][1] == outs["--grammar-file"][1]
    assert outs["--grammar-file"][0].stderr == ""
    assert outs["--bnf"][0].stderr.strip() == (
        "note: --bnf is spelt --grammar-file now; the old spelling still works"
    )
    both = run(
        "evolve", "--config", SMOKE, "--out", tmp_path / "b", "--bnf", bnf, "--grammar-file", bnf
    )
    assert both.exit_code == 2 and "give --grammar-file once (not also --bnf)" in both.output
    healthy = tmp_path / "grammar-file"  # a real experiment, so the values are what fails
    for old, new, value, named in (
        ("--grammars", "--arms", "G,X", "X"),
        ("--grammar", "--gstar", str(tmp_path / "none.json"), "none.json"),
    ):
        errors = [
            run("adapt", "--damaged", "2", "--from", healthy, flag, value) for flag in (old, new)
        ]
        assert errors[0].exit_code == errors[1].exit_code == 2
        assert named in errors[1].output  # the option's value was read, and refused
        assert errors[0].output == errors[1].output  # the same check, the same one line
