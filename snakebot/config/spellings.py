"""Config keys spelt otherwise before (:data:`snakebot.migrations.RENAMED_CONFIG_KEYS`):
a config that gives an old spelling, of any ``config_version``, means what the new
one means, so an experiment that started with it still loads and resumes."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from snakebot.errors import ConfigError
from snakebot.migrations import RENAMED_CONFIG_KEYS


def _section(data: Mapping[str, Any], path: list[str]) -> Mapping[str, Any] | None:
    """The mapping at ``path`` (section names) in ``data``, None where there is none."""
    node: Any = data
    for name in path:
        node = node.get(name) if isinstance(node, Mapping) else None
    return node if isinstance(node, Mapping) else None


def current_spelling(key: str) -> str | None:
    """The current spelling of the dotted config key ``key`` if it is an old one (None:
    it is no old spelling)."""
    return RENAMED_CONFIG_KEYS.get(key)


def old_spellings(data: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The (old, new) dotted keys of every old spelling a config's mapping gives."""
    found = []
    for old, new in RENAMED_CONFIG_KEYS.items():
        *path, name = old.split(".")
        section = _section(data, path)
        if section is not None and name in section:
            found.append((old, new))
    return found


def current_spellings(data: Mapping[str, Any]) -> dict[str, Any]:
    """A config's mapping with every key it gives in an old spelling under the new one
    (in the old one's place, so a config written back keeps its order); both spellings
    of one key is a ConfigError (which would win is not obvious)."""
    out = dict(data)
    for old, new in old_spellings(data):
        *path, old_name = old.split(".")
        new_name = new.split(".")[-1]
        sections = [out]
        for name in path:  # copy the sections on the way, so ``data`` is left as it was
            sections.append(dict(sections[-1][name]))
        section = sections[-1]
        if new_name in section:
            raise ConfigError(
                f"config key '{old}' is the old spelling of '{new}': give one of them"
            )
        renamed = {(new_name if k == old_name else k): v for k, v in section.items()}
        for name, parent in zip(reversed(path), reversed(sections[:-1]), strict=True):
            parent[name] = renamed
            renamed = parent
    return out
