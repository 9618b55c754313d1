"""Selection that sees individuals, and the built-in double tournament (parsimony)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from platform_helpers import SMOKE, one_line_error, run

from snakebot.config import EvolutionConfig
from snakebot.evolution.operators import BUILT_IN, sees_individuals, tournament_selection
from snakebot.evolution.selection import Contestant, parsimony_tournament, tournament
from snakebot.gp import genotype_from_sexprs

TINY = ["--set", "runs=1", "--set", "evolution.max_generations=2", "--workers", "1", "--quiet"]
EVO = EvolutionConfig(population=6, tournament_size=2)


def individuals(sizes, fitness):
    out = []
    for i, (size, f) in enumerate(zip(sizes, fitness, strict=True)):
        horizontal = "time" if size == 1 else "(" + " ".join(["+"] + ["time"] * 2) + ")"
        g = genotype_from_sexprs(horizontal, "segment_id")
        out.append(Contestant(i, g, f, size, 1))
    return out


def test_which_selections_see_individuals():
    assert sees_individuals(BUILT_IN["selection"]["parsimony"])
    assert not sees_individuals(tournament_selection)


def test_fitness_first_the_smaller_of_two_fitness_winners_with_probability_d_over_2():
    pop = individuals([5, 1, 9, 3, 7, 2], [1.0, 4.0, 9.0, 2.0, 8.0, 3.0])
    fitness = [i.fitness for i in pop]
    for seed in range(300):
        rng = np.random.default_rng(seed)
        mirror = copy.deepcopy(rng)
        got = parsimony_tournament(pop, rng, EVO, parsimony=2.0)
        a, b = tournament(fitness, mirror, 2), tournament(fitness, mirror, 2)
        assert got == (a if pop[a].size <= pop[b].size else b)  # D = 2: always the smaller


def test_the_smaller_wins_seven_times_in_ten_at_d_1_4():
    pop = individuals([1, 3], [1.0, 1.0])  # equal fitness: the qualifiers are random
    wins = contests = 0
    rng = np.random.default_rng(0)
    for _ in range(4000):
        mirror = copy.deepcopy(rng)
        a, b = tournament([1.0, 1.0], mirror, 2), tournament([1.0, 1.0], mirror, 2)
        got = parsimony_tournament(pop, rng, EVO, parsimony=1.4)
        if a != b:
            contests += 1
            wins += got == 0
    assert abs(wins / contests - 0.7) < 0.03


def test_size_first_qualifies_by_size_and_picks_the_fittest():
    pop = individuals([1, 3, 1, 3], [1.0, 9.0, 2.0, 8.0])
    # D = 2: each qualifier is the smaller of its two draws; the fittest qualifier wins
    for seed in range(200):
        rng = np.random.default_rng(seed)
        mirror = copy.deepcopy(rng)
        got = parsimony_tournament(pop, rng, EVO, parsimony=2.0, size_first=True)
        qualifiers = []
        for _ in range(EVO.tournament_size):
            a, b = (int(x) for x in mirror.integers(4, size=2))
            mirror.random()
            qualifiers.append(a if pop[a].size <= pop[b].size else b)
        assert got == max(qualifiers, key=lambda i: (pop[i].fitness, -qualifiers.index(i)))


def test_a_parsimony_tournament_end_to_end(tmp_path):
    value = "{name: parsimony, params: {parsimony: 2}}"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        tmp_path / "p",
        "--set",
        f"evolution.selection={value}",
        *TINY,
    )
    assert result.exit_code == 0, result.output


def test_a_selection_of_ones_own_that_sees_individuals_end_to_end(lab, tmp_path):
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        tmp_path / "s",
        "--set",
        f"evolution.selection={lab}:smallest",
        *TINY,
    )
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize(
    "params, fragment",
    [
        ("{parsimony: 3}", "parsimony must be in [1, 2], got 3"),
        ("{pressure: 1}", "has no parameter 'pressure' (its keywords: parsimony, size_first)"),
    ],
)
def test_parsimony_parameters_are_checked_before_anything_is_made(tmp_path, params, fragment):
    out = tmp_path / "bad"
    value = f"{{name: parsimony, params: {params}}}"
    result = run(
        "evolve", "--config", SMOKE, "--out", out, "--set", f"evolution.selection={value}", *TINY
    )
    one_line_error(result, "evolution.selection.params", fragment)
    assert not out.exists()
