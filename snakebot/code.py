"""Code a config names as ``package.module:function``: found and digested without
running it, imported once a command needs it, its signature checked, and checked
at every call.

The one place that judges a researcher's function, whatever its kind: the
operators (:mod:`snakebot.evolution.operators`, which says what each kind takes and
returns) and the fitness (:mod:`snakebot.measures`). It lives low, below the
physics' users, so that a fitness of one's own can be applied where every trial
is measured (:func:`snakebot.fidelity.measure`).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.machinery
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from snakebot.errors import ConfigError, OperatorError, SnakegpError
from snakebot.reading import read_bytes

#: What checks one call's result: (result, the call's arguments, label) -> the result.
Check = Callable[[Any, Sequence[Any], str], Any]


def import_operator(value: str, key: str) -> Callable[..., Any]:
    """The object ``package.module:function`` names (importing its module: this runs
    the module's code); a one-line ConfigError naming ``key`` if it is malformed,
    cannot be imported or is missing."""
    module_name, attribute = parts(value, key)
    try:
        found: Any = importlib.import_module(module_name)
    except BaseException as exc:  # noqa: B036 - whatever its code raises, SystemExit too
        # A KeyboardInterrupt raised by the module itself (or Ctrl-C while it runs) is
        # the import's failure, not an interrupted run: nothing was begun yet.
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        if not isinstance(exc, ImportError):
            reason = f"{type(exc).__name__}{': ' + reason if reason else ''} raised by its code"
        reason = reason or type(exc).__name__
        raise ConfigError(
            f"config key '{key}': cannot import module '{module_name}' ({reason})"
        ) from None
    for name in attribute.split("."):
        if not hasattr(found, name):
            raise ConfigError(f"config key '{key}': {module_name} has no attribute '{attribute}'")
        found = getattr(found, name)
    return found  # type: ignore[no-any-return]


def check_signature(
    kind: str,
    found: Any,
    value: str,
    key: str,
    arguments: Sequence[str],
    params: Mapping[str, Any] | None = None,
) -> None:
    """Refuse anything but a Python function (``def``) that takes the positional
    ``arguments`` of ``kind`` and the keyword ``params`` the config gives: a builtin
    such as ``len`` or ``os.system``, a class, a generator function, one of another
    arity or without such a keyword is a ConfigError naming ``key``."""
    if not inspect.isfunction(found):
        raise ConfigError(
            f"config key '{key}': {value} is a {type(found).__name__}, not a Python function "
            f"(def NAME({', '.join(arguments)}))"
        )
    if inspect.isgeneratorfunction(found) or inspect.iscoroutinefunction(found):
        raise ConfigError(
            f"config key '{key}': {value} is a generator or coroutine function; a {kind} "
            "returns its result"
        )
    signature = inspect.signature(found)
    try:
        signature.bind(*arguments)
    except TypeError:
        raise ConfigError(
            f"config key '{key}': {value}{signature} cannot take the "
            f"{len(arguments)} arguments of a {kind} ({', '.join(arguments)})"
        ) from None
    check_params(signature, value, key, arguments, params or {})


def check_params(
    signature: inspect.Signature,
    value: str,
    key: str,
    arguments: Sequence[str],
    params: Mapping[str, Any],
) -> None:
    """Refuse ``params`` that ``signature`` cannot take as keywords after its kind's
    ``arguments``: an unknown one (naming those it has), or one that is positional."""
    taken = list(signature.parameters.values())[len(arguments) :]
    keywords = [p.name for p in taken if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    extra = any(p.kind == p.VAR_KEYWORD for p in signature.parameters.values())
    for name in params:
        if name not in keywords and not extra:
            has = ", ".join(keywords) or "none"
            raise ConfigError(
                f"config key '{key}.params': {value} has no parameter '{name}' (its "
                f"keywords: {has})"
            )
    try:
        signature.bind(*arguments, **params)
    except TypeError as exc:
        raise ConfigError(f"config key '{key}.params': {value} {exc}") from None


def parts(value: str, key: str) -> tuple[str, str]:
    """``package.module`` and ``function`` of ``package.module:function``."""
    module_name, _, attribute = value.partition(":")
    names = [*module_name.split("."), *attribute.split(".")]
    if not attribute or not all(n.isidentifier() for n in names):
        raise ConfigError(f"config key '{key}' must be package.module:function, got {value!r}")
    return module_name, attribute


@dataclass(frozen=True)
class OperatorSource:
    """Where a named operator's module is and what it says, found without running it:
    what an experiment records, and what a resume compares."""

    key: str  # the config key (evolution.mutation)
    name: str  # package.module:function
    file: str  # the module's file
    sha256: str  # of the file's bytes
    text: str | None = field(default=None, compare=False)  # its source, if UTF-8 text
    params: tuple[tuple[str, Any], ...] = ()  # the keywords the config gives it

    def record(self) -> dict[str, Any]:
        """The name, file, hash and parameters, as the manifest keeps them (not the text)."""
        out: dict[str, Any] = {"name": self.name, "file": self.file, "sha256": self.sha256}
        if self.params:
            out["params"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.params}
        return out


def operator_source(value: str, key: str) -> OperatorSource:
    """The file of the module ``package.module:function`` names and its digest, found as
    the import system would find it but without executing anything (no package's
    ``__init__`` runs); a ConfigError naming ``key`` if it is not there."""
    module_name, _attribute = parts(value, key)
    loaded = sys.modules.get(module_name)  # imported already (os.path): its file, no code run
    known = getattr(loaded, "__file__", None)
    if isinstance(known, str):
        return _source_of(known, value, key)
    names = module_name.split(".")
    search: list[str] | None = None
    spec = None
    for i in range(len(names)):
        name = ".".join(names[: i + 1])
        spec = importlib.machinery.PathFinder.find_spec(name, search)
        if spec is None and i == 0:  # a built-in or frozen module (no file of its own)
            spec = importlib.util.find_spec(name) if name in _STANDARD else None
        if spec is None:
            raise ConfigError(
                f"config key '{key}': cannot import module '{module_name}' (no module named "
                f"'{name}')"
            )
        search = list(spec.submodule_search_locations or [])
    assert spec is not None
    origin = spec.origin if spec.has_location else None
    if not origin:
        raise ConfigError(
            f"config key '{key}': module '{module_name}' has no source file (built into "
            "Python): an operator is a Python function in a module of your own"
        )
    return _source_of(origin, value, key)


def _source_of(origin: str, value: str, key: str) -> OperatorSource:
    raw = read_bytes(origin, "operator module", ConfigError, kind="operator")
    try:
        text: str | None = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    return OperatorSource(key, value, origin, hashlib.sha256(raw).hexdigest(), text)


#: Modules without a file of their own that find_spec may look up (it imports nothing).
_STANDARD = frozenset({"builtins", "sys", "_io", "marshal", "posix", "time", "itertools"})


def call_checked(function: Callable[..., Any], label: str, *args: Any, **kwargs: Any) -> Any:
    """``function(*args, **kwargs)``, a researcher's code: what it raises (but snakegp's
    own errors) becomes one line naming it (``label``), an :class:`OperatorError`, not a
    traceback."""
    try:
        return function(*args, **kwargs)
    except SnakegpError:
        raise
    except Exception as exc:  # a researcher's bug: one line naming the code
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        raise OperatorError(
            f"{label} raised {type(exc).__name__}{': ' + reason if reason else ''}"
        ) from None


class CheckedOperator:
    """A researcher's function, called with its config's keyword ``params`` and checked
    at every call: what it raises and what ``check`` refuses of its result is an
    :class:`OperatorError` naming it (``label``: its config key and name), not a
    traceback or a silently wrong population. Picklable (its function by reference),
    so a worker process can call it."""

    def __init__(
        self,
        kind: str,
        function: Callable[..., Any],
        label: str,
        check: Check,
        params: Mapping[str, Any] | None = None,
    ) -> None:
        self.kind, self.function, self.label = kind, function, label
        self._check = check
        self.params = dict(params or {})

    def __call__(self, *args: Any) -> Any:
        result = call_checked(self.function, self.label, *args, **self.params)
        return self._check(result, args, self.label)

    def __repr__(self) -> str:
        return f"CheckedOperator({self.kind}, {self.label})"
