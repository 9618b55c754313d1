"""The phenotype: a genotype's angle tables on the (control step x joint) grid.

:func:`angle_tables` is what every trial runs: the (pitch, yaw) tables of a
genotype for a physics (its control steps, joints and joint limit).
:func:`measure_genotype` is a genotype's fitness at a fidelity, and
:func:`recorded_trial` the one way to a program's recorded trial and gait class
(what ``snakegp simulate``, ``replay`` and ``analyze`` show of a program).

``time`` is the control step index 0..steps-1 along axis 0 (times ``time_step``:
the control step in seconds under ``physics.time_unit: second``), ``segment_id`` the
joint index 0..joints-1 along axis 1. Values are numpy arrays that broadcast
(``time`` is (steps, 1), ``segment_id`` (1, joints)); constant subtrees are
computed once as Python floats; the final tables have the full shape.

Protected operators (docs/gp.md): ``x / y`` is 1 where |y| < 1e-6; ``sqrt x`` is
sqrt(|x|); the result of every ``+ - * / sqr`` is clipped to [-1e6, 1e6], so
every intermediate value is finite (no inf, no NaN can arise). ``ADF`` in the
vertical expression is the horizontal expression's protected, unclamped value
at the same (time, segment_id). A function of one's own (a grammar symbol bound by
:mod:`snakebot.gp.functions`) is called on the operands' arrays, its result kept
finite and within the bound. The tables are finally brought within
[-limit, limit]: clamped, or by limit x tanh(x / limit) (``physics.angle_saturation``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from snakebot.analysis.gait_class import trial_gait
from snakebot.config import PhysicsConfig
from snakebot.errors import ConfigError, GenotypeError
from snakebot.fidelity import Fidelity, measure, record_trial
from snakebot.gp.formats import codec, decimal_of
from snakebot.gp.genotype import Genotype
from snakebot.gp.tree import INT_SCALE, Node
from snakebot.grammar.cfg import HORIZONTAL, RuleSet
from snakebot.physics import Recording, TrialResult

#: Bound of every intermediate value.
BOUND = 1e6
#: Divisors smaller than this in magnitude make a division return 1.
DIVISION_EPS = 1e-6

Array = np.ndarray


# Every operator returns (value, bound) where bound >= max |value| is known from
# the tree alone; the clip to [-BOUND, BOUND] is skipped when the bound shows it
# would change nothing, so the values are those of clipping every + - * / sqr.
# Constant subtrees are Python floats (IEEE double arithmetic, as numpy's; sin,
# cos and sqrt from math), everything else 2-d arrays whose axes are 1 or full.
Value = Array | float
Valued = tuple[Value, float]


def _clip(x: Array, bound: float) -> Valued:
    if bound <= BOUND:
        return x, bound
    # minimum/maximum without out= are the cheapest clip for small arrays
    return np.minimum(np.maximum(x, -BOUND), BOUND), BOUND


def _fclip(v: float) -> Valued:
    if v > BOUND:
        v = BOUND
    elif v < -BOUND:
        v = -BOUND
    return v, abs(v)


def _add(x: Valued, y: Valued) -> Valued:
    a, b = x[0], y[0]
    if a.__class__ is float and b.__class__ is float:
        return _fclip(a + b)  # type: ignore[operator]
    return _clip(np.add(a, b), x[1] + y[1])


def _sub(x: Valued, y: Valued) -> Valued:
    a, b = x[0], y[0]
    if a.__class__ is float and b.__class__ is float:
        return _fclip(a - b)  # type: ignore[operator]
    return _clip(np.subtract(a, b), x[1] + y[1])


def _mul(x: Valued, y: Valued) -> Valued:
    a, b = x[0], y[0]
    if a.__class__ is float and b.__class__ is float:
        return _fclip(a * b)  # type: ignore[operator]
    return _clip(np.multiply(a, b), x[1] * y[1])


def _div(x: Valued, y: Valued) -> Valued:
    a, b = x[0], y[0]
    if b.__class__ is float:
        if abs(b) < DIVISION_EPS:  # type: ignore[arg-type]
            return 1.0, 1.0
        if a.__class__ is float:
            return _fclip(a / b)  # type: ignore[operator]
        return _clip(np.divide(a, b), x[1] / abs(b))  # type: ignore[arg-type]
    a = np.asarray(a, dtype=np.float64).reshape((1, 1)) if a.__class__ is float else a
    assert isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
    out = np.empty((max(a.shape[0], b.shape[0]), max(a.shape[1], b.shape[1])))
    out.fill(1.0)
    np.divide(a, b, out=out, where=np.abs(b) >= DIVISION_EPS)
    return _clip(out, max(1.0, x[1] / DIVISION_EPS))


def _sin(x: Valued) -> Valued:
    a = x[0]
    if a.__class__ is float:
        v = math.sin(a)  # type: ignore[arg-type]
        return v, abs(v)
    return np.sin(a), 1.0


def _cos(x: Valued) -> Valued:
    a = x[0]
    if a.__class__ is float:
        v = math.cos(a)  # type: ignore[arg-type]
        return v, abs(v)
    return np.cos(a), 1.0


def _nop(x: Valued) -> Valued:
    return x


def _neg(x: Valued) -> Valued:
    a = x[0]
    return (-a if a.__class__ is float else np.negative(a)), x[1]


def _sqr(x: Valued) -> Valued:
    a = x[0]
    if a.__class__ is float:
        return _fclip(a * a)  # type: ignore[operator]
    return _clip(np.multiply(a, a), x[1] * x[1])


def _sqrt(x: Valued) -> Valued:
    a = x[0]
    if a.__class__ is float:
        v = math.sqrt(abs(a))  # type: ignore[arg-type]
        return v, v
    return np.sqrt(np.abs(a)), math.sqrt(x[1])


UNARY: dict[str, Callable[[Valued], Valued]] = {
    "sin": _sin,
    "cos": _cos,
    "nop": _nop,
    "-": _neg,
    "sqr": _sqr,
    "sqrt": _sqrt,
}
BINARY: dict[str, Callable[[Valued, Valued], Valued]] = {
    "+": _add,
    "-": _sub,
    "*": _mul,
    "/": _div,
}
VARIABLES = ("time", "segment_id", "ADF")
#: The variable only the vertical expression may use: the horizontal one's value.
ADF = "ADF"


def check_meanings(rules: RuleSet) -> None:
    """Raise a one-line :class:`ConfigError` (the file and line of the rule) unless every
    function, variable and constant of ``rules`` has a meaning here, and ADF is kept to
    the vertical expression: what a grammar file must give the evaluator."""
    for alt in rules.all_rules:  # a constant must be a finite float (1e309 is not)
        for symbol in alt.rhs:
            number = decimal_of(symbol)
            if number is not None and not math.isfinite(float(number)):
                raise ConfigError(
                    f"{rules.where(alt.rule_id)}: the constant {symbol[:40]} is not a finite "
                    "number of double precision (at most about 1.8e308 in size)"
                )
    c = codec(rules)
    names = {1: tuple(UNARY), 2: tuple(BINARY)}
    for (symbol, arity), (_stm, _x, op_alt) in c.functions.items():
        if symbol in rules.functions and arity in (1, 2):
            continue  # bound to a function of one's own: checked when it is imported
        if symbol not in names.get(arity, ()):
            known = ", ".join(f"{name}/{n}" for n, table in names.items() for name in table)
            raise ConfigError(
                f"{rules.where(op_alt.rule_id)}: the phenotype has no function {symbol!r} of "
                f"{arity} operand{'s' if arity != 1 else ''} (functions: {known}; bind one "
                "of your own with grammar_functions)"
            )
    for symbol, (_stm, x_alt) in c.leaves.items():
        if symbol not in VARIABLES:
            raise ConfigError(
                f"{rules.where(x_alt.rule_id)}: {symbol!r} is neither a nonterminal (no rule "
                f"defines it) nor a terminal the phenotype evaluates (variables: "
                f"{', '.join(VARIABLES)}; numbers; an integer range a..b)"
            )
        if symbol == ADF and rules.in_expression(x_alt, HORIZONTAL):
            raise ConfigError(
                f"{rules.where(x_alt.rule_id)}: ADF (the horizontal expression's value) is "
                "defined only in the vertical expression: mark it [vertical]"
            )


def _constant(value: float) -> Valued:
    return float(value), abs(float(value))


@lru_cache(maxsize=256)
def _number(symbol: str) -> Valued | None:
    """The value of a constant terminal (``"3.1416"``), None for any other symbol."""
    number = decimal_of(symbol)
    return None if number is None else _constant(float(number))


@lru_cache(maxsize=16)
def _grid(steps: int, joints: int, time_step: float = 1.0) -> dict[str, Valued]:
    time = np.arange(steps, dtype=np.float64).reshape(steps, 1)
    if time_step != 1.0:
        time = time * time_step
    segment = np.arange(joints, dtype=np.float64).reshape(1, joints)
    time.flags.writeable = False
    segment.flags.writeable = False
    return {
        "time": (time, float(steps - 1) * abs(time_step)),
        "segment_id": (segment, float(joints - 1)),
    }


def _value(node: Node, env: dict[str, Valued]) -> Valued:
    # The meaning comes from the terminals the tree's rules yield (the function symbol
    # of X -> OP STM.., the variable or constant of X -> terminal), so one evaluator
    # serves every grammar check_meanings accepts.
    while len(node.children) == 1 and len(node.alt.rhs) == 1:
        node = node.children[0]  # GP -> STM, STM -> X
    kids = node.children
    if kids:
        op = kids[0].alt
        if op.meaning is not None:  # a function of one's own (snakebot.gp.functions)
            return op.meaning.evaluate([_value(k, env) for k in kids[1:]])  # type: ignore[no-any-return]
        symbol = op.rhs[0]
        if len(kids) == 2:
            unary = UNARY.get(symbol)
            if unary is None:
                raise GenotypeError(f"no function {symbol!r} of one operand")
            return unary(_value(kids[1], env))
        binary = BINARY.get(symbol)
        if binary is None or len(kids) != 3:
            raise GenotypeError(f"no function {symbol!r} of {len(kids) - 1} operands")
        return binary(_value(kids[1], env), _value(kids[2], env))
    if node.k is not None:
        return _constant(node.k / INT_SCALE)
    symbol = node.alt.rhs[0]
    constant = _number(symbol)
    if constant is not None:
        return constant
    value = env.get(symbol)
    if value is None:
        if symbol == ADF:
            raise GenotypeError("ADF is only defined in the vertical expression")
        raise GenotypeError(f"no variable {symbol!r}")
    return value


def _check_grid(steps: int, joints: int) -> None:
    for name, value in (("steps", steps), ("joints", joints)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise ConfigError(f"evaluation grid: {name} must be an integer >= 1, got {value!r}")


def raw_values(
    genotype: Genotype, steps: int = 180, joints: int = 14, time_step: float = 1.0
) -> tuple[Array, Array]:
    """Both expressions' protected, unclamped values, broadcastable to (steps, joints);
    ``time`` advances by ``time_step`` per control step."""
    _check_grid(steps, joints)
    grid = _grid(int(steps), int(joints), float(time_step))
    with np.errstate(all="ignore"):
        h = _value(genotype.horizontal, grid)
        v = _value(genotype.vertical, {**grid, ADF: h})
    return _as_array(h[0]), _as_array(v[0])


def _as_array(value: Value) -> Array:
    if isinstance(value, np.ndarray):
        return value
    return np.full((1, 1), value, dtype=np.float64)


def grid_tables(
    genotype: Genotype,
    steps: int = 180,
    joints: int = 14,
    limit: float = math.pi / 4,
    time_step: float = 1.0,
    saturation: str = "clamp",
) -> tuple[Array, Array]:
    """The (pitch, yaw) angle tables: float64, C-contiguous, shape (steps, joints).

    pitch comes from the horizontal actuator's expression, yaw from the vertical
    one; both are brought within [-limit, limit] by ``saturation`` (``clamp``, or
    ``tanh``: limit x tanh(x / limit)); ``time`` advances by ``time_step`` per
    control step. Bit-for-bit deterministic.
    """
    if not (isinstance(limit, int | float) and math.isfinite(limit) and limit > 0):
        raise ConfigError(f"evaluation: the joint limit must be a number > 0, got {limit!r}")
    saturate = _SATURATIONS.get(saturation)
    if saturate is None:
        raise ConfigError(f"evaluation: the saturation must be clamp or tanh, got {saturation!r}")
    h, v = raw_values(genotype, steps, joints, time_step)
    shape = (int(steps), int(joints))
    return saturate(h, shape, limit), saturate(v, shape, limit)


def angle_tables(genotype: Genotype, physics: PhysicsConfig) -> tuple[Array, Array]:
    """The (pitch, yaw) tables a trial of ``genotype`` under ``physics`` runs."""
    return grid_tables(
        genotype,
        physics.control_steps,
        physics.joints,
        physics.angle_limit,
        time_step(physics),
        physics.angle_saturation,
    )


def time_step(physics: PhysicsConfig) -> float:
    """How far the programs' ``time`` advances per control step (``physics.time_unit``)."""
    return physics.control_dt if physics.time_unit == "second" else 1.0


def measure_genotype(
    fidelity: Fidelity, genotype: Genotype, damaged: Sequence[int] = ()
) -> TrialResult:
    """One genotype's fitness (and its trial's outcome) measured at ``fidelity``."""
    pitch, yaw = angle_tables(genotype, fidelity.physics)
    (result,) = measure(fidelity, pitch[None], yaw[None], damaged)
    return result


@dataclass(frozen=True)
class RecordedTrial:
    """A program's trial as an experiment records it: the motion at heading 0, the
    fitness trials' result, and the gait class of both."""

    recording: Recording  # heading 0 of the fidelity's physics: what figures and animations show
    result: TrialResult  # the trials at the fidelity: the fitness, displacement and direction
    gait: str  # snakebot.analysis.gait_class.trial_gait of the two


def recorded_trial(
    fidelity: Fidelity, pitch: Array, yaw: Array, damaged: Sequence[int] = ()
) -> RecordedTrial:
    """The trial of the tables (``pitch``, ``yaw``) (of a genotype: :func:`angle_tables`)
    with segments ``damaged`` limp: its fitness measured at ``fidelity`` (for an
    experiment, :func:`snakebot.fidelity.full_fidelity`: the fitness and direction it
    records) and its motion recorded at heading 0, classified as a run's best-of-run is.
    The segments are indices, checked where they came in (an option, a config)."""
    recording = record_trial(fidelity, pitch, yaw, damaged)
    (result,) = measure(fidelity, pitch[None], yaw[None], damaged)
    gait = trial_gait(
        pitch,
        yaw,
        recording.trajectory,
        recording.ground_contacts,
        result.direction_deg,
        result.displacement_m,
    )
    return RecordedTrial(recording, result, gait)


def _clamped(value: Value, shape: tuple[int, int], limit: float) -> Array:
    out = np.empty(shape, dtype=np.float64)
    np.maximum(value, -limit, out=out)
    return np.minimum(out, limit, out=out)


def _tanh(value: Value, shape: tuple[int, int], limit: float) -> Array:
    # limit x tanh(x / limit): slope 1 at 0, so small angles are as asked, and never
    # beyond the stops; the clamp guards the last rounding at tanh = +-1.
    out = np.empty(shape, dtype=np.float64)
    out[...] = value
    np.divide(out, limit, out=out)
    np.tanh(out, out=out)
    np.multiply(out, limit, out=out)
    return _clamped(out, shape, limit)


_SATURATIONS: dict[str, Callable[[Value, tuple[int, int], float], Array]] = {
    "clamp": _clamped,
    "tanh": _tanh,
}


def tree_values(
    tree: Node,
    steps: int = 180,
    joints: int = 14,
    adf: Array | None = None,
) -> Array:
    """One tree's protected, unclamped value as a full (steps, joints) array."""
    _check_grid(steps, joints)
    env = dict(_grid(int(steps), int(joints)))
    if adf is not None:
        adf = np.asarray(adf, dtype=np.float64)
        env[ADF] = (adf, float(np.max(np.abs(adf))) if adf.size else 0.0)
    with np.errstate(all="ignore"):
        value, _bound = _value(tree, env)
    return np.ascontiguousarray(np.broadcast_to(value, (int(steps), int(joints))))
