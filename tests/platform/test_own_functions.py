"""Functions of one's own in a grammar (grammar_functions, snakebot.gp.functions): bound
by name from a config or as a Python callable, evaluated as the phenotype evaluates its
own, rendered readably, recorded with the experiment, and checked before a run."""

from __future__ import annotations

import json
import math
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from cli_helpers import fresh_module
from platform_helpers import REPO, SMOKE, one_line_error, run

import snakebot
from snakebot.config import ExperimentConfig, load_config
from snakebot.errors import ConfigError, OperatorError
from snakebot.gp import Genotype, grid_tables
from snakebot.gp.functions import bind_functions
from snakebot.gp.genotype import genotype_from_sexprs
from snakebot.gp.language import load_grammar_file
from snakebot.gp.readable import readable
from snakebot.grammar.cfg import DEFAULT_NAME, default_rules

FUNCTIONS = """
import numpy as np

def softsign(x, scale=1.0):
    return scale * x / (1.0 + np.abs(x))

def hypot(x, y):
    return np.hypot(x, y)

def wrong(x, y, z):
    return x

def exploding(x):
    return x / 0.0
"""

# The paper's grammar with a unary and a binary function of one's own.
GRAMMAR = (
    (default_rules().text or "")
    .replace(
        "OP1       ::= sin | cos | nop | - | sqr | sqrt",
        "OP1 ::= sin | cos | nop | - | sqr | softsign",
    )
    .replace("OP2       ::= + | - | * | /", "OP2 ::= + | - | * | hypot")
)


@pytest.fixture
def lab(tmp_path, monkeypatch):
    return fresh_module(tmp_path, monkeypatch, "funcs", FUNCTIONS)


@pytest.fixture
def bnf(tmp_path):
    path = tmp_path / "own.bnf"
    assert "softsign" in GRAMMAR and "hypot" in GRAMMAR
    path.write_text(GRAMMAR)
    return path


def program(rules, horizontal: str, vertical: str = "(nop time)") -> Genotype:
    return genotype_from_sexprs(horizontal, vertical, rules)


def test_a_bound_function_is_evaluated_as_the_grid_says(bnf):
    rules = load_grammar_file(bnf, {"softsign": lambda x: x / (1 + np.abs(x)), "hypot": np.hypot})
    g = program(rules, "(softsign (* time 0.3))", "(hypot segment_id time)")
    pitch, yaw = grid_tables(g, steps=5, joints=3, limit=1.5)
    t = np.arange(5.0)[:, None] * np.ones((1, 3))
    j = np.ones((5, 1)) * np.arange(3.0)[None, :]
    expected_h = (t * 0.3) / (1 + np.abs(t * 0.3))
    np.testing.assert_array_equal(pitch, np.clip(expected_h, -1.5, 1.5))
    np.testing.assert_array_equal(yaw, np.clip(np.hypot(j, t), -1.5, 1.5))


def test_a_function_is_kept_finite_and_its_errors_name_it(bnf):
    rules = load_grammar_file(bnf, {"softsign": lambda x: x / 0.0, "hypot": np.hypot})
    g = program(rules, "(softsign time)")
    pitch, _yaw = grid_tables(g, steps=4, joints=2, limit=1.0)
    assert np.all(np.isfinite(pitch))  # 0/0 -> nan -> 0; x/0 -> inf -> 1e6, then the stops
    assert pitch[0, 0] == 0.0 and pitch[1, 0] == 1.0
    shaped = load_grammar_file(bnf, {"softsign": lambda x: np.zeros(7), "hypot": np.hypot})
    with pytest.raises(OperatorError, match="returned shape"):
        grid_tables(program(shaped, "(softsign time)"), steps=4, joints=2)


def test_an_unbound_symbol_and_a_binding_without_a_symbol_are_refused(bnf):
    with pytest.raises(ConfigError, match="no function 'softsign'.*grammar_functions"):
        load_grammar_file(bnf)
    with pytest.raises(ConfigError, match="grammar_functions.tanh: .* no terminal 'tanh'"):
        bind_functions(default_rules(), {"tanh": np.tanh})
    assert default_rules().name == DEFAULT_NAME


def test_readable_shows_the_function_by_its_symbol(bnf):
    rules = load_grammar_file(bnf, {"softsign": lambda x: x / (1 + np.abs(x)), "hypot": np.hypot})
    shown = readable(program(rules, "(softsign (* 2 time))", "(hypot time segment_id)"))
    assert "softsign(2*time)" in shown.horizontal.simplified.replace(" ", "")
    assert shown.vertical.infix == "hypot(time, segment_id)"


@pytest.mark.parametrize(
    "value, fragment",
    [
        ("{sin: a.b:c}", "grammar_functions.sin' names one of the phenotype's own"),
        ("{'two words': a.b:c}", "must be a word"),
        ("{f: notafunction}", "grammar_functions.f' must be package.module:function"),
        ("[a.b:c]", "'grammar_functions' must be a mapping"),
    ],
)
def test_a_wrong_binding_is_one_line(value, fragment):
    result = run("config", "--config", SMOKE, "--set", f"grammar_functions={value}")
    one_line_error(result, fragment)


def _own_config(lab: str, bnf, *sets: str) -> list[str]:
    value = (
        f"{{softsign: {{name: '{lab}:softsign', params: {{scale: 0.5}}}}, hypot: '{lab}:hypot'}}"
    )
    return ["--set", f"grammar_file={bnf}", "--set", f"grammar_functions={value}", *sets]


ONE_TRIAL = [
    "--set",
    "fidelity.trials=1",
    "--set",
    "runs=1",
    "--set",
    "evolution.max_generations=1",
    "--workers",
    "1",
    "--quiet",
]


def test_evolve_with_functions_of_ones_own_end_to_end(lab, bnf, tmp_path):
    out = tmp_path / "own"
    result = run("evolve", "--config", SMOKE, "--out", out, *_own_config(lab, bnf), *ONE_TRIAL)
    assert result.exit_code == 0, result.output
    db = sqlite3.connect(out / "store.sqlite")
    try:
        operators = json.loads(
            db.execute("SELECT value FROM meta WHERE key = 'operators'").fetchone()[0]
        )
        best = db.execute("SELECT best_fitness FROM runs").fetchone()[0]
    finally:
        db.close()
    # recorded like an operator: by file and digest, with its parameters, and a copy
    assert operators["grammar_functions.softsign"]["params"] == {"scale": 0.5}
    assert operators["grammar_functions.hypot"]["name"] == f"{lab}:hypot"
    assert len(operators["grammar_functions.hypot"]["sha256"]) == 64
    assert (out / "operators").is_dir()
    # the library recomputes the recorded fitness with the experiment's own functions
    assert snakebot.measure(out / "best" / "run-00.xml", out) == best
    assert not math.isnan(best)
    # reported where its code cannot be imported (a fresh process without the lab's
    # folder on the path): the programs shown by their symbols, nothing simplified
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run(
        [sys.executable, "-m", "snakegp.main", "report", "--from", str(out)],
        capture_output=True,
        text=True,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    programs = (out / "programs.md").read_text()
    best_program = (out / "best" / "run-00.sexp").read_text()
    own = [symbol for symbol in ("softsign", "hypot") if symbol in best_program]
    # an expression that calls one's own code has an unknown clamp, and only such a one
    assert ("clamping unknown here" in programs) == bool(own)
    assert all(symbol in programs for symbol in own)  # shown by its symbol


def test_a_function_of_the_wrong_arity_is_refused_before_anything_is_made(lab, bnf, tmp_path):
    out = tmp_path / "bad"
    value = f"{{softsign: '{lab}:wrong', hypot: '{lab}:hypot'}}"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--set",
        f"grammar_file={bnf}",
        "--set",
        f"grammar_functions={value}",
        *ONE_TRIAL,
    )
    one_line_error(result, "grammar_functions.softsign", "cannot take the 1 arguments")
    assert not out.exists()


def test_snakebot_evolve_binds_python_callables(bnf):
    config = load_config(
        ExperimentConfig,
        SMOKE,
        {
            "grammar_file": str(bnf),
            "runs": 1,
            "evolution": {"max_generations": 1},
            "fidelity": {"trials": 1},
        },
    )
    evolved = snakebot.evolve(
        config, functions={"softsign": lambda x: x / (1 + np.abs(x)), "hypot": np.hypot}
    )
    used = {alt.rhs[0] for alt in evolved.rules.all_rules if alt.meaning is not None}
    assert used == {"softsign", "hypot"}
    assert math.isfinite(evolved.best.best_fitness)
    genotype = evolved.genotype()
    grid_tables(genotype)  # the best decodes and evaluates with the bound rules


def test_readable_without_the_functions_code_shows_every_clip(bnf):
    from snakebot.gp.functions import NamedFunction

    missing = {
        "softsign": NamedFunction("softsign", "nowhere_lab:softsign"),
        "hypot": NamedFunction("hypot", "nowhere_lab:hypot"),
    }
    rules = load_grammar_file(bnf, missing)
    shown = readable(program(rules, "(* (softsign time) segment_id)"))
    assert math.isnan(shown.horizontal.clamped) and not shown.horizontal.simplified_ok
    assert shown.horizontal.simplified.replace(" ", "") == "clip(segment_id*clip(softsign(time)))"
    with pytest.raises(ConfigError, match="cannot import module 'nowhere_lab'"):
        grid_tables(program(rules, "(softsign time)"))  # evaluating needs the code


def test_the_docs_example_runs_as_written(tmp_path, monkeypatch):
    """docs/extending.md's "Functions of your own in a grammar": its module and its
    config, as the page gives them, evolve."""
    import re

    import yaml

    doc = (REPO / "docs" / "extending.md").read_text(encoding="utf-8")
    section = doc.split("## Functions of your own in a grammar")[1].split("\n## ")[0]
    config_text = re.findall(r"```yaml\n(.*?)```", section, flags=re.S)[0]
    module_text = re.findall(r"```python\n(.*?)```", section, flags=re.S)[0]
    lab = fresh_module(tmp_path, monkeypatch, "docfuncs", module_text)
    given = yaml.safe_load(config_text.replace("mylab.functions", lab))
    bnf = tmp_path / "own.bnf"
    bnf.write_text(GRAMMAR)  # the rules the example's comments describe
    value = yaml.safe_dump(given["grammar_functions"], default_flow_style=True).strip()
    out = tmp_path / "doc"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        "--set",
        f"grammar_file={bnf}",
        "--set",
        f"grammar_functions={value}",
        *ONE_TRIAL,
    )
    assert result.exit_code == 0, result.output


def test_a_reloaded_module_runs_its_new_code(tmp_path, monkeypatch):
    """A notebook that edits and reloads its module gets the new function, the one a new
    experiment would record (the signature check alone is remembered)."""
    import importlib

    from snakebot.gp.functions import NamedFunction

    module = tmp_path / "reloaded_lab.py"
    module.write_text("def twice(x):\n    return 2 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    function = NamedFunction("twice", "reloaded_lab:twice")
    assert function.evaluate([(1.5, 1.5)]) == (3.0, 3.0)
    # another size: a cached bytecode of the same second is then not taken for it
    module.write_text("def twice(x):\n    return 3.0 * x\n")
    importlib.reload(importlib.import_module("reloaded_lab"))
    assert function.evaluate([(1.5, 1.5)]) == (4.5, 4.5)
