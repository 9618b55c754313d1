"""What every part of the config checks with: one-line errors naming the key, bounded
values in them, and the range of a number declared beside its field (:func:`limited`)."""

from __future__ import annotations

import dataclasses
import math
import reprlib
from dataclasses import dataclass
from typing import Any

from snakebot.errors import ConfigError


def require(ok: bool, key: str, message: str) -> None:
    """A ConfigError ``config key 'KEY' MESSAGE`` unless ``ok``."""
    if not ok:
        raise ConfigError(f"config key '{key}' {message}")


def show(value: Any) -> str:
    """A value for an error message, bounded (a YAML alias flood must not be expanded)."""
    return _SHORT.repr(value)


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxstring = 2, 4, 4, 60


def number(value: Any, key: str) -> float:
    """A YAML value of a float key: a finite number (an int is accepted)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"config key '{key}' must be a number, got {show(value)}")
    if not math.isfinite(value):
        raise ConfigError(f"config key '{key}' must be finite, got {show(value)}")
    return float(value)


@dataclass(frozen=True)
class Limits:
    """The range of a number key: above ``low`` (or from it, ``low_open`` False) and up
    to ``high`` (or below it), either end absent; ``text`` is how errors and docs say it
    (e.g. ``in 2..200``)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    text: str = ""

    def holds(self, value: float) -> bool:
        """Whether ``value`` is in the range."""
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return self.high is None or (value < self.high if self.high_open else value <= self.high)


def limited(default: Any, limits: Limits) -> Any:
    """A dataclass field with ``default`` and its :class:`Limits` beside it (checked by
    :func:`check_limits`)."""
    return dataclasses.field(default=default, metadata={"limits": limits})


def field_limits(cls: Any) -> dict[str, Limits]:
    """Each field of the dataclass ``cls`` declared with :func:`limited`: its limits."""
    return {f.name: f.metadata["limits"] for f in dataclasses.fields(cls) if "limits" in f.metadata}


def check_limits(config: Any, where: str) -> None:
    """Refuse a field of ``config`` outside its declared limits, in field order (the key
    named ``where.name``; no prefix when ``where`` is empty)."""
    for name, limits in field_limits(type(config)).items():
        key = f"{where}.{name}" if where else name
        require(limits.holds(getattr(config, name)), key, f"must be {limits.text}")
