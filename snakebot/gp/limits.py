"""Size and depth limits of each expression tree."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from snakebot.errors import ConfigError
from snakebot.gp.tree import Node


@dataclass(frozen=True)
class TreeLimits:
    """Limits that hold for every expression tree after every operator.

    ``size`` is the number of symbols of the prefix S-expression (functions,
    variables and constants); ``depth`` is the depth of that expression tree, a
    lone terminal having depth 1. Initial trees have depths in
    ``init_min_depth..init_max_depth`` (ramped half-and-half). The defaults leave
    room for the reference gait (horizontal: size 16, depth 8).
    """

    max_depth: int = 8
    max_size: int = 60
    init_min_depth: int = 2
    init_max_depth: int = 6

    def __post_init__(self) -> None:
        for name in ("max_depth", "max_size", "init_min_depth", "init_max_depth"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"tree limit {name} must be an integer >= 1, got {value!r}")
        if self.init_min_depth > self.init_max_depth:
            raise ConfigError(
                f"tree limit init_min_depth ({self.init_min_depth}) must be <= "
                f"init_max_depth ({self.init_max_depth})"
            )
        if self.init_max_depth > self.max_depth:
            raise ConfigError(
                f"tree limit init_max_depth ({self.init_max_depth}) must be <= "
                f"max_depth ({self.max_depth})"
            )

    @classmethod
    def from_config(cls, config: Any) -> TreeLimits:
        """From any object with the four fields (e.g. a parsed config section)."""
        return cls(
            max_depth=config.max_depth,
            max_size=config.max_size,
            init_min_depth=config.init_min_depth,
            init_max_depth=config.init_max_depth,
        )

    def fits(self, tree: Node) -> bool:
        """Whether ``tree`` is within ``max_size`` and ``max_depth``."""
        return tree.size <= self.max_size and tree.depth <= self.max_depth
