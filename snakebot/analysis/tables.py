"""The recovery table (issue 6): our adaptation results beside the paper's (§3.3).

One row per damage level: the mean final Fd/Fh of each grammar with its 95%
interval, the generation at which the mean Fd/Fh first reaches 1.0 (full
recovery), the Mann-Whitney p-value of final Fd/Fh, G against G*, and what the
paper reports for the same level.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from snakebot.analysis.stats import carry_forward, generations_to_recovery, mann_whitney, mean_ci

NOT_REACHED = "not reached"
_NONE_MD = "—"


class PaperRecovery(NamedTuple):
    """What the paper reports for one grammar at one damage level."""

    final: float  # Fd/Fh at the end of adaptation (0.94 = "94% of its previous velocity")
    generations: int | None  # generations to full recovery (Fd/Fh = 1); None: not reached


#: Paper §3.3 / Fig. 8, keyed by the number of damaged segments (out of 15).
PAPER_RECOVERY: dict[int, dict[str, PaperRecovery]] = {
    1: {"G": PaperRecovery(1.00, 25), "G*": PaperRecovery(1.00, 11)},
    2: {"G": PaperRecovery(0.94, None), "G*": PaperRecovery(0.96, None)},
    4: {"G": PaperRecovery(0.77, None), "G*": PaperRecovery(0.80, None)},
    8: {"G": PaperRecovery(0.64, None), "G*": PaperRecovery(0.75, None)},
}


@dataclass(frozen=True)
class RecoveryRow:
    """Our results at one damage level.

    ``final_*`` holds the final Fd/Fh of every run of that grammar (one value per
    run); ``curve_*`` the mean Fd/Fh over runs per generation, generation 0 first.
    """

    damage: int  # number of damaged segments
    segments: tuple[int, ...]  # which ones
    final_g: Sequence[float]
    final_gstar: Sequence[float]
    curve_g: Sequence[float]
    curve_gstar: Sequence[float]

    @classmethod
    def from_runs(
        cls,
        damage: int,
        segments: Sequence[int],
        runs_g: Iterable[ArrayLike],
        runs_gstar: Iterable[ArrayLike],
    ) -> RecoveryRow:
        """A row from each grammar's per-run Fd/Fh curves (one sequence per run).

        Runs of unequal length are extended with their last value
        (:func:`~snakebot.analysis.stats.carry_forward`); the final value of a run is
        its last one, and the curve is the mean over runs per generation.
        """
        g = carry_forward(runs_g)
        gs = carry_forward(runs_gstar)
        return cls(
            damage=int(damage),
            segments=tuple(int(s) for s in segments),
            final_g=g[:, -1].tolist(),
            final_gstar=gs[:, -1].tolist(),
            curve_g=np.nanmean(g, axis=0).tolist(),
            curve_gstar=np.nanmean(gs, axis=0).tolist(),
        )


def _plural(n: int) -> str:
    return f"{n} segment" if n == 1 else f"{n} segments"


def _gens(value: int | None) -> str:
    return NOT_REACHED if value is None else str(value)


def _num(value: float, digits: int) -> str:
    return "" if math.isnan(value) else f"{value:.{digits}f}"


def _interval_md(mean: float, low: float, high: float) -> str:
    if math.isnan(mean):
        return _NONE_MD
    if math.isnan(low):
        return f"{mean:.2f} (one run)"
    return f"{mean:.2f} [{low:.2f}, {high:.2f}]"


def _p_md(p: float) -> str:
    if math.isnan(p):
        return _NONE_MD
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


CSV_COLUMNS = (
    "damage",
    "segments",
    "runs_g",
    "runs_gstar",
    "g_final_mean",
    "g_final_low",
    "g_final_high",
    "gstar_final_mean",
    "gstar_final_low",
    "gstar_final_high",
    "g_generations_to_recovery",
    "gstar_generations_to_recovery",
    "mann_whitney_p",
    "paper_g_final",
    "paper_gstar_final",
    "paper_g_generations_to_recovery",
    "paper_gstar_generations_to_recovery",
)

MARKDOWN_HEADER = (
    "Damage",
    "Segments",
    "G final Fd/Fh [95% CI]",
    "G* final Fd/Fh [95% CI]",
    "G gens to 1.0",
    "G* gens to 1.0",
    "Mann-Whitney p",
    "Paper G final",
    "Paper G* final",
    "Paper G gens",
    "Paper G* gens",
)


def recovery_table(
    rows: Iterable[RecoveryRow],
    level: float = 0.95,
    threshold: float = 1.0,
) -> tuple[str, str]:
    """The recovery table as ``(csv_text, markdown_text)``, rows sorted by damage.

    Intervals are Student-t intervals on the mean final Fd/Fh (:func:`mean_ci`);
    "gens to 1.0" is :func:`generations_to_recovery` of the mean curve, or
    ``"not reached"``; the p-value is the two-sided Mann-Whitney U test of the final
    Fd/Fh of G against G* (:func:`mann_whitney`; blank when an arm has no runs).
    The paper's columns come from :data:`PAPER_RECOVERY` and are blank (CSV) or
    "—" (Markdown) for a damage level the paper does not report. CSV numbers have
    four decimals; intervals of a single run are blank.
    """
    ordered = sorted(rows, key=lambda r: (r.damage, r.segments))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    md = [
        "| " + " | ".join(MARKDOWN_HEADER) + " |",
        "|" + "|".join("---" for _ in MARKDOWN_HEADER) + "|",
    ]
    for row in ordered:
        g = mean_ci(row.final_g, level)
        gs = mean_ci(row.final_gstar, level)
        rec_g = generations_to_recovery(row.curve_g, threshold)
        rec_gs = generations_to_recovery(row.curve_gstar, threshold)
        finite_g = np.asarray(row.final_g, dtype=np.float64)
        finite_gs = np.asarray(row.final_gstar, dtype=np.float64)
        finite_g = finite_g[np.isfinite(finite_g)]
        finite_gs = finite_gs[np.isfinite(finite_gs)]
        p = mann_whitney(finite_g, finite_gs) if finite_g.size and finite_gs.size else math.nan
        paper = PAPER_RECOVERY.get(row.damage)
        segs = " ".join(str(s) for s in row.segments)
        writer.writerow(
            [
                row.damage,
                segs,
                finite_g.size,
                finite_gs.size,
                *(_num(v, 4) for v in g),
                *(_num(v, 4) for v in gs),
                _gens(rec_g),
                _gens(rec_gs),
                "" if math.isnan(p) else f"{p:.4g}",
                *(
                    ("", "", "", "")
                    if paper is None
                    else (
                        f"{paper['G'].final:.2f}",
                        f"{paper['G*'].final:.2f}",
                        _gens(paper["G"].generations),
                        _gens(paper["G*"].generations),
                    )
                ),
            ]
        )
        cells = [
            _plural(row.damage),
            segs or _NONE_MD,
            _interval_md(*g),
            _interval_md(*gs),
            _gens(rec_g),
            _gens(rec_gs),
            _p_md(p),
            *(
                (_NONE_MD,) * 4
                if paper is None
                else (
                    f"{paper['G'].final:.2f}",
                    f"{paper['G*'].final:.2f}",
                    _gens(paper["G"].generations),
                    _gens(paper["G*"].generations),
                )
            ),
        ]
        md.append("| " + " | ".join(cells) + " |")
    return out.getvalue(), "\n".join(md) + "\n"
