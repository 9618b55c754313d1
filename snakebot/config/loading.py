"""Configs from and to YAML: :func:`from_mapping` checks every key and type once, at
the door (a ConfigError naming the key, ``physics.substeps``), :func:`load_config`
reads a file, merges overrides and validates; :func:`to_mapping` and
:func:`dump_yaml` write one back."""

from __future__ import annotations

import dataclasses
import os
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

import yaml

from snakebot.config.checks import number, show
from snakebot.config.operators import (
    FunctionBindings,
    OperatorChoice,
    read_function_bindings,
    read_operator,
)
from snakebot.config.overrides import merge
from snakebot.config.schema import ExperimentConfig
from snakebot.config.spellings import current_spellings
from snakebot.config.strict_yaml import load_yaml
from snakebot.config.versions import with_version_defaults
from snakebot.errors import ConfigError
from snakebot.migrations import UNVERSIONED_CONFIG

T = TypeVar("T")


def _convert(value: Any, annotation: Any, key: str) -> Any:
    """Check one YAML value against a field's annotation; ints are accepted as floats."""
    if annotation == FunctionBindings:
        return read_function_bindings(value, key)
    origin = get_origin(annotation)
    if origin in (typing.Union, types.UnionType) and OperatorChoice in get_args(annotation):
        several = any(get_origin(a) is tuple for a in get_args(annotation))
        return read_operator(value, key, several)
    if dataclasses.is_dataclass(annotation):
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{key}' must be a mapping, got {show(value)}")
        return from_mapping(annotation, value, prefix=f"{key}.")  # type: ignore[arg-type]
    if origin is Literal:
        choices = get_args(annotation)
        if value not in choices:
            raise ConfigError(
                f"config key '{key}' must be one of {list(choices)}, got {show(value)}"
            )
        return value
    if origin in (typing.Union, types.UnionType):
        options = get_args(annotation)
        if value is None and type(None) in options:
            return None
        inner = [o for o in options if o is not type(None)]
        return _convert(value, inner[0], key)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{key}' must be a list, got {show(value)}")
        (item_type, _ellipsis) = get_args(annotation)
        return tuple(_convert(v, item_type, f"{key}[{i}]") for i, v in enumerate(value))
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}' must be true or false, got {show(value)}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}' must be an integer, got {show(value)}")
        return value
    if annotation is float:
        return number(value, key)
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}' must be a string, got {show(value)}")
        return value
    raise TypeError(f"unsupported annotation {annotation!r} for {key}")  # a bug, not user error


def from_mapping(cls: type[T], data: Mapping[str, Any], prefix: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, rejecting unknown keys and wrong types."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown config key '{prefix}{unknown[0]}' (known keys: {', '.join(fields)})"
        )
    values = {name: _convert(value, hints[name], f"{prefix}{name}") for name, value in data.items()}
    return cls(**values)


def to_mapping(config: Any) -> dict[str, Any]:
    """The plain-data form of a config (what is written as YAML)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name == "grammar_functions":
            out[f.name] = {
                symbol: v.as_data() if isinstance(v, OperatorChoice) else v for symbol, v in value
            }
        elif isinstance(value, OperatorChoice):
            out[f.name] = value.as_data()
        elif dataclasses.is_dataclass(value):
            out[f.name] = to_mapping(value)
        elif isinstance(value, tuple):
            out[f.name] = [v.as_data(True) if isinstance(v, OperatorChoice) else v for v in value]
        else:
            out[f.name] = value
    return out


#: The config keys that name a file: relative to the config file that gives them.
PATH_KEYS = ("grammar_file",)


def resolve_paths(data: Mapping[str, Any], base: str | Path) -> dict[str, Any]:
    """``data`` (a config file's mapping) with its relative file names made relative to
    ``base``, the directory of that file, and absolute (an absolute name stays)."""
    out = dict(data)
    for key in PATH_KEYS:
        value = out.get(key)
        if isinstance(value, str) and value and not Path(value).is_absolute():
            out[key] = os.path.abspath(Path(base) / value)
    return out


def load_config_file(path: str | Path) -> dict[str, Any]:
    """A config file's mapping, its file names relative to it (:func:`resolve_paths`)
    and its keys under their current spellings
    (:func:`~snakebot.config.spellings.current_spellings`: merged with another
    mapping, an old spelling would sit beside the new one)."""
    return current_spellings(resolve_paths(load_yaml(path), Path(path).parent))


def load_config(
    cls: type[T], path: str | Path | None, overrides: Mapping[str, Any] | None = None
) -> T:
    """Load, merge CLI overrides into, and validate a config of type ``cls``."""
    data = load_config_file(path) if path is not None else {}
    # Names given on the command line are relative to the working directory: made
    # absolute, a config written elsewhere (reproduce's OUT/config.yaml) still finds them.
    data = resolve_paths(merge(data, overrides or {}), Path.cwd())
    if cls is ExperimentConfig:
        data = with_version_defaults(current_spellings(data))
    config = from_mapping(cls, data)
    config.validate()  # type: ignore[attr-defined]
    return config


def load_experiment_config(path: str | Path) -> ExperimentConfig:
    """An experiment directory's own config.yaml: one without ``config_version`` was
    written before versions existed (version 1), whatever today's defaults are."""
    data = load_config_file(path)
    data.setdefault("config_version", UNVERSIONED_CONFIG)
    return load_config(ExperimentConfig, None, data)


def dump_yaml(config: Any) -> str:
    """A config as YAML, its keys in field order (what config.yaml holds)."""
    return yaml.safe_dump(to_mapping(config), sort_keys=False)
