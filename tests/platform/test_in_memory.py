"""One call in memory (snakebot.evolve), the notebook recipe of docs/extending.md run as
written (its grammar file honoured), and an export decoded with its experiment's own
grammar."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re

import yaml
from cli_helpers import fresh_module
from platform_helpers import REPO, SMOKE, run

import snakebot
from snakebot.config import ExperimentConfig, load_config
from snakebot.results import genotypes, tables

DOC = REPO / "docs" / "extending.md"
SERPENOID = REPO / "experiments" / "grammars" / "serpenoid.bnf"


def notebook_examples() -> list[str]:
    section = DOC.read_text(encoding="utf-8").split("## A run in a notebook")[1]
    section = section.split("\n## ")[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def small_config(tmp_path, **extra):
    data = yaml.safe_load(SMOKE.read_text())
    data["runs"] = 1
    data["evolution"]["max_generations"] = 1
    data.update(extra)
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_example(code: str, config_path) -> dict:
    code = code.replace('"experiments/smoke.yaml"', repr(str(config_path)))
    code = code.replace("range(1, 4)", "range(1, 2)")  # one step: smoke scale
    scope: dict = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(code, str(DOC), "exec"), scope)  # noqa: S102 - the doc's own example
    return scope


def test_the_docs_examples_run_and_honour_the_grammar_file(tmp_path):
    path = small_config(tmp_path, grammar_file=str(SERPENOID))
    one_call, by_hand = notebook_examples()[:2]
    evolved = run_example(one_call, path)["evolved"]
    scope = run_example(by_hand, path)
    # every program of generation 0 is of the config's grammar: no sqrt, no division
    programs = [i.genotype.sexprs() for i in scope["generation"].population]
    programs += [evolved.genotype().sexprs()]
    text = " ".join(h + " " + v for h, v in programs)
    assert "sqrt" not in text and "/" not in text
    assert scope["ops"].grammar.rules.digest == evolved.rules.digest


def test_evolve_in_memory_is_the_experiment_snakegp_records(tmp_path):
    path = small_config(tmp_path)
    evolved = snakebot.evolve(path)
    out = tmp_path / "stored"
    result = run("evolve", "--config", path, "--out", out, "--workers", "1", "--quiet")
    assert result.exit_code == 0, result.output
    runs = tables(out, individuals=False)["runs"]
    assert [(r["run_key"], r["best_fitness"]) for r in runs] == [
        (k, o.best_fitness) for k, o in evolved.outcomes.items()
    ]
    assert set(tmp_path.iterdir()) == {path, out}  # snakebot.evolve wrote nothing
    assert load_config(ExperimentConfig, path) == evolved.config


def test_an_exports_genotypes_decode_with_the_experiments_grammar(tmp_path):
    path = small_config(tmp_path, grammar_file=str(SERPENOID))
    out = tmp_path / "g"
    assert run("evolve", "--config", path, "--out", out, "--workers", "1", "--quiet").exit_code == 0
    assert run("export", out).exit_code == 0
    with open(out / "export" / "individuals.csv", newline="") as fh:
        xmls = [row["genotype_xml"] for row in csv.DictReader(fh)]
    decoded = genotypes(xmls, out / "export")
    assert len(decoded) == len(xmls) and decoded == genotypes(xmls, out)
    assert [g.to_xml() for g in decoded] == xmls


LAB = """
import numpy as np
from snakebot.gp import mutate_at


def stepped(genotype, grammar, rng, limits, /, step=1):
    child, point = genotype, None
    for _ in range(step):
        child, point = mutate_at(child, grammar, rng, limits)
    return child, point


def softsign(x):
    return x / (1.0 + np.abs(x))
"""


def test_every_seam_at_once_in_memory_and_through_the_cli_alike(tmp_path, monkeypatch):
    """A parameterised mutation of one's own, the parsimony tournament, a fitness other
    than the distance and a grammar function of one's own, together: snakebot.evolve
    makes the runs `snakegp evolve` records, bit for bit."""
    lab = fresh_module(tmp_path, monkeypatch, "seams", LAB)
    bnf = tmp_path / "own.bnf"
    grammar = (REPO / "snakebot" / "grammar" / "snakebot.bnf").read_text()
    grammar = grammar.replace("| sqr | sqrt", "| sqr | softsign")
    bnf.write_text(grammar)
    config = small_config(
        tmp_path, grammar_file=str(bnf), grammar_functions={"softsign": f"{lab}:softsign"}
    )
    data = yaml.safe_load(config.read_text())
    data["evolution"].update(
        {
            "mutation": {"name": f"{lab}:stepped", "params": {"step": 2}},
            "mutation_probability": 0.5,
            "selection": {"name": "parsimony", "params": {"parsimony": 1.6}},
            "fitness": {"name": "velocity_along", "params": {"heading_deg": 90}},
            "target_fitness": 1000.0,
        }
    )
    data["fidelity"] = {"trials": 1}
    config.write_text(yaml.safe_dump(data))
    evolved = snakebot.evolve(config)
    out = tmp_path / "stored"
    made = run("evolve", "--config", config, "--out", out, "--quiet", "--workers", "1")
    assert made.exit_code == 0, made.output
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    stored = {r["key"]: r["best_fitness"] for r in summary["runs"]}
    assert {k: o.best_fitness for k, o in evolved.outcomes.items()} == stored
    assert any(alt.meaning is not None for alt in evolved.rules.all_rules)
