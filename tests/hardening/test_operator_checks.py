"""A researcher's operator is checked at every call: one line naming it, exit code 2,
and the experiment resumable (or, before its first commit, not made)."""

from __future__ import annotations

import sys

import pytest
from cli_helpers import fresh_module
from hardening_helpers import SMOKE, one_line_error, run

TINY = ["--set", "runs=1", "--set", "evolution.max_generations=1", "--workers", "1", "--quiet"]

OPERATORS = """\
from snakebot.gp import grammar_population, mutate_at


def short_init(grammar, rng, n, limits, /):
    return grammar_population(grammar, rng, max(n - 3, 0), limits)


def long_init(grammar, rng, n, limits, /):
    return grammar_population(grammar, rng, n + 5, limits)


def no_init(grammar, rng, n, limits, /):
    return []


def last(fitness, rng, evo, /):
    return -1


def far(fitness, rng, evo, /):
    return 10**6


def raising(genotype, grammar, rng, limits, /):
    raise RuntimeError("my bug")


def wrong_point(genotype, grammar, rng, limits, /):
    child, _point = mutate_at(genotype, grammar, rng, limits)
    return child, ("vertical", 10**6)


def two_args(genotype, rng, /):
    return genotype, None
"""


@pytest.fixture
def ops(tmp_path, monkeypatch):
    name = fresh_module(tmp_path, monkeypatch, "ops", OPERATORS)
    yield name
    sys.modules.pop(name, None)


@pytest.mark.parametrize(
    "key, function, fragment",
    [
        ("evolution.initialization", "short_init", "returned 7 genotypes, not the 10"),
        ("evolution.initialization", "long_init", "returned 15 genotypes, not the 10"),
        ("evolution.selection", "last", "index -1"),
        ("evolution.selection", "far", "index 1000000"),
        ("evolution.mutation", "raising", "raised RuntimeError: my bug"),
        ("evolution.mutation", "wrong_point", "the point"),
        ("evolution.mutation", "two_args", "cannot take the 4 arguments"),
    ],
)
def test_a_faulty_operator_is_one_line_naming_it(tmp_path, ops, key, function, fragment):
    out = tmp_path / "out"
    extra = ["--set", "evolution.mutation_probability=1.0"] if "mutation" in key else []
    result = run(
        "evolve", "--config", SMOKE, "--out", out, *TINY, *extra, "--set", f"{key}={ops}:{function}"
    )
    one_line_error(result, key, f"{ops}:{function}", fragment)
    if key == "evolution.initialization" or function == "two_args":
        assert not out.exists()  # nothing committed: nothing left
    else:  # generation 0 committed: the experiment is resumable, and fails the same way
        again = run("evolve", "--out", out, "--resume", "--quiet")
        one_line_error(again, key, fragment)


def test_an_adaptation_initialization_returning_none_is_refused(healthy, tmp_path, ops):
    out = tmp_path / "ad"
    result = run(
        "adapt",
        "--from",
        healthy,
        "--out",
        out,
        *TINY,
        "--set",
        f"adaptation.initialization={ops}:no_init",
    )
    one_line_error(result, "adaptation.initialization", "returned 0 genotypes")
    assert not out.exists()


def test_a_failing_operator_with_force_keeps_the_old_experiment(healthy, tmp_path, ops):
    from hardening_helpers import tree_snapshot

    before = {k: v for k, v in tree_snapshot(healthy).items() if not k.endswith(("-wal", "-shm"))}
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        healthy,
        "--force",
        *TINY,
        "--set",
        f"evolution.initialization={ops}:short_init",
    )
    one_line_error(result, "evolution.initialization")
    after = {k: v for k, v in tree_snapshot(healthy).items() if not k.endswith(("-wal", "-shm"))}
    assert after == before
    assert not [p for p in healthy.parent.iterdir() if p.name.startswith(".h.")]


def test_an_imported_stdlib_function_of_a_fitting_signature_is_checked_at_its_call(tmp_path):
    # own round: os.path is imported already (found by its file, not "no module named"),
    # join takes (a, *p), so only its first call shows it is no mutation
    out = tmp_path / "out"
    result = run(
        "evolve",
        "--config",
        SMOKE,
        "--out",
        out,
        *TINY,
        "--set",
        "evolution.mutation_probability=1.0",
        "--set",
        "evolution.mutation=os.path:join",
    )
    one_line_error(result, "evolution.mutation (os.path:join) raised TypeError")


def test_a_symlink_loop_is_named(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    one_line_error(run("show-grammar", tmp_path / "a"), "a symlink loop")
