"""Typed, validated experiment configs, loaded from and written to YAML.

A config is a tree of frozen dataclasses. :func:`from_mapping` checks every key
and type once, at the door, and raises :class:`~snakebot.errors.ConfigError`
naming the offending key (``physics.substeps``); after that the code trusts it.

The modules, by job (every name is re-exported here):

- :mod:`~snakebot.config.schema`: the dataclasses, each field's range beside it;
- :mod:`~snakebot.config.operators`: operator names and their parameters;
- :mod:`~snakebot.config.loading`: from and to YAML, :func:`load_config`;
- :mod:`~snakebot.config.strict_yaml`: the strict YAML reader;
- :mod:`~snakebot.config.overrides`: ``--set`` and the options' overrides, :func:`merge`;
- :mod:`~snakebot.config.versions`: what an older ``config_version`` means;
- :mod:`~snakebot.config.spellings`: keys spelt otherwise before, still read;
- :mod:`~snakebot.config.checks`: one-line errors and declared :class:`Limits`.
"""

from snakebot.config.checks import Limits, check_limits, field_limits, limited
from snakebot.config.loading import (
    PATH_KEYS,
    dump_yaml,
    from_mapping,
    load_config,
    load_config_file,
    load_experiment_config,
    resolve_paths,
    to_mapping,
)
from snakebot.config.operators import (
    BUILT_IN_OPERATORS,
    RESERVED_SYMBOLS,
    FunctionBindings,
    Mutations,
    Operator,
    OperatorChoice,
    check_function_bindings,
    check_operator,
    choice_parts,
    is_qualified_name,
    operator_choices,
    operator_name,
)
from snakebot.config.overrides import merge, parse_setting, settings, with_settings
from snakebot.config.schema import (
    ARMS,
    CHAOS_STEP_DEG,
    MAX_GENERATIONS,
    MAX_POPULATION,
    MAX_RUN_NUMBER,
    MAX_RUNS,
    MAX_TREE_DEPTH,
    AdaptationConfig,
    Arm,
    EvolutionConfig,
    ExperimentConfig,
    FidelityConfig,
    PhysicsConfig,
    TreeLimits,
)
from snakebot.config.spellings import current_spelling, current_spellings, old_spellings
from snakebot.config.strict_yaml import MAX_CONFIG_BYTES, MAX_DIGITS, load_yaml
from snakebot.config.versions import LEGACY_VALUES, with_version_defaults

__all__ = [
    "ARMS",
    "BUILT_IN_OPERATORS",
    "CHAOS_STEP_DEG",
    "LEGACY_VALUES",
    "MAX_CONFIG_BYTES",
    "MAX_DIGITS",
    "MAX_GENERATIONS",
    "MAX_POPULATION",
    "MAX_RUNS",
    "MAX_RUN_NUMBER",
    "MAX_TREE_DEPTH",
    "PATH_KEYS",
    "RESERVED_SYMBOLS",
    "AdaptationConfig",
    "Arm",
    "EvolutionConfig",
    "ExperimentConfig",
    "FidelityConfig",
    "FunctionBindings",
    "Limits",
    "Mutations",
    "Operator",
    "OperatorChoice",
    "PhysicsConfig",
    "TreeLimits",
    "check_function_bindings",
    "check_limits",
    "check_operator",
    "choice_parts",
    "current_spelling",
    "current_spellings",
    "dump_yaml",
    "field_limits",
    "from_mapping",
    "is_qualified_name",
    "limited",
    "load_config",
    "load_config_file",
    "load_experiment_config",
    "load_yaml",
    "merge",
    "old_spellings",
    "operator_choices",
    "operator_name",
    "parse_setting",
    "resolve_paths",
    "settings",
    "to_mapping",
    "with_settings",
    "with_version_defaults",
]
