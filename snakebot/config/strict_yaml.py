"""The strict YAML reader of config files and ``--set`` values: PyYAML's safe loader
without duplicate keys or alias floods, bounded integers, ``1e9`` a number."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from snakebot.config.checks import show
from snakebot.errors import ConfigError
from snakebot.reading import LIMITS, read_text

#: The largest config file read (snakebot.reading's bound for configs).
MAX_CONFIG_BYTES = LIMITS["config"]


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter: duplicate keys and alias floods are errors, and
    ``1e9`` is a number (YAML 1.1 wants ``1.0e9``)."""

    MAX_ALIASES = 100

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        """PyYAML's, counting aliases: more than MAX_ALIASES is an error (alias floods)."""
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > self.MAX_ALIASES:
                raise ConfigError(f"uses more than {self.MAX_ALIASES} YAML aliases (*name)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        """PyYAML's, refusing a key given twice (PyYAML keeps the last silently)."""
        seen: set[Any] = set()
        for key_node, _value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool | None):  # `? [a, b]: ...`
                raise ConfigError(
                    f"has a key that is a {type(key).__name__}, not a name "
                    f"(line {key_node.start_mark.line + 1})"
                )
            if key in seen:
                raise ConfigError(
                    f"has the key {show(key)} twice (line {key_node.start_mark.line + 1})"
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


#: The most digits of an integer a config may hold (2^128 has 39): Python refuses to
#: convert more than 4300, and a number that long is a mistake anyway.
MAX_DIGITS = 100


def _construct_int(loader: StrictLoader, node: Any) -> int:
    digits = sum(c.isdigit() for c in str(node.value))
    if digits > MAX_DIGITS:  # counted before int() is asked to convert it
        raise ConfigError(
            f"has an integer of {digits} digits (line {node.start_mark.line + 1}); at most "
            f"{MAX_DIGITS}"
        )
    return loader.construct_yaml_int(node)  # type: ignore[no-any-return]


StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)  # type: ignore[arg-type]
StrictLoader.add_constructor(
    "tag:yaml.org,2002:map",
    lambda loader, node: loader.construct_mapping(node, deep=True),  # type: ignore[arg-type]
)
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, turning every failure into a ConfigError naming the file."""
    path = Path(path)
    text = read_text(path, "config", ConfigError)  # a regular file, at most 1 MiB
    try:
        data = yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a safe loader
    except ConfigError as exc:
        raise ConfigError(f"config file {path} {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"config file {path} is not valid YAML{where}") from None
    except RecursionError:
        raise ConfigError(f"config file {path} is nested too deeply") from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"config file {path} must hold a mapping of keys, not {type(data).__name__}"
        )
    return dict(data)
