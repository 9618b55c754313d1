"""One convention for the experiment directory: ``--resume DIR`` is ``--out DIR --resume``."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main

SMOKE = Path(__file__).resolve().parents[2] / "experiments" / "smoke.yaml"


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
        made = run("evolve", "--config", SMOKE, "--out", out, "--quiet", "--set", "runs=1",
                   "--set", "evolution.max_generations=1")  # fmt: skip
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
