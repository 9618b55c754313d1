"""What every version of snakegp's formats means, as data: the config versions, the
store schemas, and the fields of a fitness's cache key with the version that added each.

A config of an older ``config_version`` means the defaults of its time: each
:class:`ConfigVersion` says what it changed and, in ``before``, the values the
version before meant for those keys (:mod:`snakebot.config` fills a config's
omitted keys from them). A store of an older schema is read as it is and
migrated when it is written: each :class:`StoreSchema` says what it added
(:mod:`snakebot.store.database` adds its columns). A fitness's cache key names
the fidelity's fields (:meth:`snakebot.fidelity.Fidelity.cache_salt`) from
:data:`PHYSICS_KEY_FIELDS` and :data:`FIDELITY_KEY_FIELDS`, where a field added
after the key's format leaves the key at its ``neutral`` value, so a run of an
older version resumes with the keys it stored. Every field of the classes that
feed the key is listed here, keyed or not (a test checks it): adding a field
means saying here when it came and what value means the physics of before.

Data written before some record was kept has a reading too: the functions at the
end. The readings that need an experiment's files stay with them: a schema-1
store's config in config.yaml (:mod:`snakebot.store.directory`), an adaptation
sweep begun before sweeps kept their inputs (:mod:`snakebot.experiments.adapt`),
a gait labelled by its direction alone
(:func:`snakebot.experiments.best_of_run.run_gait`). A name that changed with its
meaning kept, in a config or in what an experiment writes, is listed last with
its older spelling, which still reads. This module imports nothing of snakebot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class ConfigVersion:
    """One ``config_version``: what it changed, and the values the version before meant
    for the keys it changed or added (what a config of an older version that omits
    them gets)."""

    number: int
    changes: str
    before: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)


CONFIG_VERSIONS: tuple[ConfigVersion, ...] = (
    ConfigVersion(1, "the first format; a config without config_version was written then"),
    ConfigVersion(
        2,
        "added physics.rolling_model, physics.step_memory_reserve, physics.initial_heading "
        "and fidelity, and changed the default physics (rows at 5 ms became a screened "
        "torque model whose fitness is the mean of four headings at 1.25 ms)",
        before={
            "physics": {
                "rolling_model": "rows",
                "step_memory_reserve": 65536,
                "initial_heading": 0.0,
                "solver": "step",
                "substeps": 10,
            },
            "fidelity": {"trials": 1, "screen_substeps": 0, "screen_solver": "same"},
        },
    ),
    ConfigVersion(
        3,
        "added physics.friction_directions and fidelity.racing*, and made confirmations "
        "cheaper (docs/physics.md, 'The confirmation study')",
        before={
            "physics": {"solver": "step", "friction_directions": "axes"},
            "fidelity": {"heading_step_deg": 22.5, "racing": False},
        },
    ),
    ConfigVersion(
        4,
        "added adaptation.initialization (default: generation 0 drawn from the grammar "
        "under test; before, ramped half-and-half), adaptation.place_champions (spelt "
        "seed_champions then: RENAMED_CONFIG_KEYS) and adaptation.crossover",
        before={"adaptation": {"initialization": "ramped"}},
    ),
    ConfigVersion(
        5,
        "added fidelity.stop_confirmation (a run stops only on a best that holds at the "
        "reference; before, on its full-fidelity fitness) and the readings "
        "physics.damage_mode, physics.time_unit and physics.angle_saturation",
        before={"fidelity": {"stop_confirmation": "full"}},
    ),
)
#: The version of the config format this snakegp writes.
CONFIG_VERSION = CONFIG_VERSIONS[-1].number
#: The version of a config without ``config_version``: written before versions existed.
UNVERSIONED_CONFIG = CONFIG_VERSIONS[0].number


@dataclass(frozen=True)
class StoreSchema:
    """One schema of the results store: what it changed, and the columns it added to
    the tables of the schema before (name, SQL declaration)."""

    number: int
    changes: str
    added_columns: Mapping[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)


STORE_SCHEMAS: tuple[StoreSchema, ...] = (
    StoreSchema(
        1,
        "runs, generations and individuals; the config in config.yaml only; no trials "
        "table: every fitness was a single trial at full fidelity",
    ),
    StoreSchema(
        2,
        "the config, grammar and operators in meta; the logbook's spread and tree sizes; "
        "each individual's fidelity, parents, sizes and mutation point; every measured "
        "fitness (the evaluation cache) in a trials table, with its raw measures",
        added_columns={
            "generations": (
                ("std", "REAL"),
                ("cpu_s", "REAL NOT NULL DEFAULT 0"),
                ("size_h_mean", "REAL"),
                ("size_h_max", "INTEGER"),
                ("depth_h_mean", "REAL"),
                ("depth_h_max", "INTEGER"),
                ("size_v_mean", "REAL"),
                ("size_v_max", "INTEGER"),
                ("depth_v_mean", "REAL"),
                ("depth_v_max", "INTEGER"),
            ),
            "individuals": (
                ("fidelity", "TEXT NOT NULL DEFAULT 'full'"),
                ("parent_a", "INTEGER"),
                ("parent_b", "INTEGER"),
                ("size_h", "INTEGER"),
                ("depth_h", "INTEGER"),
                ("size_v", "INTEGER"),
                ("depth_v", "INTEGER"),
                # where a mutation put its grammar-derived subtree (NULL: no mutation, or
                # a store written before these columns): the expression and preorder index
                ("mutated_expression", "TEXT"),
                ("mutated_node", "INTEGER"),
            ),
            # the raw measures of a fitness (NULL in a store written before they were kept)
            "trials": (("dx", "REAL"), ("dy", "REAL")),
        },
    ),
    StoreSchema(
        3,
        "one word, one meaning (docs/glossary.md): a run's spec keeps its arm as 'arm' and "
        "its champions' count as 'champions', a generation's usage counts are "
        "extra['usage'], an adaptation keeps G* as meta 'gstar' and its champions as "
        "'healthy_champions' (schema 2's 'grammar', 'seeds', extra['grammar'], 'grammar' and "
        "'healthy_seeds': STORED_NAMES). A store migrated from 2 keeps the old names in "
        "what it wrote before; both are read",
    ),
    StoreSchema(
        4,
        "a champion placed unchanged in generation 0 has the origin 'champion' (schema 3 "
        "and before: 'seed', STORED_VALUES), and the views' usage columns are named "
        "usage_* (grammar_* before); a run's last generation index is the runs table's "
        "column last_generation (renamed from generations, RENAMED_COLUMNS, when the store "
        "is opened for writing) and summaries' 'last_generation'. Older code would miss "
        "the champions, so it refuses this schema. A store migrated from 3 keeps 'seed' in "
        "what it wrote before; both are read as 'champion'",
    ),
)

#: Store columns renamed in place (``ALTER TABLE ... RENAME COLUMN``) when a store of an
#: older schema is opened for writing: table -> {new: old}; a store opened only to be
#: read keeps the old name, which the readers take too (schema 4).
RENAMED_COLUMNS: dict[str, dict[str, str]] = {"runs": {"last_generation": "generations"}}
#: The schema this snakegp writes (it reads every schema of STORE_SCHEMAS).
SCHEMA_VERSION = STORE_SCHEMAS[-1].number
#: The fidelity of every fitness of a schema-1 store (individuals without a fidelity).
SCHEMA_1_FIDELITY = "full"


def added_columns() -> dict[str, list[tuple[str, str]]]:
    """Every column the schemas after 1 added, table by table, in the order added."""
    out: dict[str, list[tuple[str, str]]] = {}
    for schema in STORE_SCHEMAS[1:]:
        for table, columns in schema.added_columns.items():
            out.setdefault(table, []).extend(columns)
    return out


# -- the cache key ----------------------------------------------------------------------


@dataclass(frozen=True)
class KeyField:
    """A field of a fitness's cache key, with the config version that added it. A field
    added after a key format (:data:`FIRST_KEY_FORMAT`, :data:`KEY_FORMAT`) is in that
    format's keys only when it differs from ``neutral``, the value that means what a
    key of before meant."""

    name: str
    since: int
    neutral: Any = None


#: The fields of PhysicsConfig in the order a key names them.
PHYSICS_KEY_FIELDS: tuple[KeyField, ...] = (
    KeyField("segments", 1),
    KeyField("radius", 1),
    KeyField("mass", 1),
    KeyField("angle_limit", 1),
    KeyField("servo_gain", 1),
    KeyField("max_torque", 1),
    KeyField("friction_mu", 1),
    KeyField("rolling_friction", 1),
    KeyField("rolling_model", 2, "rows"),
    KeyField("friction_directions", 3, "axes"),
    KeyField("contact_erp", 1),
    KeyField("contact_cfm", 1),
    KeyField("self_collision", 1),
    KeyField("damage_mode", 5, "limp"),
    KeyField("time_unit", 5, "step"),
    KeyField("angle_saturation", 5, "clamp"),
    KeyField("gravity", 1),
    KeyField("erp", 1),
    KeyField("cfm", 1),
    KeyField("solver", 1),
    KeyField("substeps", 1),
    KeyField("iterations", 1),
    KeyField("ode_seed", 1),
    KeyField("step_memory_reserve", 2, 65536),
    KeyField("initial_heading", 2, 0.0),
    KeyField("control_steps", 1),
    KeyField("control_dt", 1),
    KeyField("max_speed", 1),
    KeyField("max_joint_gap", 1),
)
#: The fields of a Fidelity in the order a key names them (``physics`` as above;
#: ``fitness`` as its name and parameters).
FIDELITY_KEY_FIELDS: tuple[KeyField, ...] = (
    KeyField("name", 2),
    KeyField("physics", 1),
    KeyField("headings_deg", 2),
    KeyField("aggregate", 2),
    KeyField("engine", 4, "ode"),  # ODE's keys are those of before engines
    KeyField("fitness", 5, None),  # None: the core's distance, as before
)
#: Fields of the classes that feed a key that are not in it, and why.
UNKEYED_FIELDS: dict[str, dict[str, str]] = {
    # a fitness is named with its parameters; a rate weighs one mutation among several
    "OperatorChoice": {"rate": "a mutation's weight among several, never a fitness's"},
}
#: The first store's key format: the physics fields of version 1 and the damage, for a
#: single trial at heading 0 of a physics whose later fields are all neutral (so an
#: experiment begun before fidelity levels resumes with its keys). It names neither the
#: engine nor the fitness, as it never did.
FIRST_KEY_FORMAT = 1
#: The key format since version 2: the fidelity's fields, each added later only where
#: it is not neutral.
KEY_FORMAT = 2


def in_key(key_field: KeyField, value: Any, key_format: int) -> bool:
    """Whether a key of ``key_format`` names the field when it holds ``value``."""
    return key_field.since <= key_format or value != key_field.neutral


# -- data written before a record was kept ----------------------------------------------


def fd_fh(extra: Mapping[str, Any], best: float, fh: float) -> float:
    """A generation's Fd/Fh (its best over the healthy reference fitness ``fh``), as its
    record keeps it; for a record written before it was kept, computed now."""
    value: float = extra.get("fd_fh", best / fh)
    return value


def learned_grammar_digest(record: Mapping[str, Any] | None, packaged_digest: str) -> str:
    """The digest of the grammar a learned table (grammar.json) was learned over: its
    ``grammar`` record's; a table written before it recorded its grammar was learned
    over the packaged one (``packaged_digest``)."""
    return str(record["sha256"]) if record else packaged_digest


# -- names that changed, their meaning kept ---------------------------------------------

#: Config keys spelt otherwise before (dotted, old -> new): a config that gives the old
#: spelling, of any version, means what the new one means (snakebot.config loads it so).
RENAMED_CONFIG_KEYS: dict[str, str] = {
    "adaptation.seed_champions": "adaptation.place_champions",
}

#: Names in what an experiment writes that were spelt otherwise before (store schema 3),
#: with their meaning unchanged: for each place, new name -> old name. What older code
#: wrote holds the old name, and readers take either (:func:`current_names`); the last
#: sections of docs/glossary.md list them.
STORED_NAMES: dict[str, dict[str, str]] = {
    # RunSpec.as_dict(): the arm, and how many champions generation 0 starts from
    "spec": {"arm": "grammar", "champions": "seeds"},
    # a generation's record: the usage counts (snakebot.grammar.cfg.usage)
    "extra": {"usage": "grammar"},
    # an adaptation's meta table: the sweep's copy of G*, the healthy champions
    "meta": {"gstar": "grammar", "healthy_champions": "healthy_seeds"},
    # manifest.json: each run's entropy and spawn key; an adaptation's G* file
    "manifest": {"random_streams": "seeds", "gstar": "grammar"},
    # summary.json of an evolve experiment: a run's entropy and spawn key (runs[i])
    "summary run": {"random_stream": "seed", "last_generation": "generations"},
    # summary.json of an adaptation: a damage level's last generation index (levels[i])
    "summary level": {"last_generation": "generations"},
    # summary.json of an adaptation: the arm of its statistics (levels[i].arms[A]) and of
    # a comparison beyond the paper (levels[i].extension[j])
    "summary arm": {"arm": "grammar"},
    # the tables of snakebot.results, the store's views and `snakegp export`
    "columns": {
        "arm": "grammar",
        "usage_choices": "grammar_choices",
        "usage_unseen_context": "grammar_unseen_context",
        "usage_zero_mass": "grammar_zero_mass",
        "usage_uniform": "grammar_uniform",
        "last_generation": "generations",
    },
}

#: Values in what an experiment writes that were spelt otherwise before (store schema
#: 4), with their meaning unchanged: for each field, new value -> old value.
STORED_VALUES: dict[str, dict[str, str]] = {
    # an individual's origin: a champion of the healthy experiment placed unchanged in
    # generation 0 (snakebot.evolution.loop)
    "origin": {"champion": "seed"},
}


def current_value(value: str, place: str) -> str:
    """``value`` of ``place`` (a key of :data:`STORED_VALUES`) under today's spelling."""
    for new, old in STORED_VALUES[place].items():
        if value == old:
            return new
    return value


def current_names(record: Mapping[str, Any], place: str) -> dict[str, Any]:
    """``record`` (one of ``place``'s: a key of :data:`STORED_NAMES`) with what it keeps
    under an older name moved to the current one, so that its readers need know only
    today's names; a record that has both keeps both as they are."""
    out = dict(record)
    for new, old in STORED_NAMES[place].items():
        if old in out and new not in out:
            out[new] = out.pop(old)
    return out
