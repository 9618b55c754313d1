"""Grammar files through the commands: evolve, learn-grammar, adapt and show-grammar with
another grammar; the Fig. 4 file given by name; resume, refusals, one-line errors."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from evolution_helpers import REPO, SMOKE, invoke, store_rows
from store_helpers import kill_after

from snakebot.experiments.grammars import experiment_rules
from snakebot.gp import Genotype, load_grammar_file
from snakebot.store.directory import ExperimentDir

FIG4 = REPO / "snakebot" / "grammar" / "snakebot.bnf"
SERPENOID = REPO / "experiments" / "grammars" / "serpenoid.bnf"
#: What the serpenoid grammar leaves out of Fig. 4's function set.
LEFT_OUT = {"sqrt", "sqr", "nop", "/"}


def run_ok(*args: object) -> None:
    result = invoke(*args)
    assert result.exit_code == 0, result.output


def one_line_error(result, *fragments: str) -> str:
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def functions_of(directory: Path) -> set[str]:
    """Every function symbol of every individual the store holds."""
    rules = experiment_rules(directory)
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        xmls = [row[0] for row in db.execute("SELECT genotype_xml FROM individuals")]
    finally:
        db.close()
    symbols: set[str] = set()
    for xml in xmls:
        genotype = Genotype.from_xml(xml, rules)
        for expression in ("horizontal", "vertical"):
            for node in genotype.tree(expression).preorder():
                if node.tag in ("OP1", "OP2"):
                    symbols.add(node.alt.rhs[0])
    return symbols


@pytest.fixture(scope="module")
def serpenoid_evolve(tmp_path_factory) -> Path:
    """A smoke evolve with a copy of the serpenoid grammar, the copy deleted afterwards
    (the experiment must not need it)."""
    root = tmp_path_factory.mktemp("grammar-files")
    source = root / "serpenoid.bnf"
    shutil.copy(SERPENOID, source)
    out = root / "healthy"
    run_ok("evolve", "--config", SMOKE, "--bnf", source, "--out", out, "--workers", "2", "--quiet")
    source.unlink()
    return out


def test_the_fig4_file_by_name_gives_the_default_results(smoke_evolve, tmp_path):
    out = tmp_path / "fig4"
    run_ok("evolve", "--config", SMOKE, "--bnf", FIG4, "--out", out, "--workers", "2", "--quiet")
    assert store_rows(out) == store_rows(smoke_evolve)
    with ExperimentDir.open(out) as exp:
        kept = exp.grammar_copy()
    assert kept is not None and kept.name == "snakebot.bnf" and kept.text == FIG4.read_text()
    with ExperimentDir.open(smoke_evolve) as exp:  # the default keeps nothing, as before
        assert exp.grammar_copy() is None
        assert exp.config().grammar_file == ""


def test_another_grammar_end_to_end(serpenoid_evolve, tmp_path):
    out = serpenoid_evolve
    rules = load_grammar_file(SERPENOID)
    assert (out / "grammar.bnf").read_text() == SERPENOID.read_text()
    with ExperimentDir.open(out) as exp:
        assert exp.config().grammar_file == str(out / "grammar.bnf")
        assert exp.grammar_copy().digest == rules.digest
    symbols = functions_of(out)
    assert symbols and not symbols & LEFT_OUT, symbols

    run_ok("learn-grammar", "--from", out)
    table = json.loads((out / "grammar.json").read_text())
    assert table["grammar"]["name"] == "serpenoid.bnf"
    assert table["grammar"]["sha256"] == rules.digest
    shown = invoke("show-grammar", out / "grammar.json", "--top", "3", "--json")
    assert shown.exit_code == 0, shown.output
    assert json.loads(shown.stdout)["grammar"] == {"name": "serpenoid.bnf", "sha256": rules.digest}

    adapted = tmp_path / "adapt"
    run_ok("adapt", "--from", out, "--config", SMOKE, "--out", adapted, "--workers", "2", "--quiet")
    with ExperimentDir.open(adapted) as exp:
        assert exp.grammar_copy().digest == rules.digest
        arms = {run.arm for run in exp.store.finished_runs()}
    assert arms == {"G", "G*"}
    assert not functions_of(adapted) & LEFT_OUT


def test_an_interrupted_run_resumes_on_the_stored_grammar(serpenoid_evolve, tmp_path):
    source = tmp_path / "serpenoid.bnf"
    shutil.copy(SERPENOID, source)
    out = tmp_path / "killed"
    kill_after(
        ["evolve", "--config", str(SMOKE), "--bnf", str(source), "--workers", "1", "--quiet"],
        out,
        generations=2,
    )
    source.unlink()  # the file it came from, and the experiment's copy: the store keeps it
    (out / "grammar.bnf").unlink()
    run_ok("evolve", "--out", out, "--resume", "--quiet", "--workers", "2")
    assert store_rows(out) == store_rows(serpenoid_evolve)  # = the uninterrupted run
    assert (out / "grammar.bnf").read_text() == SERPENOID.read_text()  # put back


def test_resume_with_another_grammar_is_refused(serpenoid_evolve):
    before = store_rows(serpenoid_evolve)
    result = invoke("evolve", "--out", serpenoid_evolve, "--resume", "--bnf", FIG4, "--quiet")
    one_line_error(result, "not the grammar the experiment started with", "serpenoid.bnf")
    result = invoke("evolve", "--config", SMOKE, "--out", serpenoid_evolve, "--resume")
    one_line_error(result, "config key 'grammar_file'")
    assert store_rows(serpenoid_evolve) == before


def test_adapt_refuses_another_grammar_than_the_healthy_and_its_table(
    serpenoid_evolve, smoke_adapt, tmp_path
):
    result = invoke("adapt", "--from", serpenoid_evolve, "--bnf", FIG4, "--out", tmp_path / "a")
    one_line_error(result, "is not that of", "serpenoid.bnf", "snakebot.bnf")
    if not (serpenoid_evolve / "grammar.json").is_file():
        run_ok("learn-grammar", "--from", serpenoid_evolve)
    with ExperimentDir.open(smoke_adapt) as exp:  # the Fig. 4 experiment it adapted
        healthy_fig4 = Path(exp.store.meta("healthy") or "")
    result = invoke(
        "adapt",
        "--from",
        healthy_fig4,
        "--grammar",
        serpenoid_evolve / "grammar.json",
        "--out",
        tmp_path / "b",
    )
    one_line_error(result, "learned over the grammar serpenoid.bnf", "not over snakebot.bnf")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_bad_grammar_file_is_one_line_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.bnf"
    bad.write_text(SERPENOID.read_text().replace("sin | cos", "sin | tan"))
    out = tmp_path / "out"
    result = invoke("evolve", "--config", SMOKE, "--bnf", bad, "--out", out)
    line = one_line_error(result, f"{bad}:", "no function 'tan'")
    lines = bad.read_text().splitlines()
    number = next(i for i, text in enumerate(lines, 1) if "sin | tan" in text)
    assert f"{bad}:{number}:" in line
    assert not out.exists()
    result = invoke("evolve", "--config", SMOKE, "--bnf", tmp_path / "none.bnf", "--out", out)
    one_line_error(result, "no such grammar file")
    assert not out.exists()


def test_show_grammar_compare_across_grammars_says_why_not(serpenoid_evolve, smoke_adapt):
    if not (serpenoid_evolve / "grammar.json").is_file():
        run_ok("learn-grammar", "--from", serpenoid_evolve)
    fig4_table = smoke_adapt / "grammar.json"  # the sweep's copy of its G*, over Fig. 4
    result = invoke("show-grammar", fig4_table, "--compare", serpenoid_evolve / "grammar.json")
    line = one_line_error(result, "serpenoid.bnf", "snakebot.bnf", "different grammars")
    assert "learn G* again" not in line  # adapt's advice, not a comparison's
