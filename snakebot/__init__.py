"""snakebot: strongly typed GP and a learning grammar for a simulated snake robot.

The front doors are :func:`measure` (``snakebot.measure(program, config, damaged=())``):
the fitness an experiment with that config records for a program, and :func:`evolve`
(``snakebot.evolve(config)``): the runs of its evolve experiment, in memory. The compiled
core ``snakebot._core`` (C++ on ODE) is re-exported here, its one raw trial as
:func:`simulate_trial` (``simulate``, its old name, still works); the rest of the
library lives in submodules: ``config``, ``physics``, ``grammar``, ``gp``,
``evolution``, ``execution``, ``store``, ``analysis``, ``results``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from snakebot._core import (
    SimParams,
    Solver,
    TrialResult,
    ode_double_precision,
    ode_version,
    simulate,
    simulate_batch,
)

#: One raw trial of the core: one heading of one physics, no fidelity aggregate.
simulate_trial = simulate


def __getattr__(name: str) -> Any:
    # measure lives above the core (gp); imported on first use, so that importing
    # any snakebot module does not import the GP layer
    if name == "measure":
        from snakebot.gp.measuring import measure

        return measure
    if name == "evolve":  # the evolve experiment in memory (snakebot.experiments.memory)
        from snakebot.experiments.memory import evolve

        return evolve
    raise AttributeError(f"module 'snakebot' has no attribute {name!r}")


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
    "evolve",
    "measure",
    "ode_double_precision",
    "ode_version",
    "simulate",
    "simulate_batch",
    "simulate_trial",
]
