"""`snakegp learn-grammar` and `snakegp show-grammar` through click's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from snakegp.main import main

from snakebot.gp import genotype_from_sexprs, save_genotype
from snakebot.grammar import load_learned_grammar

TAILS = ["(sin time)"] * 19 + ["time"] * 4 + ["0.5"] * 24 + ["1.5708"] * 9


def make_experiment(root: Path, tails: list[str] = TAILS, fmt: str = "xml") -> Path:
    """An evolve experiment directory as the evolve command writes it (by hand)."""
    root.mkdir(parents=True, exist_ok=True)
    runs = []
    for i, tail in enumerate(tails):
        g = genotype_from_sexprs(f"(+ 3.1416 {tail})", "(* 0.5 ADF)")
        rel = f"best/run-{i:02d}.{fmt}"
        save_genotype(g, root / rel)
        runs.append(
            {
                "run": i,
                "seed": 100 + i,
                "best_fitness": 50.0 + i,
                "generations": 12,
                "termination": "max_generations",
                "gait": "sidewinding",
                f"best_{fmt}": rel,
            }
        )
    (root / "summary.json").write_text(json.dumps({"runs": runs, "experiment": "test"}))
    return root


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def one_line_error(result, *fragments: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("Error: ")
    for fragment in fragments:
        assert fragment in lines[0]


@pytest.fixture
def experiment(tmp_path: Path) -> Path:
    return make_experiment(tmp_path / "exp")


def test_learn_grammar_writes_and_prints_the_table(experiment):
    result = run("learn-grammar", "--from", str(experiment))
    assert result.exit_code == 0, result.output
    assert result.stdout.strip()  # the table is printed; what it says is the files' data
    js, cs = experiment / "grammar.json", experiment / "grammar.csv"
    assert js.is_file() and cs.is_file()
    g = load_learned_grammar(js)
    assert g.arv("horizontal", ("9.1",), "STM") == {
        "2.1": 19,
        "2.2": 0,
        "2.3": 4,
        "2.4": 24,
        "2.5": 9,
    }
    assert g.source == str(experiment) and len(g.programs) == 56
    assert g.programs[3].file == "best/run-03.xml" and g.programs[3].fitness == 53.0
    assert "horizontal,9.1,STM,2.1,STM1,19,0.339286" in cs.read_text().splitlines()
    first = js.read_bytes(), cs.read_bytes()
    assert run("learn-grammar", "--from", str(experiment), "-q").exit_code == 0
    assert (js.read_bytes(), cs.read_bytes()) == first  # reproducible byte for byte


def test_learn_grammar_options(experiment, tmp_path):
    out = tmp_path / "tables" / "gstar"
    result = run(
        "learn-grammar",
        "--from",
        str(experiment),
        "--context-depth",
        "2",
        "--reward",
        "fitness",
        "--smoothing",
        "0.5",
        "--out",
        str(out),
        "-q",
    )
    assert result.exit_code == 0, result.output
    g = load_learned_grammar(out.with_name("gstar.json"))
    assert out.with_name("gstar.csv").is_file()
    assert not (experiment / "grammar.json").exists()
    assert (g.context_depth, g.reward, g.smoothing) == (2, "fitness", 0.5)
    assert g.arv("horizontal", ("^", "1"), "STM")["2.2"] == sum(50.0 + i for i in range(56))
    result = run(
        "learn-grammar",
        "--from",
        str(experiment),
        "--out",
        str(tmp_path / "x.json"),
        "--context-depth",
        "0",
        "-q",
    )
    assert result.exit_code == 0 and (tmp_path / "x.csv").is_file()
    assert load_learned_grammar(tmp_path / "x.json").keys()[0] == ("horizontal", (), "STM")


def test_learn_grammar_reads_sexp_files(tmp_path):
    exp = make_experiment(tmp_path / "sexp", fmt="sexp")
    assert run("learn-grammar", "--from", str(exp), "-q").exit_code == 0
    assert load_learned_grammar(exp / "grammar.json").arv("vertical", ("2.3",), "VAR") == {
        "7.1": 0,
        "7.2": 0,
        "7.3": 56,
    }


def test_learn_grammar_bad_input(tmp_path, experiment):
    one_line_error(
        run("learn-grammar", "--from", str(tmp_path / "missing")), "no such experiment directory"
    )
    (tmp_path / "empty").mkdir()
    one_line_error(run("learn-grammar", "--from", str(tmp_path / "empty")), "no summary.json")
    for bad in ("-1", "99", "abc", "1.5"):
        one_line_error(
            run("learn-grammar", "--from", str(experiment), "--context-depth", bad),
            "--context-depth must be an integer in 0..8",
        )
    one_line_error(
        run("learn-grammar", "--from", str(experiment), "--smoothing", "-1"), "--smoothing"
    )
    (tmp_path / "broken").mkdir()
    runs = {"runs": [{"run": 0, "best_fitness": 1, "best_xml": "best/none.xml"}]}
    (tmp_path / "broken" / "summary.json").write_text(json.dumps(runs))
    one_line_error(
        run("learn-grammar", "--from", str(tmp_path / "broken")), "none.xml: no such genotype file"
    )
    (tmp_path / "broken" / "summary.json").write_text("{not json")
    one_line_error(run("learn-grammar", "--from", str(tmp_path / "broken")), "summary.json")
    (tmp_path / "broken" / "summary.json").write_text('{"runs": []}')
    one_line_error(run("learn-grammar", "--from", str(tmp_path / "broken")), 'no "runs"')


def show_json(*args: str) -> dict:
    result = run("show-grammar", *args, "--json")
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_show_grammar(experiment, tmp_path):
    assert run("learn-grammar", "--from", str(experiment), "-q").exit_code == 0
    path = str(experiment / "grammar.json")
    table = run("show-grammar", path)  # the rich table renders; its text is not asserted on
    assert table.exit_code == 0, table.output
    data = show_json(path)
    assert data["context_depth"] == 1 and data["programs"] == 56
    stm1 = [r for r in data["rows"] if r["context"] == "9.1" and r["rule"] == "2.1"]
    assert len(stm1) == 1 and stm1[0]["rhs"] == "STM1"
    assert round(stm1[0]["pd"], 2) == 0.34 and stm1[0]["arv"] == 19
    top = show_json(path, "--top", "1")["rows"]
    contexts = {(r["expression"], r["context"], r["lhs"]) for r in top}
    assert contexts == {("horizontal", "3", "OP1")}  # the one context furthest from uniform
    assert round(top[0]["tv"], 2) == 0.83
    assert {r["rhs"] for r in top if r["pd"] == 1.0} == {"sin"}  # (sin time) tails
    other = tmp_path / "smooth"
    assert (
        run(
            "learn-grammar",
            "--from",
            str(experiment),
            "--smoothing",
            "1",
            "--out",
            str(other),
            "-q",
        ).exit_code
        == 0
    )
    diff = show_json(path, "--compare", str(other) + ".json", "--top", "3")["rows"]
    assert len({(r["expression"], r["context"], r["lhs"]) for r in diff}) == 3
    assert all(abs(r["delta"] - (r["pd_second"] - r["pd_first"])) < 1e-12 for r in diff)
    assert max(r["tv"] for r in diff) > 0
    same = show_json(path, "--compare", path)["rows"]
    assert same and all(r["delta"] == 0 and r["tv"] == 0 for r in same)


def test_show_grammar_bad_input(experiment, tmp_path):
    one_line_error(run("show-grammar", str(tmp_path / "none.json")), "no such learned grammar")
    assert run("learn-grammar", "--from", str(experiment), "-q").exit_code == 0
    path = str(experiment / "grammar.json")
    one_line_error(run("show-grammar", path, "--top", "0"), "--top must be an integer")
    one_line_error(
        run("show-grammar", path, "--compare", str(experiment / "summary.json")),
        "not a learned grammar",
    )
    k2 = tmp_path / "k2"
    assert (
        run(
            "learn-grammar",
            "--from",
            str(experiment),
            "--context-depth",
            "2",
            "--out",
            str(k2),
            "-q",
        ).exit_code
        == 0
    )
    one_line_error(
        run("show-grammar", path, "--compare", str(k2) + ".json"), "context depth 1 and 2"
    )
