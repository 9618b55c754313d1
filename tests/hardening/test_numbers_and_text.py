"""Numbers checked for size before conversion, grammar constants finite, encodings
handled, and messages that name the real cause."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from hardening_helpers import REPO, SMOKE, one_line_error, run, succeeded

FIG4 = REPO / "snakebot" / "grammar" / "snakebot.bnf"
NINES = "9" * 5000
TINY = ["--set", "runs=1", "--set", "evolution.max_generations=0", "--workers", "1", "--quiet"]


def test_an_integer_of_5000_digits_in_set_or_yaml_is_one_line(tmp_path):
    out = tmp_path / "out"
    one_line_error(
        run("evolve", "--config", SMOKE, "--out", out, "--set", f"seed={NINES}"),
        "--set seed",
        "5000 digits",
    )
    config = tmp_path / "c.yaml"
    config.write_text(SMOKE.read_text().replace("seed: 3", f"seed: {NINES}"))
    one_line_error(run("evolve", "--config", config, "--out", out), "5000 digits")
    one_line_error(run("simulate", "--config", config, "--serpenoid", "0,0,0,0,0"), "5000 digits")
    assert not out.exists()


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ("CONST_x10 ::= 0..20", f"CONST_x10 ::= 0..{NINES}", "beyond 999999999"),
        ("CONST_PI  ::= 3.1416 | 1.5708", "CONST_PI  ::= 1e309 | 1.5708", "not a finite"),
        ("(2.1-2.5)", f"(2.1-2.{NINES})", "beyond 999999999"),
        ("(2.1-2.5)", "(2.1-2.999999999)", "number 999999999 but the rule has 5"),
    ],
    ids=["range", "constant", "rule-id", "many-ids"],
)
def test_a_grammar_file_with_huge_or_infinite_numbers_is_refused(tmp_path, old, new, fragment):
    bnf = tmp_path / "g.bnf"
    text = FIG4.read_text()
    assert old in text
    bnf.write_text(text.replace(old, new))
    out = tmp_path / "out"
    one_line_error(
        run("evolve", "--config", SMOKE, "--bnf", bnf, "--out", out, *TINY), str(bnf), fragment
    )
    assert not out.exists()


def test_a_grammar_file_with_a_byte_order_mark_is_read(tmp_path):
    bnf = tmp_path / "bom.bnf"
    bnf.write_bytes(b"\xef\xbb\xbf" + FIG4.read_bytes())
    done = run("evolve", "--config", SMOKE, "--bnf", bnf, "--out", tmp_path / "out", *TINY)
    assert done.exit_code == 0, done.output


def test_set_null_says_it_is_no_value():
    one_line_error(
        run("simulate", "--serpenoid", "0,0,0,0,0", "--set", "physics.mass=null"),
        "null is no value",
    )
    one_line_error(
        run("simulate", "--serpenoid", "0,0,0,0,0", "--set", "physics.mass="), "no value after"
    )


def test_an_ascii_console_and_a_non_ascii_out(healthy, tmp_path):
    out = tmp_path / "gramm\u00e4tik" / "g"
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakegp.main",
            "learn-grammar",
            "--from",
            str(healthy),
            "--out",
            str(out),
            "-q",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        stdin=subprocess.DEVNULL,
        encoding="utf-8",
        errors="replace",
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert out.with_suffix(".json").is_file()


def test_learn_grammar_on_a_half_done_run_names_what_is_missing(healthy):
    import sqlite3

    db = sqlite3.connect(healthy / "store.sqlite")
    db.execute("UPDATE runs SET status = 'running' WHERE run_key = 'run-01'")
    db.commit()
    db.close()
    line = one_line_error(run("learn-grammar", "--from", healthy, "-q"), "run-01 unfinished")
    assert "missing" not in line


def test_grammar_dev_null_says_what_it_is(healthy, tmp_path):
    result = run(
        "adapt",
        "--from",
        healthy,
        "--out",
        tmp_path / "ad",
        "--grammar",
        "/dev/null",
        "--runs",
        "1",
        "--generations",
        "1",
        "--workers",
        "1",
        "--quiet",
    )
    line = one_line_error(result, "/dev/null", "a device")
    assert "no learned grammar" not in line


def test_resume_names_real_options_and_reads_the_stored_config(healthy):
    config = healthy / "config.yaml"
    config.write_text(config.read_text().replace("seed: 3", "seed: 5"))
    line = one_line_error(run("evolve", "--out", healthy, "--resume", "--quiet"), "'seed'")
    assert "--batch-size" not in line
    config.unlink()  # the store holds the config: a resume needs no config.yaml
    succeeded(run("evolve", "--out", healthy, "--resume", "--quiet"))
    succeeded(run("report", healthy))


def test_report_on_a_file_says_it_is_a_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("mine")
    for command in (("report", path), ("export", path), ("top", path)):
        one_line_error(run(*command), "not a directory")
    assert path.read_text() == "mine"


def test_a_short_body_names_its_segments_when_damage_levels_do_not_fit():
    short = run("simulate", "--serpenoid", "0,0,0,0,0", "--set", "physics.segments=5")
    line = one_line_error(short, "adaptation.damage_levels", "physics.segments is 5")
    assert "damage level 8" in line
    fits = run(
        "simulate",
        "--serpenoid",
        "0,0,0,0,0",
        "--set",
        "physics.segments=5",
        "--set",
        "adaptation.damage_levels=[1, 2]",
        "--json",
    )
    assert fits.exit_code == 0, fits.output


def test_evolve_without_a_config_quotes_the_measured_time_of_the_paper_protocol():
    result = run("evolve")
    assert result.exit_code == 2
    assert "about 11 minutes" in result.output and "44 minutes" not in result.output
