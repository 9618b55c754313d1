"""Overrides of a config: ``--set SECTION.KEY=VALUE`` items, the options' overrides,
and the deep merge that puts them on top of a file's keys."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from snakebot.config.checks import show
from snakebot.config.spellings import current_spellings
from snakebot.config.strict_yaml import StrictLoader
from snakebot.errors import ConfigError


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Deep-merge ``overrides`` (e.g. CLI options) into ``base``."""
    out = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def parse_setting(item: str) -> tuple[list[str], Any]:
    """``section.key=value`` (``--set``) as its key path and value; the value is read as
    YAML (``50``, ``true``, ``[1, 2]``, ``step``), so it is checked exactly like the same
    value in a file (:func:`from_mapping`)."""
    key, eq, text = item.partition("=")
    names = [n.strip() for n in key.split(".")]
    if not eq or not all(names):
        raise ConfigError(
            f"--set {show(item)}: expected SECTION.KEY=VALUE, e.g. evolution.population=50"
        )
    key = ".".join(names)
    if not text.strip():
        raise ConfigError(f"--set {key}: no value after '='")
    try:
        value = yaml.load(text, Loader=StrictLoader)  # noqa: S506
    except ConfigError as exc:  # e.g. an integer of 5000 digits
        raise ConfigError(f"--set {key}: the value {exc}") from None
    except (yaml.YAMLError, RecursionError):
        raise ConfigError(f"--set {key}: {show(text)} is not a YAML value") from None
    if value is None:
        raise ConfigError(
            f"--set {key}: {text.strip()[:20]} is no value; give one (or leave --set {key} "
            "out for the config's own)"
        )
    return names, value


def settings(items: Sequence[str]) -> dict[str, Any]:
    """The nested mapping of ``--set`` items (what a YAML file with those keys gives,
    an old spelling of a key under its current one); a key given twice, or as a
    section and a value, is an error."""
    out: dict[str, Any] = {}
    for item in items:
        names, value = parse_setting(item)
        node = out
        for i, name in enumerate(names[:-1]):
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                raise ConfigError(
                    f"--set {'.'.join(names)}: {'.'.join(names[: i + 1])} is set to a value too"
                )
        if names[-1] in node:
            raise ConfigError(f"--set {'.'.join(names)} is given twice")
        node[names[-1]] = value
    return current_spellings(out)


def with_settings(extra: Mapping[str, Any], sets: Sequence[str]) -> dict[str, Any]:
    """The overrides of a command's options, ``extra``, plus those of its ``--set``
    items; a key that both give is an error (which one would win is not obvious)."""
    given = settings(sets)
    if (both := _common_key(extra, given, "")) is not None:
        raise ConfigError(f"--set {both} repeats an option that sets {both}: give one of them")
    return merge(extra, given)


def _common_key(a: Mapping[str, Any], b: Mapping[str, Any], prefix: str) -> str | None:
    for key in a.keys() & b.keys():
        if isinstance(a[key], Mapping) and isinstance(b[key], Mapping):
            if (inner := _common_key(a[key], b[key], f"{prefix}{key}.")) is not None:
                return inner
        else:
            return f"{prefix}{key}"
    return None
