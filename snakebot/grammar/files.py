"""The files of a learned grammar: grammar.json (loadable) and grammar.csv (the table).

grammar.json records the grammar G* was learned over (``"grammar"``: the BNF file's
name, the digest of its rules and its text), so the table is read back over those
rules and refused with any other; a file without that record (written before
grammar files) was learned over the packaged grammar of Fig. 4.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from snakebot.errors import ConfigError, SnakegpError
from snakebot.grammar.cfg import RuleSet, default_rules, rules_from_text
from snakebot.grammar.learned import START, Key, LearnedGrammar, SourceProgram, check_options
from snakebot.reading import read_text

FORMAT = "snakegp-learned-grammar"
VERSION = 1
CSV_COLUMNS = ("expression", "context", "lhs", "rule", "rhs", "arv", "pd")
CSV_HEADER = ",".join(CSV_COLUMNS)


def to_dict(grammar: LearnedGrammar) -> dict[str, Any]:
    """G* as grammar.json holds it: its settings, the grammar it was learned over (name,
    digest and BNF), the programs it was learned from and every table entry."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "context_depth": grammar.context_depth,
        "reward": grammar.reward,
        "smoothing": grammar.smoothing,
        "start_marker": START,
        "source": grammar.source,
        "grammar": {
            "name": grammar.rules.name,
            "sha256": grammar.rules.digest,
            "bnf": grammar.rules.text or grammar.rules.canonical(),
        },
        "programs": [
            {
                "run": p.run,
                "file": p.file,
                "fitness": p.fitness,
                "horizontal": p.horizontal,
                "vertical": p.vertical,
            }
            for p in grammar.programs
        ],
        "entries": [
            {
                "expression": e.expression,
                "context": list(e.context),
                "lhs": e.lhs,
                "rule": e.rule_id,
                "rhs": " ".join(e.rhs),
                "arv": _number(e.arv),
                "pd": round(e.pd, 6),
            }
            for e in grammar.entries()
        ],
    }


def to_json(grammar: LearnedGrammar) -> str:
    """G* as the text of grammar.json (:func:`to_dict`, keys sorted)."""
    return json.dumps(to_dict(grammar), indent=1, sort_keys=True) + "\n"


def to_csv(grammar: LearnedGrammar) -> str:
    """G*'s table as grammar.csv: one row per context and alternative, with its ARV and pd."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for e in grammar.entries():
        writer.writerow(
            [
                e.expression,
                " ".join(e.context),
                e.lhs,
                e.rule_id,
                " ".join(e.rhs),
                _number(e.arv),
                f"{e.pd:.6f}",
            ]
        )
    return buffer.getvalue()


def save_grammar(
    grammar: LearnedGrammar, json_path: str | Path, csv_path: str | Path | None = None
) -> None:
    """Write grammar.json (loadable) and, unless ``csv_path`` is None, the CSV table;
    each atomically (written aside, then renamed)."""
    outputs = [(Path(json_path), to_json(grammar))]
    if csv_path is not None:
        outputs.append((Path(csv_path), to_csv(grammar)))
    for path, text in outputs:
        tmp = path.with_name(f".{path.name}.tmp")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(path)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise ConfigError(f"{path}: cannot write ({exc.strerror})") from None


def from_dict(data: Any, rules: RuleSet | None = None, label: str = "grammar") -> LearnedGrammar:
    """The learned grammar of grammar.json's data, over the rules it was learned on;
    with ``rules``, those must be the same grammar (a one-line ConfigError if not)."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ConfigError(f'{label}: not a learned grammar (no "format": "{FORMAT}")')
    if data.get("version") != VERSION:
        raise ConfigError(
            f"{label}: learned grammar version {data.get('version')!r} is not supported "
            f"(expected {VERSION})"
        )
    try:
        depth, reward, smoothing = data["context_depth"], data["reward"], data["smoothing"]
        entries = data["entries"]
        raw_programs = data.get("programs", [])
    except KeyError as exc:
        raise ConfigError(f"{label}: missing key {exc.args[0]!r}") from None
    try:
        check_options(depth, reward, smoothing)
    except ConfigError as exc:
        raise ConfigError(f"{label}: {exc}") from None
    learned_on = learned_rules(data.get("grammar"), label)
    if rules is not None and rules.digest != learned_on.digest:
        raise ConfigError(
            f"{label} was learned over the grammar {learned_on.name} (sha256 "
            f"{learned_on.digest[:12]}), not over {rules.name} ({rules.digest[:12]}): learn "
            "G* again from an experiment evolved with that grammar"
        )
    rules = rules if rules is not None else learned_on
    arv: dict[Key, dict[str, float]] = {}
    try:
        for e in entries:
            key = (e["expression"], tuple(e["context"]), e["lhs"])
            value = e["arv"]
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"arv must be a number, got {value!r}")
            rules_of = arv.setdefault(key, {})
            if e["rule"] in rules_of:  # two values for one entry: which one is meant?
                raise ConfigError(
                    f"rule {e['rule']} appears twice for {e['lhs']} in context "
                    f"{list(e['context'])} of {e['expression']}"
                )
            rules_of[e["rule"]] = float(value)
        programs = [
            SourceProgram(
                str(p["horizontal"]),
                str(p["vertical"]),
                float(p["fitness"]),
                p.get("run"),
                p.get("file"),
            )
            for p in raw_programs
        ]
        return LearnedGrammar(
            arv,
            context_depth=depth,
            reward=reward,
            smoothing=smoothing,
            rules=rules,
            source=data.get("source"),
            programs=programs,
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, SnakegpError):
            raise ConfigError(f"{label}: {exc}") from None
        raise ConfigError(f"{label}: malformed entry ({exc})") from None


def learned_rules(record: Any, label: str) -> RuleSet:
    """The rules a grammar.json's ``"grammar"`` record names (None: the packaged grammar,
    which every table written before the record was learned over)."""
    if record is None:
        return default_rules()
    fields = ("name", "sha256", "bnf")
    if not isinstance(record, dict) or not all(isinstance(record.get(f), str) for f in fields):
        raise ConfigError(f'{label}: "grammar" must hold the strings {", ".join(fields)}')
    rules = rules_from_text(record["bnf"], record["name"], f"{label} (its grammar's text)")
    if rules.digest != record["sha256"]:
        raise ConfigError(
            f'{label}: the grammar text it holds does not match its "sha256" (edited by hand?)'
        )
    return rules


def load_learned_grammar(path: str | Path, rules: RuleSet | None = None) -> LearnedGrammar:
    """Read a grammar.json written by :func:`save_grammar` (over ``rules``, which must be
    the grammar it was learned over; default: that grammar)."""
    path = Path(path)
    text = read_text(path, "learned grammar", ConfigError)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(
            f"{path}: not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    except RecursionError:
        raise ConfigError(f"{path}: JSON nested too deeply") from None
    return from_dict(data, rules, label=str(path))


def _number(value: float) -> int | float:
    return int(value) if float(value).is_integer() and abs(value) < 2**53 else value
