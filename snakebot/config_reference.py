"""The config reference (docs/config.md), generated from the config classes: every key's
type and default from the dataclasses of :mod:`snakebot.config`, its range and meaning
from :data:`KEYS`. ``tests/test_config_reference.py`` checks that every key has an entry
(a new key without one fails) and that docs/config.md is :func:`reference`'s text;
``python -m snakebot.config_reference > docs/config.md`` writes it again.
"""

# ruff: noqa: E501 - KEYS is a table of text, one key a line

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Iterator
from typing import Any, Literal, get_args, get_origin

from snakebot.config import ExperimentConfig, FunctionBindings, OperatorChoice, to_mapping
from snakebot.migrations import CONFIG_VERSION

#: Every config key (dotted): its range (or choices) and what it means.
KEYS: dict[str, tuple[str, str]] = {
    "config_version": (
        f"1..{CONFIG_VERSION}",
        "what the keys a config omits mean: a config of an older version means the defaults of its time (docs/fidelity.md)",
    ),
    "name": ("any", "the experiment's name, shown in its reports"),
    "purpose": ("", "`test`: every report says the numbers are not results"),
    "seed": (
        "0..2^128-1",
        "the experiment seed: every random stream of every run is drawn from it",
    ),
    "runs": ("1..100000", "independent runs"),
    "first_run": (
        "0..10^9",
        "the number of the first run: runs first_run .. first_run + runs - 1, run k alone is run k of a sweep",
    ),
    "workers": ("0..4096", "worker processes; 0: one per core (`--workers`)"),
    "batch_size": ("1..100000", "at most this many trials per task sent to a worker"),
    "parallel_runs": ("0..4096", "runs evolved side by side; 0: one more than the workers"),
    "grammar_file": (
        "a .bnf file",
        'the grammar G (docs/gp.md, "Grammar files"), relative to the config file; empty: the paper\'s Fig. 4',
    ),
    "grammar_functions": (
        "symbol: package.module:function",
        "functions of one's own that the grammar file names as terminals, e.g. `{tanh: mylab.functions:tanh}` (docs/extending.md); imported only to evaluate programs",
    ),
    "physics.segments": ("2..200", "spheres of the body (joints: one fewer)"),
    "physics.radius": ("> 0 m", "radius of each sphere"),
    "physics.mass": ("> 0 kg", "mass of each sphere"),
    "physics.angle_limit": ("(0, 1.5) rad", "each joint's stops, +-"),
    "physics.servo_gain": (">= 0", "P gain of the servo driving a joint to its desired angle"),
    "physics.max_torque": (">= 0 N m", "the servo's torque limit"),
    "physics.friction_mu": (">= 0", "Coulomb friction of the ground"),
    "physics.rolling_friction": (">= 0", "rolling-resistance coefficient"),
    "physics.rolling_model": ("", "how rolling resistance is applied (docs/physics.md)"),
    "physics.friction_directions": (
        "",
        "`slip`: each contact's first friction direction along its slip (isotropic); `axes`: ODE's fixed axes",
    ),
    "physics.contact_erp": ("[0, 1]", "error reduction of contacts"),
    "physics.contact_cfm": (">= 0", "constraint force mixing of contacts"),
    "physics.self_collision": ("", "whether the spheres collide with each other"),
    "physics.damage_mode": (
        "",
        "what a damaged joint does: `limp` (no motor), `held` (its servo holds 0), `locked` (rigid at 0)",
    ),
    "physics.time_unit": (
        "",
        "the unit of the programs' `time`: the control step index, or seconds",
    ),
    "physics.angle_saturation": ("", "how a desired angle beyond the stops is brought within them"),
    "physics.gravity": ("m/s^2", "gravity"),
    "physics.erp": ("[0, 1]", "the world's error reduction"),
    "physics.cfm": (">= 0", "the world's constraint force mixing"),
    "physics.solver": ("", "ODE's dWorldStep (`step`) or QuickStep"),
    "physics.substeps": ("1..1000", "physics steps per control step"),
    "physics.iterations": ("1..10000", "QuickStep's iterations"),
    "physics.ode_seed": ("0..2^64-1", "ODE's random seed, set before every trial"),
    "physics.step_memory_reserve": ("0..2^30 bytes", "ODE's step memory reserve"),
    "physics.initial_heading": ("[-100, 100] rad", "the heading the body starts straight along"),
    "physics.control_steps": ("1..100000", "control steps of a trial"),
    "physics.control_dt": ("(0, 10] s", "duration of one control step"),
    "physics.max_speed": (
        "> 0 m/s",
        "a faster segment makes the trial invalid (an exploded simulation)",
    ),
    "physics.max_joint_gap": ("> 0 m", "a joint pulled further apart makes the trial invalid"),
    "gp.max_depth": ("1..200", "the deepest expression tree after every operator"),
    "gp.max_size": (
        "1..100000, >= init_max_depth",
        "the most symbols of an expression after every operator",
    ),
    "gp.init_min_depth": (
        "1..init_max_depth",
        "the shallowest initial tree (ramped half-and-half)",
    ),
    "gp.init_max_depth": ("init_min_depth..max_depth", "the deepest initial tree"),
    "evolution.population": ("2..1000000", "individuals per generation"),
    "evolution.tournament_size": (
        "1..population",
        "contestants of a tournament (and of parsimony's fitness tournaments)",
    ),
    "evolution.elitism": (
        "0..population-1",
        "the fittest carried unchanged into the next generation",
    ),
    "evolution.reproduction_ratio": (
        "[0, 1]",
        "the share of a generation made by copying selected parents (the rest by crossover)",
    ),
    "evolution.mutation_probability": ("[0, 1]", "the probability that an offspring is mutated"),
    "evolution.target_fitness": (
        "a number",
        "a run stops once its best is above it (in the fitness's units)",
    ),
    "evolution.max_generations": ("0..100000", "the last generation"),
    "evolution.stagnation_generations": (
        "1..100000",
        "a run stops after this many generations without a better best",
    ),
    "evolution.initialization": (
        "`ramped`, `grammar`, package.module:function",
        "generation 0 after the champions placed in it (adaptation); `{name, params}` for parameters (docs/extending.md)",
    ),
    "evolution.selection": (
        "`tournament`, `parsimony`, package.module:function",
        "how a parent is chosen; `parsimony`: the double tournament (params `parsimony` in [1, 2], `size_first`)",
    ),
    "evolution.crossover": (
        "`subtree`, `none`, package.module:function",
        "how two parents are crossed; `none`: every offspring a copy",
    ),
    "evolution.mutation": (
        "`grammar`, package.module:function, or a list with rates",
        "how an offspring is mutated; several: `[{name, rate, params}, ...]`, one picked per mutation by rate_i / sum of rates",
    ),
    "evolution.fitness": (
        "`distance`, `velocity_along`, package.module:function",
        "what a trial's fitness is: the paper's distance, or a function of the trial's measures (docs/extending.md)",
    ),
    "adaptation.damage_levels": (
        "counts in 0..joints, distinct",
        "damaged segments per damage level of the sweep",
    ),
    "adaptation.runs": ("1..100000", "runs per damage level and arm"),
    "adaptation.first_run": ("0..10^9", "the number of the first adaptation run"),
    "adaptation.population": (
        "0 or 2..1000000",
        "the adaptation's population; 0: evolution.population",
    ),
    "adaptation.mutation_probability": ("[0, 1]", "the adaptation's mutation probability"),
    "adaptation.max_generations": ("0..100000", "the adaptation's last generation"),
    "adaptation.stop_early": ("", "whether target fitness and stagnation end an adaptation run"),
    "adaptation.initialization": (
        "an initialization operator",
        "generation 0 after the champions (`grammar`: drawn from the grammar under test)",
    ),
    "adaptation.place_champions": (
        "",
        "whether the healthy best-of-run genotypes are placed in generation 0 (false: a contrast; old spelling: adaptation.seed_champions)",
    ),
    "adaptation.crossover": (
        "",
        "whether the adaptation crosses over (false: `crossover: none`, a contrast)",
    ),
    "adaptation.arms": ("`G`, `G*`, `G*+`, distinct", "the grammars compared"),
    "adaptation.online_programs": (
        "1..population",
        "G*+: the fittest distinct programs it learns from each generation",
    ),
    "adaptation.online_rate": ("[0, 1]", "G*+: how far its table moves each generation"),
    "fidelity.trials": (
        "1..64",
        "trials per full-fidelity fitness, trial j turned by j x heading_step_deg",
    ),
    "fidelity.heading_step_deg": ("[0, 360] degrees", "the turn between two trials of a fitness"),
    "fidelity.aggregate": ("", "how the trials' fitnesses are combined"),
    "fidelity.screen_substeps": (
        "0..1000",
        "substeps of the screen that measures new individuals first; 0: no screening",
    ),
    "fidelity.screen_rolling_model": (
        "",
        "the screen's rolling model (`same`: physics.rolling_model)",
    ),
    "fidelity.screen_solver": ("", "the screen's solver (`same`: physics.solver)"),
    "fidelity.racing": ("", "whether a confirmation stops an individual that cannot reach the top"),
    "fidelity.racing_spread": ("(0, 10]", "racing's per-trial spread, a share of the threshold"),
    "fidelity.racing_z": ("(0, 10]", "racing's standard errors of safety"),
    "fidelity.stop_confirmation": (
        "",
        "what a best above the target must hold at before a run stops: the reference, or full fidelity alone",
    ),
}


def keys() -> Iterator[tuple[str, Any, Any]]:
    """(dotted key, annotation, default) of every config key, in the classes' order."""

    def walk(cls: Any, default: Any, prefix: str) -> Iterator[tuple[str, Any, Any]]:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            value = getattr(default, f.name)
            if dataclasses.is_dataclass(value) and not isinstance(value, OperatorChoice):
                yield from walk(type(value), value, f"{prefix}{f.name}.")
            else:
                yield f"{prefix}{f.name}", hints[f.name], value

    yield from walk(ExperimentConfig, ExperimentConfig(), "")


def type_name(annotation: Any) -> str:
    """A key's type as the YAML spells it."""
    if annotation == FunctionBindings:
        return "mapping of symbol to operator"
    origin = get_origin(annotation)
    if origin is Literal:
        return " \\| ".join(f"`{a}`" for a in get_args(annotation))
    if origin in (typing.Union, types.UnionType) and OperatorChoice in get_args(annotation):
        several = any(get_origin(a) is tuple for a in get_args(annotation))
        return "operator" + (" or list" if several else "")
    if origin is tuple:
        return f"list of {type_name(get_args(annotation)[0])}"
    return {int: "integer", float: "number", bool: "boolean", str: "string"}[annotation]


def _default(name: str, value: Any) -> str:
    plain = to_mapping(ExperimentConfig())
    for part in name.split("."):
        plain = plain[part]
    return f"`{plain!r}`" if not isinstance(plain, str) else f"`{plain}`" if plain else '`""`'


def reference() -> str:
    """docs/config.md's text."""
    lines = [
        "# Config reference",
        "",
        "Every key of an experiment config (YAML; `--set SECTION.KEY=VALUE` sets one from",
        "the command line), generated from the config classes of `snakebot/config/schema.py` by",
        "`python -m snakebot.config_reference` (tests/test_config_reference.py checks it",
        "covers them all). `snakegp config --config F --set K=V` prints a resolved config.",
        "A value out of its range is a one-line error naming the key. An operator is a",
        "name, or `{name: ..., params: {...}}` (docs/extending.md).",
        "",
    ]
    section = None
    for name, annotation, value in keys():
        head = name.split(".")[0] if "." in name else ""
        if head != section:
            section = head
            lines += [
                f"## {'`' + head + '`' if head else 'Top level'}",
                "",
                "| key | type | default | range | meaning |",
                "|---|---|---|---|---|",
            ]
        span, meaning = KEYS[name]
        lines.append(
            f"| `{name}` | {type_name(annotation)} | {_default(name, value)} | {span} | {meaning} |"
        )
    lines += [""]
    for i in range(len(lines) - 1, 0, -1):  # a blank line before each new section's heading
        if lines[i].startswith("## ") and lines[i - 1] != "":
            lines.insert(i, "")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(reference(), end="")
