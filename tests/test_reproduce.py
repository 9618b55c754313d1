"""`snakegp reproduce`: the pipeline in one command, continued after SIGKILL in any stage."""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from xml.etree import ElementTree

import pytest
import yaml
from click.testing import CliRunner
from snakegp.main import main
from store_helpers import committed_generations, store_rows

from snakebot import mujoco_engine
from snakebot.config import ExperimentConfig, load_config
from snakebot.experiments.adapt import level_damage, started_damage

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.yaml"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def results(out: Path) -> dict:
    """What the pipeline computed (not where or when)."""
    champions = json.loads((out / "champions.json").read_text())
    grammar = json.loads((out / "healthy" / "grammar.json").read_text())
    return {
        "healthy": store_rows(out / "healthy"),
        "adapt": store_rows(out / "adapt"),
        "grammar": grammar["entries"],
        "champions": champions["champions"],
        "levels": json.loads((out / "adapt" / "summary.json").read_text())["levels"],
    }


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "reference"
    result = run("reproduce", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    return out


def test_reproduce_writes_every_stage(reference):
    for name in (
        "config.yaml",
        "pipeline.json",
        "champions.json",
        "report.html",
        "healthy/summary.json",
        "healthy/grammar.json",
        "healthy/report.html",
        "adapt/summary.json",
        "adapt/recovery.csv",
        "adapt/report.html",
    ):
        assert (reference / name).is_file(), name
    done = json.loads((reference / "pipeline.json").read_text())
    assert list(done["finished"]) == ["healthy", "grammar", "adapt", "report"]
    page = (reference / "report.html").read_text()
    assert 'href="healthy/report.html"' in page and 'href="adapt/report.html"' in page
    champions = json.loads((reference / "champions.json").read_text())["champions"]
    assert len(champions) == 2 and all(c["reference"] >= 0 for c in champions)
    # the transferability column: each champion in MuJoCo, as a share of its fitness
    if mujoco_engine.available():
        for c in champions:
            assert c["mujoco"] >= 0 and c["mujoco_keeps"] == c["mujoco"] / c["fitness"]
            assert c["mujoco_artefact"] == (c["mujoco_keeps"] < 0.8)
        assert "in MuJoCo" in page
    else:
        assert all(c["mujoco"] is None for c in champions)
    # the segments of each damage level, as `adapt` damages them (level_damage)
    config = load_config(ExperimentConfig, reference / "adapt" / "config.yaml")
    assert started_damage(reference / "adapt") == level_damage(config) == {2: (3, 10)}
    # A second run has nothing to do and changes nothing.
    before = results(reference)
    again = run("reproduce", "--config", SMOKE, "--out", reference, "--quiet")
    assert again.exit_code == 0, again.output
    assert results(reference) == before


def _kill_in(out: Path, stage: str) -> None:
    """Start the pipeline and SIGKILL it inside ``stage``."""
    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "reproduce",
        "--config",
        str(SMOKE),
        "--out",
        str(out),
        "--workers",
        "1",
    ]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    assert proc.stdout is not None
    deadline = time.monotonic() + 300
    started = False
    for line in proc.stdout:
        started = started or line.startswith(f"[{stage}] starting")
        if started and (
            stage in ("grammar", "report")
            or committed_generations(out / ("healthy" if stage == "healthy" else "adapt")) >= 2
        ):
            break
        assert time.monotonic() < deadline, "the stage did not start"
    assert started and proc.poll() is None, f"the pipeline ended before {stage}"
    proc.kill()
    proc.wait()


def test_sigkill_in_each_stage_then_the_same_command_gives_identical_results(reference, tmp_path):
    out = tmp_path / "killed"
    for stage in ("healthy", "grammar", "adapt", "report"):
        _kill_in(out, stage)
        done = (
            json.loads((out / "pipeline.json").read_text())
            if (out / "pipeline.json").exists()
            else {}
        )
        assert stage not in done.get("finished", {})
    result = run("reproduce", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    assert results(out) == results(reference)


def _one_line_error(result, fragment):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and fragment in lines[0], lines


def test_bad_input_loses_nothing(reference, tmp_path):
    _one_line_error(
        run("reproduce", "--config", tmp_path / "none.yaml", "--out", tmp_path / "o"),
        "no such config file",
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("runs: zero\n")
    _one_line_error(run("reproduce", "--config", bad, "--out", tmp_path / "o"), "'runs'")
    assert not (tmp_path / "o").exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    _one_line_error(
        run("reproduce", "--config", SMOKE, "--out", other),
        "holds something other than a reproduce run",
    )
    changed = tmp_path / "changed.yaml"
    changed.write_text(SMOKE.read_text().replace("seed: 3", "seed: 4"))
    before = results(reference)
    _one_line_error(run("reproduce", "--config", changed, "--out", reference), "'seed'")
    half = tmp_path / "half"
    assert run("reproduce", "--config", SMOKE, "--out", half, "--quiet").exit_code == 0
    (half / "pipeline.json").unlink()
    for child in (half / "adapt").iterdir():
        if child.name == "store.sqlite":
            child.unlink()
    _one_line_error(
        run("reproduce", "--config", SMOKE, "--out", half), "is not an experiment directory"
    )
    assert results(reference) == before


# -- hardening: stage locks, deleted stages, half-created stages --------------------------


def _copy(reference: Path, to: Path) -> Path:
    shutil.copytree(reference, to)
    return to


def test_stages_are_locked_for_the_whole_pipeline(tmp_path):
    """Item 3: no other command writes a stage while the pipeline runs, even between its
    stages (the adaptation sweep's directory is locked before it exists)."""
    out = tmp_path / "running"
    cmd = [
        sys.executable,
        "-m",
        "snakegp.main",
        "reproduce",
        "--config",
        str(SMOKE),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while committed_generations(out / "healthy") < 1 and time.monotonic() < deadline:
            assert proc.poll() is None, "the pipeline ended early"
            time.sleep(0.02)
        for stage in ("healthy", "adapt"):
            other = run(
                "evolve",
                "--config",
                SMOKE,
                "--seed",
                "4",
                "--out",
                out / stage,
                "--force",
                "--quiet",
            )
            _one_line_error(other, "in use by snakegp")
    finally:
        proc.kill()
        proc.wait()


def test_a_stage_changed_between_two_runs_is_refused(reference, tmp_path):
    """Item 3: a healthy experiment replaced between two runs is not reported beside an
    adaptation made from the old one."""
    out = _copy(reference, tmp_path / "changed")
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--seed",
        "4",
        "--out",
        out / "healthy",
        "--force",
        "--quiet",
        "--workers",
        "1",
    )
    assert result.exit_code == 0, result.output
    page = (out / "report.html").read_bytes()
    again = run("reproduce", "--config", SMOKE, "--out", out, "--quiet")
    _one_line_error(again, "holds another experiment than this pipeline's (config key 'seed')")
    assert (out / "report.html").read_bytes() == page


def test_a_deleted_or_half_created_stage_is_made_again(reference, tmp_path):
    """Item 7: pipeline.json is not trusted; a stage deleted is run again, with identical
    results. Item 10: what a kill while adapt/store.sqlite is created leaves (its store
    is built under another name, then renamed) is taken up by the same command."""
    out = _copy(reference, tmp_path / "deleted")
    shutil.rmtree(out / "healthy")
    shutil.rmtree(out / "adapt")
    (out / "adapt").mkdir()
    (out / "adapt" / "config.yaml").write_text((out / "config.yaml").read_text())
    (out / "adapt" / ".store.sqlite.new").write_bytes(b"SQLite format 3\x00")
    result = run("reproduce", "--config", SMOKE, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    assert results(out) == results(reference)
    for name in ("healthy/report.html", "adapt/report.html", "report.html"):
        assert (out / name).is_file(), name


def test_a_sweep_begun_before_grammar_json_recorded_its_grammar_continues(reference, tmp_path):
    """A sweep's copy of G* written before grammar.json recorded the grammar it was
    learned over (the packaged one) is the G* the healthy stage holds now: the pipeline
    goes on with it instead of calling it another experiment's."""
    import sqlite3

    out = _copy(reference, tmp_path / "older")
    with sqlite3.connect(out / "adapt" / "store.sqlite") as db:
        (text,) = db.execute("SELECT value FROM meta WHERE key = 'gstar'").fetchone()
        older = json.loads(text)
        assert older.pop("grammar")["sha256"]
        db.execute("UPDATE meta SET value = ? WHERE key = 'gstar'", (json.dumps(older),))
    again = run("reproduce", "--config", SMOKE, "--out", out, "--quiet", "--workers", "1")
    assert again.exit_code == 0, again.output
    assert store_rows(out / "adapt") == store_rows(reference / "adapt")


def test_a_grammar_file_carries_through_every_stage(tmp_path):
    # The whole pipeline over another grammar: the healthy runs keep the file, G* is
    # learned over it, and the adaptation's programs are sentences of it.
    config = yaml.safe_load(SMOKE.read_text())
    config["grammar_file"] = str(REPO / "experiments" / "grammars" / "serpenoid.bnf")
    path = tmp_path / "serpenoid.yaml"
    path.write_text(yaml.safe_dump(config))
    out = tmp_path / "out"
    result = run("reproduce", "--config", path, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    grammar = json.loads((out / "healthy" / "grammar.json").read_text())
    assert grammar["grammar"]["name"] == "serpenoid.bnf"
    kept = (out / "healthy" / "grammar.bnf").read_text()
    assert kept == (REPO / "experiments" / "grammars" / "serpenoid.bnf").read_text()
    # Fig. 4's sqrt, sqr, nop and division are not in the serpenoid grammar.
    db = sqlite3.connect(out / "adapt" / "store.sqlite")
    try:
        xmls = [row[0] for row in db.execute("SELECT genotype_xml FROM individuals")]
    finally:
        db.close()
    functions = {
        node.text
        for xml in xmls
        for node in ElementTree.fromstring(xml).iter()
        if node.tag in ("OP1", "OP2")
    }
    assert xmls and functions and not functions & {"sqrt", "sqr", "nop", "/"}, functions
