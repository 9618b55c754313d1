"""snakebot: strongly typed GP and a learning grammar for a simulated snake robot.

The compiled core ``snakebot._core`` (C++ on ODE) is re-exported here; the
rest of the library lives in submodules: ``config``, ``physics``, ``grammar``,
``gp``, ``evolution``, ``execution``, ``store``, ``analysis``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from snakebot._core import (
    SimParams,
    Solver,
    TrialResult,
    ode_double_precision,
    ode_version,
    simulate,
    simulate_batch,
)

try:
    __version__ = version("snakegp")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

if not ode_double_precision():  # pragma: no cover - depends on the system library
    raise ImportError(
        "the linked ODE library is not double precision; snakegp needs Debian's libode-dev "
        "(dCheckConfiguration('ODE_double_precision') returned 0)"
    )

__all__ = [
    "SimParams",
    "Solver",
    "TrialResult",
    "__version__",
    "ode_double_precision",
    "ode_version",
    "simulate",
    "simulate_batch",
]
