"""Every version's meaning is in snakebot.migrations: each field that feeds a cache key is
listed there with the version that added it, older configs mean what they meant, and
the cache keys of every config version stay as that version wrote them."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import sqlite3
from pathlib import Path

import pytest
import yaml

from snakebot import migrations
from snakebot.config import (
    LEGACY_VALUES,
    ExperimentConfig,
    OperatorChoice,
    PhysicsConfig,
    load_config,
)
from snakebot.fidelity import Fidelity, full_fidelity, reference_fidelity, screen_fidelity
from snakebot.store.database import ADDED_COLUMNS, DB_NAME, SCHEMA, SCHEMA_VERSION, Store

REPO = Path(__file__).resolve().parents[1]


def _names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def test_every_physics_field_is_listed_with_the_version_that_added_it():
    listed = [f.name for f in migrations.PHYSICS_KEY_FIELDS]
    assert len(listed) == len(set(listed))
    # A new PhysicsConfig field fails here until migrations lists it: its version and
    # the value that means the physics of before (which keeps the older keys).
    assert set(listed) == set(_names(PhysicsConfig))
    for f in migrations.PHYSICS_KEY_FIELDS:
        assert 1 <= f.since <= migrations.CONFIG_VERSION, f.name
    neutral = {f.name: f.neutral for f in migrations.PHYSICS_KEY_FIELDS if f.since > 1}
    dataclasses.replace(PhysicsConfig(), **neutral).validate()  # a physics of its own


def test_every_field_of_a_fidelity_is_keyed_or_said_not_to_be():
    keyed = [f.name for f in migrations.FIDELITY_KEY_FIELDS]
    assert sorted(keyed) == sorted(_names(Fidelity))
    # a fitness is keyed by its name and parameters (Fidelity.cache_salt)
    unkeyed = set(migrations.UNKEYED_FIELDS["OperatorChoice"])
    assert set(_names(OperatorChoice)) == {"name", "params"} | unkeyed
    for f in migrations.FIDELITY_KEY_FIELDS:
        assert 1 <= f.since <= migrations.CONFIG_VERSION, f.name


def test_the_versions_are_numbered_in_order():
    assert [v.number for v in migrations.CONFIG_VERSIONS] == list(
        range(1, migrations.CONFIG_VERSION + 1)
    )
    assert ExperimentConfig().config_version == migrations.CONFIG_VERSION
    assert [s.number for s in migrations.STORE_SCHEMAS] == list(range(1, SCHEMA_VERSION + 1))
    assert ADDED_COLUMNS["trials"] == [("dx", "REAL"), ("dy", "REAL")]


def test_what_a_version_changed_names_config_keys():
    sections = {f.name: f.type for f in dataclasses.fields(ExperimentConfig)}
    for version in migrations.CONFIG_VERSIONS:
        for section, values in version.before.items():
            assert section in sections, (version.number, section)
            known = _names(getattr(ExperimentConfig(), section).__class__)
            assert set(values) <= set(known), (version.number, section)


def test_older_configs_mean_the_values_of_their_time():
    """The values each older version means by the keys it omits, as config.py held them
    before they moved to snakebot.migrations."""
    full_stop = {"fidelity": {"stop_confirmation": "full"}}
    ramped = {**full_stop, "adaptation": {"initialization": "ramped"}}
    version_2 = {
        "physics": {"solver": "step", "friction_directions": "axes"},
        "fidelity": {"stop_confirmation": "full", "heading_step_deg": 22.5, "racing": False},
        "adaptation": {"initialization": "ramped"},
    }
    version_1 = {
        "physics": {
            "solver": "step",
            "friction_directions": "axes",
            "rolling_model": "rows",
            "step_memory_reserve": 65536,
            "initial_heading": 0.0,
            "substeps": 10,
        },
        "fidelity": {
            "stop_confirmation": "full",
            "heading_step_deg": 22.5,
            "racing": False,
            "trials": 1,
            "screen_substeps": 0,
            "screen_solver": "same",
        },
        "adaptation": {"initialization": "ramped"},
    }
    assert LEGACY_VALUES == {1: version_1, 2: version_2, 3: ramped, 4: full_stop}


#: Cache salts of config versions 1 and 3-5 as they were before snakebot.migrations
#: (sha256 prefixes of Fidelity.cache_salt((3, 7)); version 2's: tests/test_fidelity.py).
#: Version 1's full fidelity is a single trial of the original physics: the first format.
SALTS = {
    (1, "paper", "full"): "5cc9dc78285e5a3b",
    (1, "paper", "reference"): "d954967c887e1fa5",
    (1, "smoke", "full"): "5a70b8abd2744d1f",
    (1, "smoke", "reference"): "21769abf35952c36",
    (3, "paper", "full"): "124e7e41a994d5d7",
    (3, "paper", "screen"): "f4520b3559f5d070",
    (3, "paper", "reference"): "1bdeddeb996c75d7",
    (3, "smoke", "full"): "fe3d36890bf2e60f",
    (3, "smoke", "screen"): "45dc860373e21c1b",
    (3, "smoke", "reference"): "0062a9b1d9a04dd4",
    (4, "paper", "full"): "124e7e41a994d5d7",
    (4, "smoke", "screen"): "45dc860373e21c1b",
    (5, "paper", "full"): "124e7e41a994d5d7",
    (5, "paper", "screen"): "f4520b3559f5d070",
    (5, "paper", "reference"): "1bdeddeb996c75d7",
    (5, "smoke", "full"): "fe3d36890bf2e60f",
    (5, "smoke", "screen"): "45dc860373e21c1b",
    (5, "smoke", "reference"): "0062a9b1d9a04dd4",
}


@pytest.mark.parametrize(("version", "name", "level"), list(SALTS))
def test_every_version_keeps_its_cache_keys(version, name, level):
    data = yaml.safe_load((REPO / "experiments" / f"{name}.yaml").read_text())
    data["config_version"] = version
    config = load_config(ExperimentConfig, None, data)
    fidelity = {
        "full": full_fidelity(config),
        "screen": screen_fidelity(config),
        "reference": reference_fidelity(config.physics),
    }[level]
    assert fidelity is not None
    assert (
        hashlib.sha256(fidelity.cache_salt((3, 7))).hexdigest()[:16] == SALTS[version, name, level]
    )


def test_a_field_added_later_is_in_the_key_only_away_from_its_neutral_value():
    later = [f for f in migrations.PHYSICS_KEY_FIELDS if f.since > migrations.KEY_FORMAT]
    neutral = dataclasses.replace(PhysicsConfig(), **{f.name: f.neutral for f in later})
    salt = Fidelity("full", neutral).cache_salt(()).decode()
    assert not any(f"{f.name}=" in salt for f in later)
    assert "friction_directions='slip'" in Fidelity("full", PhysicsConfig()).cache_salt(()).decode()
    first = dataclasses.replace(neutral, rolling_model="rows")  # version 1's physics
    assert Fidelity("full", first).cache_salt(()).startswith(b"(PhysicsConfig(segments=")
    turned = dataclasses.replace(first, initial_heading=0.5)  # added by version 2
    assert Fidelity("full", turned).cache_salt(()).startswith(b"(Fidelity(name='full'")


def test_a_schema_1_store_is_read_as_it_is_and_migrated_when_written(tmp_path):
    db = sqlite3.connect(tmp_path / DB_NAME)
    db.executescript(SCHEMA)  # the tables of schema 1, without the columns added since
    db.execute("INSERT INTO meta VALUES ('schema_version', '1')")
    db.execute("INSERT INTO runs (run_key, ordinal, spec) VALUES ('run-00', 0, '{}')")
    db.execute(
        "INSERT INTO individuals VALUES ('run-00', 0, 0, 'init', '<g/>', 'h', 1.5, 1, "
        "'', 80.0, 0.2)"
    )
    db.commit()
    db.close()
    with contextlib.closing(Store.open(tmp_path, readonly=True)) as store:
        assert store.schema_version() == 1
        assert store.trials("run-00") == []
        ((_, individual),) = store.individuals("run-00")
        assert individual.fidelity == migrations.SCHEMA_1_FIDELITY
        assert (individual.displacement_m, individual.direction_deg) == (0.2, 80.0)
    with contextlib.closing(Store.open(tmp_path)) as store:
        assert store.meta("migrated_from") == "1"
        assert store.schema_version() == SCHEMA_VERSION
    db = sqlite3.connect(tmp_path / DB_NAME)
    columns = {row[1] for row in db.execute("PRAGMA table_info(individuals)")}
    db.close()
    assert {name for name, _ in ADDED_COLUMNS["individuals"]} <= columns
