"""What a config of an older ``config_version`` means by the keys it omits (the
versions' data: :data:`snakebot.migrations.CONFIG_VERSIONS`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from snakebot.config.overrides import merge
from snakebot.migrations import CONFIG_VERSION, CONFIG_VERSIONS


def _legacy_values() -> dict[int, dict[str, Any]]:
    """For each older config version, the values of its time for the keys every later
    version changed or added (snakebot.migrations.CONFIG_VERSIONS)."""
    out: dict[int, dict[str, Any]] = {}
    values: dict[str, Any] = {}
    for version in reversed(CONFIG_VERSIONS[1:]):
        values = merge(values, version.before)
        out[version.number - 1] = values
    return out


#: What a config of each older version means by the keys it omits.
LEGACY_VALUES = _legacy_values()


def with_version_defaults(data: Mapping[str, Any]) -> dict[str, Any]:
    """An experiment config of an older ``config_version`` with the values of its
    time for the keys it does not give (so it means what it meant then)."""
    version = data.get("config_version", CONFIG_VERSION)
    if version == CONFIG_VERSION or version not in LEGACY_VALUES:
        return dict(data)  # a version from the future is refused by validate()
    return merge(LEGACY_VALUES[version], data)
