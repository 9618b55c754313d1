"""The library's front door: the fitness an experiment records, in one call.

    import snakebot
    snakebot.measure("runs/quick/best/run-00.xml", "runs/quick")   # = the store's fitness

``snakebot.simulate_trial`` is the raw core under it: one trial at one heading of
one physics, which is not what an experiment records when its config measures
several headings (``fidelity.trials``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from snakebot.config import ExperimentConfig, load_config, load_experiment_config
from snakebot.errors import ConfigError
from snakebot.fidelity import full_fidelity, with_engine
from snakebot.gp.genotype import Genotype, genotype_from_sexprs, load_genotype
from snakebot.gp.language import config_rules
from snakebot.gp.phenotype import measure_genotype
from snakebot.grammar.cfg import RuleSet
from snakebot.physics import check_damaged

Program = Genotype | str | Path | tuple[str, str]
ConfigLike = ExperimentConfig | str | Path


def measure(
    program: Program, config: ConfigLike, damaged: Sequence[int] = (), engine: str = "ode"
) -> float:
    """The full-fidelity fitness of ``program`` under ``config`` with segments ``damaged``
    limp: exactly the fitness an experiment with that config records for it.
    ``engine="mujoco"`` measures the same trials of the same body in MuJoCo instead
    (``pip install 'snakegp[mujoco]'``): a second opinion, not what a run records.
    ``damaged`` holds segment indices (``(3, 7)``, as ``--segments 3,7``), not a count.

    ``program`` is a :class:`~snakebot.gp.Genotype`, a genotype file (.xml, .sexp) or a
    (horizontal, vertical) pair of S-expressions; ``config`` an
    :class:`~snakebot.config.ExperimentConfig`, a YAML config file, or an experiment
    directory (its config.yaml, read as what it meant when it was written)."""
    experiment = as_config(config)
    fidelity = with_engine(full_fidelity(experiment), engine)
    segments = check_damaged(tuple(damaged), experiment.physics)
    genotype = as_genotype(program, config_rules(experiment))
    return measure_genotype(fidelity, genotype, segments).fitness


def as_genotype(program: Program, rules: RuleSet | None = None) -> Genotype:
    """A genotype from any of the forms :func:`measure` takes (files and S-expressions
    read with ``rules``, a config's grammar; default: Fig. 4)."""
    if isinstance(program, Genotype):
        return program
    if isinstance(program, tuple):
        if len(program) != 2 or not all(isinstance(p, str) for p in program):
            raise ConfigError("a program pair is (horizontal, vertical) S-expressions")
        return genotype_from_sexprs(*program, rules)
    return load_genotype(program, rules)


def as_config(config: ConfigLike) -> ExperimentConfig:
    """An experiment config from any of the forms :func:`measure` takes."""
    if isinstance(config, ExperimentConfig):
        return config
    path = Path(config)
    if path.is_dir():
        return load_experiment_config(path / "config.yaml")
    if path.name == "config.yaml" and (path.parent / "store.sqlite").is_file():
        return load_experiment_config(path)
    return load_config(ExperimentConfig, path)
