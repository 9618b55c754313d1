"""A researcher's module of operators and fitnesses on sys.path, fresh for each test."""

from __future__ import annotations

import sys

import pytest
from cli_helpers import fresh_module

LAB = """\
from snakebot.gp import mutate_at


def stepped(genotype, grammar, rng, limits, /, step=1):
    # the built-in's draws, `step` times over: a mutation with a parameter
    child, point = genotype, None
    for _ in range(step):
        child, point = mutate_at(child, grammar, rng, limits)
    return child, point


def keep(genotype, grammar, rng, limits, /):
    return genotype.copy(), None


def smallest(individuals, rng, evo, /):
    # sees the individuals: the smallest of two drawn
    a, b = (int(i) for i in rng.integers(len(individuals), size=2))
    return a if individuals[a].size <= individuals[b].size else b


def forward(measures, /, scale=1.0):
    return scale * measures.dx


def broken(measures, /):
    return float("nan")
"""


@pytest.fixture
def lab(tmp_path, monkeypatch):
    """The name of a fresh module holding LAB's functions, importable."""
    name = fresh_module(tmp_path, monkeypatch, "lab", LAB)
    yield name
    sys.modules.pop(name, None)
