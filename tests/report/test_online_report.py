"""The reports of a sweep with G*+: the paper's comparison unchanged, G*+ apart."""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from snakebot.report.adapt import extension_table, level_stats, paired_table, recovery_table


def curves(runs: int, generations: int, offset: float, seed: int) -> dict[int, list[float]]:
    rng = np.random.default_rng(seed)
    return {
        k: list(offset + 0.05 * np.arange(generations) + rng.normal(0, 0.05, generations))
        for k in range(runs)
    }


PAPER = {"G": curves(5, 6, 0.5, 1), "G*": curves(5, 6, 0.6, 2)}
PLUS = curves(5, 6, 0.7, 3)


def test_adding_gstarplus_leaves_the_papers_comparison_as_it_was():
    two = level_stats(2, (3, 10), PAPER, ("G", "G*"))
    three = level_stats(2, (3, 10), {**PAPER, "G*+": PLUS}, ("G", "G*", "G*+"))
    assert two is not None and three is not None
    assert list(three.arms) == ["G", "G*", "G*+"]
    for arm in ("G", "G*"):  # bootstrap bands included: the same streams
        assert asdict(three.arms[arm]) == asdict(two.arms[arm])
    paper_numbers = ("p_final", "a12_final", "p_auc", "a12_auc", "paired")
    assert [getattr(three, k) for k in paper_numbers] == [getattr(two, k) for k in paper_numbers]
    assert two.extension == [] and extension_table([two]) is None
    assert [(c.arm, c.against) for c in three.extension] == [("G*+", "G*"), ("G*+", "G")]
    fh = 10.0
    assert recovery_table([three], fh).rows == recovery_table([two], fh).rows
    assert paired_table([three]).rows == paired_table([two]).rows
    table = extension_table([three])
    assert table is not None and [r[1] for r in table.rows] == ["G*+ vs G*", "G*+ vs G"]


def test_gstarplus_against_the_others_is_the_paired_and_unpaired_test_of_its_runs():
    three = level_stats(2, (3, 10), {**PAPER, "G*+": PLUS}, ("G", "G*", "G*+"))
    assert three is not None
    versus_gstar = three.extension[0]
    plus, gstar = three.arms["G*+"], three.arms["G*"]
    assert versus_gstar.paired.pairs == 5
    assert math.isclose(
        versus_gstar.paired.mean_diff_final, float(np.mean(plus.final) - np.mean(gstar.final))
    )
    assert versus_gstar.a12_final > 0.5  # G*+'s curves are higher here
    assert "beyond the paper" in (three.extension_sentence() or "")


def test_gstarplus_alone_has_its_own_numbers_and_no_paper_comparison():
    alone = level_stats(2, (3, 10), {"G*+": PLUS}, ("G*+",))
    three = level_stats(2, (3, 10), {**PAPER, "G*+": PLUS}, ("G", "G*", "G*+"))
    assert alone is not None and three is not None
    assert asdict(alone.arms["G*+"]) == asdict(three.arms["G*+"])  # its own bootstrap stream
    assert math.isnan(alone.p_final) and alone.paired.pairs == 0 and alone.extension == []
    assert recovery_table([alone], 10.0).rows == []
    table = extension_table([alone])
    assert table is not None and [r[1] for r in table.rows] == ["G*+ alone"]


def test_a_level_waits_for_every_arm_of_the_sweep():
    assert level_stats(2, (3, 10), PAPER, ("G", "G*", "G*+")) is None
    assert level_stats(2, (3, 10), {"G": PAPER["G"]}, ("G", "G*")) is None
