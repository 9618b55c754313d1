"""docs/config.md covers every config key, generated from the config classes; `snakegp
config` prints the resolved config and exits."""

from __future__ import annotations

from pathlib import Path

import yaml
from click.testing import CliRunner
from snakegp.main import main

from snakebot.config import ExperimentConfig, from_mapping, load_config, to_mapping
from snakebot.config_reference import KEYS, keys, reference

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.yaml"


def test_every_config_key_has_an_entry_and_no_entry_is_stale():
    names = [name for name, _annotation, _default in keys()]
    assert sorted(names) == sorted(KEYS), set(names) ^ set(KEYS)


def test_docs_config_md_is_the_generated_reference():
    text = (REPO / "docs" / "config.md").read_text(encoding="utf-8")
    assert text == reference(), "run: python -m snakebot.config_reference > docs/config.md"
    for name in KEYS:
        assert f"| `{name}` |" in text


def test_snakegp_config_prints_the_resolved_config_as_yaml():
    result = CliRunner().invoke(
        main, ["config", "--config", str(SMOKE), "--set", "evolution.population=12"]
    )
    assert result.exit_code == 0, result.output
    printed = from_mapping(ExperimentConfig, yaml.safe_load(result.stdout))
    expected = load_config(ExperimentConfig, SMOKE, {"evolution": {"population": 12}})
    assert printed == expected
    alone = CliRunner().invoke(main, ["config"])  # the defaults
    assert yaml.safe_load(alone.stdout) == to_mapping(ExperimentConfig())


def test_snakegp_config_refuses_a_bad_key_in_one_line():
    result = CliRunner().invoke(main, ["config", "--set", "evolution.populaton=3"])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert "evolution.populaton" in result.stderr
