"""Grammar files: what is checked (each error names the file and line), digests, G*'s record."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from snakebot.config import ExperimentConfig, load_config
from snakebot.errors import ConfigError
from snakebot.gp import config_rules, genotype_from_sexprs, load_grammar_file, raw_values
from snakebot.grammar import LearnedGrammar, default_rules, load_learned_grammar, save_grammar
from snakebot.grammar.files import to_dict

REPO = Path(__file__).resolve().parents[2]
FIG4 = REPO / "snakebot" / "grammar" / "snakebot.bnf"
SERPENOID = REPO / "experiments" / "grammars" / "serpenoid.bnf"

GOOD = """\
(1)        GP        ::= STM
(2.1-2.3)  STM       ::= STM1 | VAR | CONST
(3)        STM1      ::= OP1 STM
(4.1-4.2)  OP1       ::= sin | cos
(7.1-7.2)  VAR       ::= time | ADF [vertical]
(9)        CONST     ::= 0.5
"""


def write(tmp_path: Path, text: str, name: str = "g.bnf") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def replaced(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


def test_a_small_grammar_loads_and_evaluates(tmp_path):
    rules = load_grammar_file(write(tmp_path, GOOD))
    assert rules.name == "g.bnf" and rules.start == "GP"
    assert [a.rhs[0] for a in rules.alternatives("OP1", "vertical")] == ["sin", "cos"]
    assert rules.where("4.2") == f"{tmp_path / 'g.bnf'}:4"
    genotype = genotype_from_sexprs("(cos time)", "(sin ADF)", rules)
    h, v = raw_values(genotype, steps=3, joints=2)
    assert h[:, 0].tolist() == pytest.approx([1.0, 0.5403023058681398, -0.4161468365471424])
    assert v[1, 0] == pytest.approx(0.5143952585235492)  # sin(cos(1))


def test_the_fig4_file_is_the_default_grammar():
    rules = load_grammar_file(FIG4)
    assert rules is not default_rules()
    assert rules.digest == default_rules().digest
    assert rules.canonical() == default_rules().canonical()
    assert config_rules(ExperimentConfig()) is default_rules()


def test_comments_and_layout_do_not_change_the_digest(tmp_path):
    a = load_grammar_file(write(tmp_path, GOOD, "a.bnf"))
    spaced = "# a comment\n\n" + GOOD.replace("::= sin | cos", "::=   sin |   cos  # two")
    b = load_grammar_file(write(tmp_path, spaced, "b.bnf"))
    c = load_grammar_file(write(tmp_path, replaced("sin | cos", "cos | sin"), "c.bnf"))
    assert a.digest == b.digest != c.digest


def test_the_example_grammar_is_fig4_reduced():
    rules = load_grammar_file(SERPENOID)
    assert [a.rhs[0] for a in rules.alternatives("OP2", "horizontal")] == ["+", "-", "*"]
    assert [a.rhs[0] for a in rules.alternatives("CONST_PI", "vertical")] == [
        "3.1416",
        "1.5708",
        "0.7854",
    ]
    genotype = genotype_from_sexprs("(* 0.7854 (sin time))", "(+ ADF segment_id)", rules)
    h, _v = raw_values(genotype, steps=2, joints=1)
    assert h[1, 0] == pytest.approx(0.7854 * 0.8414709848078965)


BAD = {
    "syntax": (replaced("(3)        STM1      ::=", "(3)        STM1      ->"), 3, "expected"),
    "bad ids": (replaced("(4.1-4.2)", "(4.1-5.2)"), 4, "bad rule ids"),
    "too many ids": (replaced("(4.1-4.2)", "(4.1-4.3)"), 4, "number 3 but the rule has 2"),
    "duplicate id": (replaced("(9)  ", "(3)  "), 6, "rule id 3 is used twice"),
    "undefined nonterminal": (replaced("OP1 STM", "OP1 STMX"), 3, "STMX"),
    "unknown function": (replaced("sin | cos", "sin | tan"), 4, "no function 'tan'"),
    "unknown terminal": (replaced("time | ADF", "time | speed"), 5, "'speed' is neither"),
    "adf in horizontal": (replaced("ADF [vertical]", "ADF"), 5, "only in the vertical"),
    "unreachable rule": (GOOD + "(10) EXTRA ::= time\n", 7, "EXTRA is not reachable"),
    "no way out": (
        "(1) GP ::= STM\n(2) STM ::= STM1\n(3) STM1 ::= OP1 STM\n(4) OP1 ::= sin\n",
        1,
        "GP cannot derive a string of terminals",
    ),
    "start symbol": (replaced("GP        ::= STM", "GP        ::= STM STM"), 1, "start symbol"),
    "statement shape": (replaced("OP1 STM", "OP1 VAR"), 3, "not of the form X -> OP STM"),
    "function twice": (replaced("sin | cos", "sin | sin"), 4, "function 'sin' of 1"),
    "constant twice": (
        replaced("(9)        CONST     ::= 0.5", "(9.1-9.2) CONST ::= 0.5 | .5"),
        6,
        "defined twice",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_grammar_is_a_config_error_naming_file_and_line(tmp_path, case):
    text, line, fragment = BAD[case]
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_grammar_file(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: "), message
    assert fragment in message, message


def test_no_statement_rule_names_the_file(tmp_path):
    path = write(tmp_path, "(1) GP ::= time\n")
    with pytest.raises(ConfigError, match=f"^{path}: the grammar has no STM rule"):
        load_grammar_file(path)


def test_unreadable_grammar_files(tmp_path):
    with pytest.raises(ConfigError, match="no such grammar file"):
        load_grammar_file(tmp_path / "missing.bnf")
    with pytest.raises(ConfigError, match="is a directory"):
        load_grammar_file(tmp_path)
    binary = tmp_path / "b.bnf"
    binary.write_bytes(b"\xff\xfe(\x00")
    with pytest.raises(ConfigError, match="UTF-16 text; save it as UTF-8"):
        load_grammar_file(binary)


def test_a_config_names_its_grammar_relative_to_itself(tmp_path, monkeypatch):
    folder = tmp_path / "configs"
    folder.mkdir()
    write(folder, GOOD, "mine.bnf")
    (folder / "exp.yaml").write_text("grammar_file: mine.bnf\nruns: 1\n", encoding="utf-8")
    config = load_config(ExperimentConfig, folder / "exp.yaml")
    assert Path(config.grammar_file) == folder / "mine.bnf"
    assert config_rules(config).name == "mine.bnf"
    absolute = load_config(ExperimentConfig, None, {"grammar_file": str(SERPENOID)})
    assert config_rules(absolute).digest == load_grammar_file(SERPENOID).digest
    monkeypatch.chdir(folder)  # --bnf and --set: relative to the working directory
    given = load_config(ExperimentConfig, None, {"grammar_file": "mine.bnf"})
    assert Path(given.grammar_file) == folder / "mine.bnf"
    with pytest.raises(ConfigError, match="config key 'grammar_file' must be a string"):
        load_config(ExperimentConfig, None, {"grammar_file": 3})


def _learned(rules) -> LearnedGrammar:
    genotype = genotype_from_sexprs("(sin time)", "(cos ADF)", rules)
    return LearnedGrammar.learn([(genotype, 10.0)], rules=rules, source="test")


def test_a_learned_table_records_its_grammar_and_refuses_another(tmp_path):
    rules = load_grammar_file(write(tmp_path, GOOD))
    path = tmp_path / "grammar.json"
    save_grammar(_learned(rules), path)
    record = json.loads(path.read_text())["grammar"]
    assert record["name"] == "g.bnf" and record["sha256"] == rules.digest
    again = load_learned_grammar(path)  # over the grammar it records
    assert again.rules.digest == rules.digest
    assert again.arv("horizontal", ("4.1",), "STM")["2.2"] == 1.0
    with pytest.raises(ConfigError) as info:
        load_learned_grammar(path, default_rules())
    message = str(info.value)
    assert f"learned over the grammar g.bnf (sha256 {rules.digest[:12]})" in message
    assert f"not over snakebot.bnf ({default_rules().digest[:12]})" in message


def test_a_table_without_a_record_was_learned_over_fig4(tmp_path):
    data = to_dict(_learned(default_rules()))
    del data["grammar"]  # as learn-grammar wrote it before grammar files
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data))
    assert load_learned_grammar(path).rules is default_rules()
    assert load_learned_grammar(path, load_grammar_file(FIG4)).rules.name == "snakebot.bnf"
    with pytest.raises(ConfigError, match="learned over the grammar snakebot.bnf"):
        load_learned_grammar(path, load_grammar_file(SERPENOID))


def test_an_edited_record_is_refused(tmp_path):
    data = to_dict(_learned(default_rules()))
    data["grammar"]["bnf"] = data["grammar"]["bnf"].replace("sqrt", "sqr2")
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match='does not match its "sha256"'):
        load_learned_grammar(path)
