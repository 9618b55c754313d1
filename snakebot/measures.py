"""What a trial's fitness is: the paper's distance, or a function of the trial's measures.

``evolution.fitness`` names it: ``distance`` (the default: 100 x the displacement of the
centre of mass over two body lengths, computed by the core, so its fitnesses are those
of before bit for bit), a built-in function of the measures (``velocity_along``) or a
researcher's own ``package.module:function``, each with parameters if given
(``{name: velocity_along, params: {heading_deg: 90}}``).

A fitness function takes one trial's :class:`Measures` and returns a finite number;
it is applied to every valid trial where trials are measured
(:func:`snakebot.fidelity.measure`), before the trials of a fidelity are aggregated,
so screens, confirmations, racing and the reference all see the same fitness. An
invalid trial keeps fitness 0. A researcher's function is judged as operators are
(:mod:`snakebot.code`): imported only by the commands that measure, its signature and
parameters checked, every result checked.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from snakebot.code import CheckedOperator, check_params, check_signature, import_operator
from snakebot.config import Operator, OperatorChoice, PhysicsConfig, operator_choices
from snakebot.errors import ConfigError, OperatorError
from snakebot.physics import TrialResult


@dataclass(frozen=True)
class Measures:
    """One trial's outcome, as a fitness function sees it. ``dx`` and ``dy`` are the
    displacement of the centre of mass in the frame the body starts in (x along the
    axis it starts on: the trial's heading turned back)."""

    dx: float  # m
    dy: float  # m
    displacement_m: float
    direction_deg: float  # against the mean body axis, 0 (axial) .. 90 (lateral)
    duration_s: float  # control_steps x control_dt
    body_length_m: float


def measures_of(result: TrialResult, physics: PhysicsConfig) -> Measures:
    """The measures of ``result``, a trial of ``physics`` (its heading turned back)."""
    dx, dy = result.dx, result.dy
    if physics.initial_heading:  # at heading 0 the numbers stay exactly the core's
        c, s = math.cos(physics.initial_heading), math.sin(physics.initial_heading)
        dx, dy = c * result.dx + s * result.dy, -s * result.dx + c * result.dy
    return Measures(
        dx,
        dy,
        result.displacement_m,
        result.direction_deg,
        physics.control_steps * physics.control_dt,
        physics.body_length,
    )


def velocity_along(measures: Measures, /, heading_deg: float = 0.0) -> float:
    """The mean velocity (m/s) of the centre of mass along ``heading_deg``, degrees
    counter-clockwise from the axis the body starts on (0: along it, 90: sideways):
    negative when it goes the other way."""
    theta = math.radians(heading_deg)
    along = measures.dx * math.cos(theta) + measures.dy * math.sin(theta)
    return along / measures.duration_s


#: The built-in fitnesses (``distance``: the core's own, no function);
#: :data:`~snakebot.config.BUILT_IN_OPERATORS` names the same.
BUILT_IN_FITNESS: dict[str, Callable[..., float] | None] = {
    "distance": None,
    "velocity_along": velocity_along,
}
#: A fitness function's positional argument.
ARGUMENTS = ("measures",)
DEFAULT = "distance"


def fitness_choice(value: Operator, key: str = "evolution.fitness") -> OperatorChoice | None:
    """The fitness ``evolution.fitness`` names, or None for the default (distance)."""
    ((_key, choice),) = operator_choices(value, key)
    if choice.name == DEFAULT and not choice.params:
        return None
    return choice


@functools.lru_cache(maxsize=16)
def fitness_function(
    choice: OperatorChoice, key: str = "evolution.fitness"
) -> Callable[[Measures], float]:
    """The function ``choice`` names, with its parameters, checked (imported once per
    process: a worker resolves it too); a one-line ConfigError naming ``key``."""
    if choice.name in BUILT_IN_FITNESS:
        built_in = BUILT_IN_FITNESS[choice.name]
        if built_in is None:
            raise ConfigError(f"config key '{key}.params': {choice.name} takes no parameters")
        check_params(inspect.signature(built_in), choice.name, key, ARGUMENTS, choice.kwargs)
        label = f"{key} ({choice.name})"
        return CheckedOperator("fitness", built_in, label, check_fitness, choice.kwargs)
    found = import_operator(choice.name, key)
    check_signature("fitness", found, choice.name, key, ARGUMENTS, choice.kwargs)
    return CheckedOperator("fitness", found, f"{key} ({choice.name})", check_fitness, choice.kwargs)


def load_fitness(value: Operator, key: str = "evolution.fitness") -> None:
    """Check the fitness ``value`` names, at the door (importing a researcher's own)."""
    choice = fitness_choice(value, key)
    if choice is not None:
        fitness_function(choice, key)


def check_fitness(result: Any, args: Sequence[Any], label: str) -> float:
    """A finite number (args: the measures)."""
    if isinstance(result, bool) or not isinstance(result, numbers.Real):
        raise OperatorError(f"{label} returned a {type(result).__name__}, not a number")
    value = float(result)
    if not math.isfinite(value):
        raise OperatorError(f"{label} returned {value}, not a finite number")
    return value


def rescored(
    trials: Sequence[TrialResult], physics: PhysicsConfig, choice: OperatorChoice
) -> list[TrialResult]:
    """``trials`` of ``physics`` with the fitness ``choice`` names (invalid ones keep 0)."""
    score = fitness_function(choice)
    return [
        dataclasses.replace(r, fitness=score(measures_of(r, physics))) if r.valid else r
        for r in trials
    ]
