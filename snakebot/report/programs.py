"""The best-of-run programs of an experiment, as a person reads them: DIR/programs.md.

The genotypes come from the store (the individual each finished run names as its
best; best/RUN.xml holds the same), so the listing needs nothing but the store.
Each expression is shown as its S-expression, its infix form and its
sympy-simplified form (:mod:`snakebot.gp.readable`), on the experiment's own
evaluation grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from snakebot.experiments.best_of_run import best_genotype
from snakebot.gp import Genotype
from snakebot.gp.readable import ReadableExpression, ReadableGenotype, readable
from snakebot.store.directory import ExperimentDir
from snakebot.store.files import write_atomic

PROGRAMS_NAME = "programs.md"
#: What each expression drives (docs/gp.md: horizontal -> pitch, vertical -> yaw).
ACTUATOR = {"horizontal": "pitch", "vertical": "yaw"}


@dataclass(frozen=True)
class BestProgram:
    """One finished run's best genotype, what the store says of it, and its readable forms."""

    key: str
    fitness: float
    gait: str
    damaged: tuple[int, ...]
    arm: str | None  # the adaptation arm ("G", "G*" or "G*+"), None for evolve runs
    genotype: Genotype
    forms: ReadableGenotype


def best_programs(exp: ExperimentDir) -> list[BestProgram]:
    """Every finished run's best-of-run program, in run order."""
    physics = exp.config().physics
    programs = []
    for run in exp.store.finished_runs():
        genotype = best_genotype(exp, run)
        programs.append(
            BestProgram(
                key=run.key,
                fitness=float(run.best_fitness or 0.0),
                gait=run.result.get("gait", "?"),
                damaged=run.damaged,
                arm=run.arm if exp.kind == "adapt" else None,
                genotype=genotype,
                forms=readable(
                    genotype, physics.control_steps, physics.joints, physics.angle_limit
                ),
            )
        )
    return programs


def run_caption(program: BestProgram) -> str:
    """``fitness 26.22, sidewinding`` (with the damage and arm of an adaptation run)."""
    parts = [f"fitness {program.fitness:.2f}", program.gait]
    if program.damaged:
        parts.append(f"damaged segments {','.join(map(str, program.damaged))}")
    if program.arm:
        parts.append(f"arm {program.arm}")
    return ", ".join(parts)


def clamp_note(form: ReadableExpression, limit: float) -> str:
    """What the joint limit does to this expression's angles, in words."""
    if math.isnan(form.clamped):
        return "clamping unknown here: its grammar functions' code cannot be imported"
    if form.clamped == 0:
        return f"within ±{limit:.4g} rad everywhere: not clamped"
    return f"clamped to ±{limit:.4g} rad on {form.clamped:.0%} of the grid"


LEGEND = (
    "`time` is the control step 0..{last_step}, `segment_id` the joint 0..{last_joint}; "
    "`ADF` (vertical only) is the horizontal expression's value before the clamp. "
    "`pdiv(x, y)` is x/y, or 1 where |y| < 1e-6; `clip(x)` clips x to [-1e6, 1e6]; "
    "both appear only where they act on this grid. Numbers are shown to 6 significant "
    "digits (3.1416 is the grammar's constant, not pi). *(as built)*: too big to simplify "
    "within the time bound, shown in sympy's canonical form."
)


def programs_markdown(programs: list[BestProgram], title: str, limit: float) -> str:
    """The Markdown listing of ``programs``: per run, both expressions in three forms."""
    lines = [f"# Best-of-run programs: {title}", ""]
    if not programs:
        return "\n".join(lines + ["No finished run.", ""])
    grid = programs[0].forms
    lines += [
        LEGEND.format(last_step=grid.steps - 1, last_joint=grid.joints - 1),
        "",
    ]
    for program in programs:
        lines += [f"## {program.key}: {run_caption(program)}", ""]
        for form in program.forms.expressions():
            simplified_label = "simplified" if form.simplified_ok else "as built"
            lines += [
                f"**{form.expression}** ({ACTUATOR[form.expression]}; {clamp_note(form, limit)})",
                "",
                "```",
                f"S-expression  {form.sexpr}",
                f"infix         {form.infix}",
                f"{simplified_label:<13} {form.simplified}",
                "```",
                "",
                f"$${form.latex}$$",
                "",
            ]
    return "\n".join(lines)


def write_programs(exp: ExperimentDir, programs: list[BestProgram] | None = None) -> Path:
    """Write DIR/programs.md atomically; returns its path."""
    if programs is None:
        programs = best_programs(exp)
    config = exp.config()
    text = programs_markdown(programs, config.name, config.physics.angle_limit)
    path = exp.path / PROGRAMS_NAME
    write_atomic(path, text)
    return path
