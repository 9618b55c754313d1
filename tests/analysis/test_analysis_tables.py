"""The recovery table: our numbers, computed right, beside the paper's."""

from __future__ import annotations

import csv
import io

import pytest

from snakebot.analysis.stats import mann_whitney, mean_ci
from snakebot.analysis.tables import (
    CSV_COLUMNS,
    NOT_REACHED,
    PAPER_RECOVERY,
    RecoveryRow,
    recovery_table,
)


def test_paper_recovery_holds_section_3_3():
    assert PAPER_RECOVERY[1]["G"] == (1.0, 25)
    assert PAPER_RECOVERY[1]["G*"] == (1.0, 11)
    finals = {d: (PAPER_RECOVERY[d]["G"].final, PAPER_RECOVERY[d]["G*"].final) for d in (2, 4, 8)}
    assert finals == {2: (0.94, 0.96), 4: (0.77, 0.80), 8: (0.64, 0.75)}
    assert all(PAPER_RECOVERY[d][arm].generations is None for d in (2, 4, 8) for arm in ("G", "G*"))


def _rows() -> list[RecoveryRow]:
    return [
        RecoveryRow(
            4,
            (3, 7, 11, 13),
            [0.70, 0.80, 0.75],
            [0.79, 0.81, 0.83],
            [0.5, 0.7, 0.75],
            [0.5, 0.8, 0.81],
        ),
        RecoveryRow(
            1,
            (7,),
            [1.0, 1.1, 1.05, 0.95],
            [1.1, 1.2, 1.15, 1.05],
            [0.6, 0.9, 1.0, 1.02],
            [0.6, 1.01, 1.1, 1.12],
        ),
        RecoveryRow(3, (2, 7, 12), [0.9], [0.9], [0.9], [0.9]),  # not a level of the paper
    ]


def test_recovery_table_csv():
    csv_text, _ = recovery_table(_rows())
    records = list(csv.DictReader(io.StringIO(csv_text)))
    assert tuple(records[0]) == CSV_COLUMNS
    assert [r["damage"] for r in records] == ["1", "3", "4"]  # sorted by damage
    one, three, four = records
    mean, low, high = mean_ci([1.0, 1.1, 1.05, 0.95])
    assert float(one["g_final_mean"]) == pytest.approx(mean, abs=1e-4)
    assert float(one["g_final_low"]) == pytest.approx(low, abs=1e-4)
    assert float(one["g_final_high"]) == pytest.approx(high, abs=1e-4)
    assert one["g_generations_to_recovery"] == "2"
    assert one["gstar_generations_to_recovery"] == "1"
    assert float(one["mann_whitney_p"]) == pytest.approx(
        mann_whitney([1.0, 1.1, 1.05, 0.95], [1.1, 1.2, 1.15, 1.05]), rel=1e-3
    )
    assert (one["paper_g_generations_to_recovery"], one["paper_gstar_generations_to_recovery"]) == (
        "25",
        "11",
    )
    assert four["g_generations_to_recovery"] == NOT_REACHED
    assert (four["paper_g_final"], four["paper_gstar_final"]) == ("0.77", "0.80")
    assert four["paper_g_generations_to_recovery"] == NOT_REACHED
    assert four["segments"] == "3 7 11 13" and four["runs_g"] == "3"
    # one run: no interval; a level the paper does not report: no paper columns
    assert three["g_final_mean"] == "0.9000" and three["g_final_low"] == ""
    assert three["paper_g_final"] == "" and three["mann_whitney_p"] == "1"


def test_recovery_table_markdown():
    _, md = recovery_table(_rows())
    lines = md.strip().splitlines()
    assert lines[0].startswith("| Damage |") and set(lines[1]) <= set("|-")
    assert len(lines) == 2 + 3
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    one, three, four = lines[2:]
    assert one.startswith("| 1 segment |") and "| 25 | 11 |" in one
    assert "| 1.00 | 1.00 |" in one
    assert four.startswith("| 4 segments |") and "| 0.77 | 0.80 |" in four
    assert NOT_REACHED in four
    assert "(one run)" in three and "—" in three


def test_recovery_table_carries_every_paper_figure():
    rows = [
        RecoveryRow.from_runs(d, (7,), [[0.5, 0.9]] * 3, [[0.5, 0.95]] * 3) for d in (1, 2, 4, 8)
    ]
    csv_text, md = recovery_table(rows)
    for figure in ("25", "11", "0.94", "0.96", "0.77", "0.80", "0.64", "0.75"):
        assert figure in md and figure in csv_text
    assert NOT_REACHED in md and NOT_REACHED in csv_text


def test_row_from_runs_of_unequal_length():
    row = RecoveryRow.from_runs(2, [4, 10], [[0.5, 0.8, 1.0], [0.6]], [[0.7, 0.9]])
    assert row.final_g == [1.0, 0.6]
    assert row.curve_g == pytest.approx([0.55, 0.7, 0.8])
    assert row.final_gstar == [0.9] and row.curve_gstar == [0.7, 0.9]
    assert row.segments == (4, 10)
