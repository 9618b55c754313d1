"""The report of an adaptation sweep, rebuilt from its store alone.

Per damage level and arm, from every finished run's Fd/Fh curve (the best
fitness of each generation on the damaged body over Fh, the best healthy
fitness):

- the mean curve with a 95% percentile-bootstrap band (a band of means of
  ratios >= 0, so never below 0), and n;
- generations to reach 100% and 90% of Fh, per run; a run that never gets there
  is censored at the last generation, not dropped: the median is over all runs
  (None when at least half never get there) with the share that got there;
- the final Fd/Fh and the area under the recovery curve (its mean over the
  generations), each compared G* against G with the two-sided Mann-Whitney U
  test and Vargha and Delaney's A12 (the probability that a G* run beats a G
  run; 0.5 is no effect), and, since run k of both arms shares its random
  streams and its champions, paired: the Wilcoxon signed-rank test on the run pairs
  and the minimal detectable difference of a paired test (80% power, alpha
  0.05) for 4, 10, 20 and 40 pairs from the SD of the measured pair
  differences (:func:`snakebot.analysis.stats.minimal_detectable_difference`);
- the mechanism diagnostics of :mod:`snakebot.report.mechanism` (how the
  grammar was used, where the final bests came from);
- the paper's numbers beside ours, and one plain sentence per damage level.

The paper's comparison is G* against G. A sweep with an arm beyond the paper's
(G*+, G* learned online: :mod:`snakebot.grammar.online`, or any other of
:data:`~snakebot.experiments.adapt.ARM_KINDS`) shows it in every curve and
per-arm row, and compares it to G* and to G apart, as an extension
(:class:`ArmComparison`, :func:`extension_table`): the same unpaired and paired
tests, run k of it sharing its random streams with run k of the others. How far a grammar
learned online drifted is in the mechanism diagnostics (:func:`drift_table`).

Writes summary.json, recovery.md, recovery.csv and Fig. 8.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

import numpy as np

from snakebot.analysis.stats import (
    bootstrap_ci,
    carry_forward,
    censored_median,
    curve_band,
    first_reaching,
    mann_whitney,
    minimal_detectable_difference,
    pair_differences_sd,
    vargha_delaney_a12,
    wilcoxon_signed_rank,
)
from snakebot.config import ARMS
from snakebot.experiments.adapt import ARM_KINDS
from snakebot.migrations import fd_fh
from snakebot.records import RunRecord
from snakebot.report.mechanism import drift_table, mechanism, mechanism_table
from snakebot.report.tables import Column, Table, to_csv, to_markdown
from snakebot.store.directory import ExperimentDir

#: The paper's comparison: G* against G (every other arm is an extension).
PAPER_ARMS = ("G", "G*")
#: What an arm beyond the paper's is compared to, in this order.
EXTENSION_AGAINST = ("G*", "G")
#: Seeds of the bootstrap: a report is the same bytes every time it is built.
BOOTSTRAP_SEED = 20070
RESAMPLES = 2000
#: Pairs per level for which the minimal detectable difference is given.
MDD_PAIRS = (4, 10, 20, 40)
MDD_ALPHA, MDD_POWER = 0.05, 0.8


class PaperRecovery(NamedTuple):
    """What the paper reports for one arm at one damage level."""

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
class ArmStats:
    """One arm at one damage level (summary.json's ``levels[i].arms[arm]``; a summary
    written before store schema 3 names the arm ``grammar`` there)."""

    arm: str
    runs: int
    curve_mean: list[float]
    curve_low: list[float]
    curve_high: list[float]
    final: list[float]  # per run
    final_mean: float
    final_ci95: tuple[float, float]
    auc: list[float]  # per run: mean Fd/Fh over the generations
    auc_mean: float
    reach_100: list[int | None]  # per run: first generation with Fd/Fh >= 1 (None: never)
    reach_90: list[int | None]
    median_reach_100: float | None
    median_reach_90: float | None

    @property
    def share_reach_100(self) -> float:
        """The share of runs that recovered Fh (Fd/Fh >= 1) at some generation."""
        return sum(t is not None for t in self.reach_100) / self.runs

    @property
    def share_reach_90(self) -> float:
        """The share of runs that reached 90% of Fh at some generation."""
        return sum(t is not None for t in self.reach_90) / self.runs


@dataclass(frozen=True)
class PairedStats:
    """G* against G run by run: run k of both arms shares its random streams and its
    champions."""

    pairs: int  # runs finished in both arms
    mean_diff_final: float  # mean of G* - G over the pairs
    mean_diff_auc: float
    p_final: float  # two-sided Wilcoxon signed-rank
    p_auc: float
    sd_diff_final: float  # sample SD of the pair differences (NaN below 2 pairs)
    sd_diff_auc: float
    mdd_final: dict[int, float]  # pairs -> minimal detectable mean difference
    mdd_auc: dict[int, float]

    def phrase(self) -> str:
        """The paired comparison in words: the pairs, Wilcoxon's p, the mean difference of the
        final Fd/Fh and the difference 20 pairs could detect."""
        if not self.pairs:
            return "no pairs"
        mdd = self.mdd_final.get(20, math.nan)
        detectable = "-" if math.isnan(mdd) else f"{mdd:.3f}"
        return (
            f"{self.pairs} pairs: Wilcoxon p = {self.p_final:.2g}, mean difference "
            f"{self.mean_diff_final:+.3f}, detectable with 20 pairs: {detectable}"
        )


def paired_stats(
    g: dict[int, tuple[float, float]], gs: dict[int, tuple[float, float]]
) -> PairedStats:
    """``g`` and ``gs``: run index -> (final Fd/Fh, AUC) of each arm's finished runs."""
    common = sorted(set(g) & set(gs))
    out: dict[str, Any] = {"pairs": len(common)}
    for j, what in enumerate(("final", "auc")):
        a = np.array([gs[k][j] for k in common])
        b = np.array([g[k][j] for k in common])
        sd = pair_differences_sd(a, b)
        out[f"mean_diff_{what}"] = float((a - b).mean()) if common else math.nan
        out[f"p_{what}"] = wilcoxon_signed_rank(a, b) if common else math.nan
        out[f"sd_diff_{what}"] = sd
        out[f"mdd_{what}"] = {
            n: minimal_detectable_difference(sd, n, MDD_ALPHA, MDD_POWER) for n in MDD_PAIRS
        }
    return PairedStats(**out)


@dataclass(frozen=True)
class ArmComparison:
    """Beyond the paper: one arm against another at one damage level (``arm`` over
    ``against``: A12 is the probability that an ``arm`` run beats an ``against`` run;
    the paired differences are ``arm`` - ``against``; a summary written before store
    schema 3 names ``arm`` ``grammar``)."""

    arm: str
    against: str
    p_final: float  # two-sided Mann-Whitney U
    a12_final: float
    p_auc: float
    a12_auc: float
    paired: PairedStats

    def sentence(self, arms: dict[str, ArmStats]) -> str:
        """The comparison in one sentence: both arms' final Fd/Fh, Mann-Whitney's p, A12 and
        the paired test."""
        a, b = arms[self.arm], arms[self.against]
        return (
            f"{self.arm} against {self.against}: {a.final_mean:.2f} against "
            f"{b.final_mean:.2f} of Fh (Mann-Whitney p = {self.p_final:.2g}, A12 = "
            f"{self.a12_final:.2f}; {self.paired.phrase()})"
        )


@dataclass(frozen=True)
class LevelStats:
    """One damage level: every arm's statistics; the paper's comparison of G* against G
    (NaN, and no pairs, when the sweep lacks one of them); the extension's
    comparisons of every other arm against G* and G (:func:`extension_pairs`, those
    the sweep has)."""

    damage: int
    segments: tuple[int, ...]
    last_generation: int  # the last generation index of the curves
    arms: dict[str, ArmStats]
    p_final: float
    a12_final: float  # A12 of G* over G
    p_auc: float
    a12_auc: float
    paired: PairedStats
    extension: list[ArmComparison] = field(default_factory=list)

    @property
    def has_paper_arms(self) -> bool:
        """Whether the sweep has both of the paper's arms, G and G*, at this level."""
        return all(arm in self.arms for arm in PAPER_ARMS)

    def sentence(self) -> str:
        """The level's result in one sentence: G* against G with their statistics and the
        paper's numbers (or, without both arms, what each arm recovered to)."""
        if not self.has_paper_arms:
            present = ", ".join(
                f"{arm} recovered to {a.final_mean:.2f} of Fh (n = {a.runs})"
                for arm, a in self.arms.items()
            )
            return (
                f"{_damaged(self.damage)}: {present} after {self.last_generation} "
                "generations; the sweep has not both of the paper's G and G*."
            )
        g, gs = self.arms["G"], self.arms["G*"]
        paper = PAPER_RECOVERY.get(self.damage)
        said = (
            f"; the paper reports {paper['G*'].final:.2f} and {paper['G'].final:.2f}"
            if paper
            else "; the paper reports no such damage level"
        )
        return (
            f"{_damaged(self.damage)}: G* recovered to {gs.final_mean:.2f} of Fh against "
            f"{g.final_mean:.2f} for G after {self.last_generation} generations (n = {gs.runs} and "
            f"{g.runs}; Mann-Whitney p = {self.p_final:.2g}, A12 = {self.a12_final:.2f}; "
            f"{self.paired.phrase()}){said}."
        )

    def extension_sentence(self) -> str | None:
        """Beyond the paper: the other arms against G* and G, in one sentence (None
        without such an arm)."""
        if not self.extension:
            return None
        parts = "; ".join(c.sentence(self.arms) for c in self.extension)
        return f"{_damaged(self.damage)}, beyond the paper: {parts}."


def arm_stats(arm: str, curves: np.ndarray, rng: np.random.Generator) -> ArmStats:
    """The statistics of one arm from its runs' Fd/Fh curves (one row a run): the mean
    curve with its bootstrap band, the final Fd/Fh with a 95% interval, the area under
    the curve and when each run reached 90% and 100% of Fh."""
    mean, low, high = curve_band(curves, method="bootstrap", rng=rng)
    final = curves[:, -1]
    final_mean, final_low, final_high = bootstrap_ci(final, rng, resamples=RESAMPLES)
    auc = curves.mean(axis=1)
    reach_100 = [first_reaching(c, 1.0) for c in curves]
    reach_90 = [first_reaching(c, 0.9) for c in curves]
    return ArmStats(
        arm,
        int(curves.shape[0]),
        mean.tolist(),
        low.tolist(),
        high.tolist(),
        final.tolist(),
        final_mean,
        (final_low, final_high),
        auc.tolist(),
        float(auc.mean()),
        reach_100,
        reach_90,
        censored_median(reach_100),
        censored_median(reach_90),
    )


def level_stats(
    damage: int,
    segments: tuple[int, ...],
    curves: dict[str, dict[int, list[float]]],
    arms: tuple[str, ...] = PAPER_ARMS,
) -> LevelStats | None:
    """The statistics of one damage level from each arm's curves keyed by run index
    (the pairs); None until every arm of the sweep (``arms``) has a finished run."""
    present: list[str] = [arm for arm in ARMS if arm in arms]
    if not present or any(not curves.get(arm) for arm in present):
        return None
    order = {arm: sorted(curves[arm]) for arm in present}
    arrays = {arm: carry_forward([curves[arm][k] for k in order[arm]]) for arm in present}
    length = min(a.shape[1] for a in arrays.values())
    arrays = {arm: a[:, :length] for arm, a in arrays.items()}
    streams = _bootstrap_streams(damage, present)
    stats = {arm: arm_stats(arm, arrays[arm], streams[arm]) for arm in present}
    by_run = {
        arm: {k: (stats[arm].final[i], stats[arm].auc[i]) for i, k in enumerate(order[arm])}
        for arm in present
    }
    p_final = a12_final = p_auc = a12_auc = math.nan
    if all(arm in stats for arm in PAPER_ARMS):
        g, gs = stats["G"], stats["G*"]
        p_final, a12_final = mann_whitney(gs.final, g.final), vargha_delaney_a12(gs.final, g.final)
        p_auc, a12_auc = mann_whitney(gs.auc, g.auc), vargha_delaney_a12(gs.auc, g.auc)
    extension = [
        compare_arms(stats[a], stats[b], by_run[a], by_run[b]) for a, b in extension_pairs(present)
    ]
    return LevelStats(
        damage,
        segments,
        length - 1,
        stats,
        p_final,
        a12_final,
        p_auc,
        a12_auc,
        paired_stats(by_run.get("G", {}), by_run.get("G*", {})),
        extension,
    )


def extension_pairs(arms: Sequence[str]) -> list[tuple[str, str]]:
    """The extension's comparisons among ``arms``: (arm, the arm it is compared to),
    every arm beyond the paper's against G* and then G, those of ``arms``."""
    beyond = [arm for arm in arms if arm not in PAPER_ARMS]
    return [(a, b) for a in beyond for b in EXTENSION_AGAINST if b in arms]


def beyond_paper(levels: Sequence[LevelStats]) -> list[str]:
    """The arms of ``levels`` beyond the paper's, in sweep order."""
    present = {arm for lv in levels for arm in lv.arms}
    return [arm for arm in ARMS if arm in present and arm not in PAPER_ARMS]


def arm_label(arm: str) -> str:
    """An arm as the reports name it: ``G*+ (G* learned online)``."""
    kind = ARM_KINDS.get(arm)
    return f"{arm} ({kind.about})" if kind is not None and kind.about else arm


def _bootstrap_streams(damage: int, arms: list[str]) -> dict[str, np.random.Generator]:
    """The bootstrap stream of each arm: the paper's two arms draw one after the other
    from the level's stream (G first), as they always have; any other arm from a
    stream of its own, so that its band does not depend on which arms the sweep has."""
    level = np.random.default_rng(np.random.SeedSequence(BOOTSTRAP_SEED, spawn_key=(damage,)))
    return {
        arm: level
        if arm in PAPER_ARMS
        else np.random.default_rng(
            np.random.SeedSequence(BOOTSTRAP_SEED, spawn_key=(damage, ARMS.index(arm)))  # type: ignore[arg-type]
        )
        for arm in arms
    }


def compare_arms(
    a: ArmStats,
    b: ArmStats,
    a_runs: dict[int, tuple[float, float]],
    b_runs: dict[int, tuple[float, float]],
) -> ArmComparison:
    """Arm ``a`` against arm ``b`` (beyond the paper): unpaired and, over the runs k
    both finished (they share their random streams), paired."""
    return ArmComparison(
        a.arm,
        b.arm,
        mann_whitney(a.final, b.final),
        vargha_delaney_a12(a.final, b.final),
        mann_whitney(a.auc, b.auc),
        vargha_delaney_a12(a.auc, b.auc),
        paired_stats(b_runs, a_runs),
    )


def run_index(run: RunRecord) -> int:
    """The index k that pairs run k of the G arm with run k of the G* arm (the last
    entry of its spawn key: both arms' runs k share their random streams)."""
    spawn_key = run.spec.get("spawn_key") or [run.ordinal]
    return int(spawn_key[-1])


class SweepStats(NamedTuple):
    """Fh and the statistics of every damage level with finished runs of every arm."""

    fh: float
    levels: list[LevelStats]


def sweep_stats(exp: ExperimentDir) -> SweepStats:
    """Fh and the statistics of every damage level with finished runs of every arm: one
    pass over the store with its 2,000-resample bootstraps, so a command makes it once
    and passes it to what reports it (:func:`build_adapt_report`, the HTML page, the
    console's tables)."""
    fh = float(exp.store.meta("fh") or "nan")
    damage = {int(k): tuple(v) for k, v in json.loads(exp.store.meta("damage") or "{}").items()}
    curves: dict[int, dict[str, dict[int, list[float]]]] = {}
    for run in exp.store.finished_runs():
        series = [fd_fh(g.extra, g.best, fh) for g in exp.store.generations(run.key)]
        arm = curves.setdefault(len(run.damaged), {}).setdefault(run.arm, {})
        arm[run_index(run)] = series
    arms = tuple(exp.config().adaptation.arms)
    levels = []
    for level, segments in sorted(damage.items()):
        stats = level_stats(level, segments, curves.get(level, {}), arms)
        if stats is not None:
            levels.append(stats)
    return SweepStats(fh, levels)


def recovery_table(levels: list[LevelStats], fh: float) -> Table:
    """One row per damage level, G and G* side by side, the paper's numbers last (the
    levels of a sweep with both of them)."""
    table = Table(
        f"Recovery Fd/Fh (Fh = {fh:.2f}): ours beside the paper's",
        [
            Column("damage", "damage"),
            Column("segments", "segments"),
            Column("n G / G*", "runs"),
            Column("G final [95% CI]", "g_final"),
            Column("G* final [95% CI]", "gstar_final"),
            Column("G AUC", "g_auc"),
            Column("G* AUC", "gstar_auc"),
            Column("G gens to 100% (reached)", "g_reach_100"),
            Column("G* gens to 100% (reached)", "gstar_reach_100"),
            Column("p final", "p_final", 3),
            Column("A12 final", "a12_final"),
            Column("paper G final", "paper_g_final"),
            Column("paper G* final", "paper_gstar_final"),
            Column("paper G gens", "paper_g_gens"),
            Column("paper G* gens", "paper_gstar_gens"),
        ],
    )
    for lv in paper_levels(levels):
        g, gs = lv.arms["G"], lv.arms["G*"]
        paper = PAPER_RECOVERY.get(lv.damage, {})
        table.add(
            lv.damage,
            " ".join(map(str, lv.segments)) or "none",
            f"{g.runs} / {gs.runs}",
            _interval(g),
            _interval(gs),
            g.auc_mean,
            gs.auc_mean,
            _reach(g.median_reach_100, g.share_reach_100),
            _reach(gs.median_reach_100, gs.share_reach_100),
            lv.p_final,
            lv.a12_final,
            paper["G"].final if paper else None,
            paper["G*"].final if paper else None,
            _paper_gens(paper.get("G")),
            _paper_gens(paper.get("G*")),
        )
    table.notes = [lv.sentence() for lv in levels]
    return table


def paper_levels(levels: list[LevelStats]) -> list[LevelStats]:
    """The levels that have the paper's comparison (G and G*)."""
    return [lv for lv in levels if lv.has_paper_arms]


def paired_table(levels: list[LevelStats]) -> Table:
    """G* against G per damage level: paired (Wilcoxon signed-rank on the run pairs) and
    unpaired (Mann-Whitney U, A12), and what a paired test could detect."""
    mdd = [Column(f"MDD final, {n} pairs", f"mdd_final_{n}", 3) for n in MDD_PAIRS]
    table = Table(
        "G* against G: paired and unpaired tests, and the power of a paired test",
        [
            Column("damage", "damage"),
            Column("pairs", "pairs"),
            Column("final G* - G (mean)", "mean_diff_final", 3),
            Column("Wilcoxon p final", "wilcoxon_p_final", 3),
            Column("Mann-Whitney p final", "mann_whitney_p_final", 3),
            Column("A12 final", "a12_final"),
            Column("AUC G* - G (mean)", "mean_diff_auc", 3),
            Column("Wilcoxon p AUC", "wilcoxon_p_auc", 3),
            Column("Mann-Whitney p AUC", "mann_whitney_p_auc", 3),
            Column("A12 AUC", "a12_auc"),
            Column("SD of pair differences (final)", "sd_diff_final", 3),
            *mdd,
        ],
    )
    for lv in paper_levels(levels):
        pr = lv.paired
        table.add(
            lv.damage,
            pr.pairs,
            pr.mean_diff_final,
            pr.p_final,
            lv.p_final,
            lv.a12_final,
            pr.mean_diff_auc,
            pr.p_auc,
            lv.p_auc,
            lv.a12_auc,
            pr.sd_diff_final,
            *(pr.mdd_final[n] for n in MDD_PAIRS),
        )
    table.notes = [
        "Run k of G and run k of G* share their random streams and champions: a pair. MDD: the "
        f"smallest true mean difference of final Fd/Fh a two-sided paired t test at alpha "
        f"{MDD_ALPHA:g} detects with {MDD_POWER:.0%} power from that many pairs, taking the "
        "SD of the measured pair differences as the true one (noncentral t); the Wilcoxon "
        "test needs about 5% more pairs for normal differences and cannot reach p < 0.05 "
        "below 6 pairs (its smallest two-sided p is 2 / 2^n)."
    ]
    return table


def extension_table(levels: list[LevelStats]) -> Table | None:
    """Beyond the paper: every other arm (G*+, G* learned online) against G* and against
    G, per damage level, with the tests of the paper's comparison (None without one)."""
    beyond = beyond_paper(levels)
    names = ", ".join(arm_label(arm) for arm in beyond)
    table = Table(
        f"Beyond the paper: {names} against G* and G",
        [
            Column("damage", "damage"),
            Column("comparison", "comparison"),
            Column("n", "runs"),
            Column("final [95% CI]", "final"),
            Column("other's final [95% CI]", "other_final"),
            Column("AUC", "auc"),
            Column("other's AUC", "other_auc"),
            Column("gens to 100% (reached)", "reach_100"),
            Column("Mann-Whitney p final", "mann_whitney_p_final", 3),
            Column("A12 final", "a12_final"),
            Column("Mann-Whitney p AUC", "mann_whitney_p_auc", 3),
            Column("A12 AUC", "a12_auc"),
            Column("pairs", "pairs"),
            Column("final difference (mean)", "mean_diff_final", 3),
            Column("Wilcoxon p final", "wilcoxon_p_final", 3),
            Column("AUC difference (mean)", "mean_diff_auc", 3),
            Column("Wilcoxon p AUC", "wilcoxon_p_auc", 3),
        ],
    )
    for lv in levels:
        for arm in (a for a in beyond if a in lv.arms):
            ours = lv.arms[arm]
            final, reach = _interval(ours), _reach(ours.median_reach_100, ours.share_reach_100)
            comparisons = [c for c in lv.extension if c.arm == arm]
            if not comparisons:
                table.add(
                    lv.damage,
                    f"{arm} alone",
                    f"{ours.runs}",
                    final,
                    None,
                    ours.auc_mean,
                    None,
                    reach,
                    *([None] * 9),
                )
            for c in comparisons:
                other, pr = lv.arms[c.against], c.paired
                table.add(
                    lv.damage,
                    f"{c.arm} vs {c.against}",
                    f"{ours.runs} / {other.runs}",
                    final,
                    _interval(other),
                    ours.auc_mean,
                    other.auc_mean,
                    reach,
                    c.p_final,
                    c.a12_final,
                    c.p_auc,
                    c.a12_auc,
                    pr.pairs,
                    pr.mean_diff_final,
                    pr.p_final,
                    pr.mean_diff_auc,
                    pr.p_auc,
                )
    if not table.rows:
        return None
    table.notes = [
        "An extension, not the paper's comparison (docs/replication.md). A12: the "
        "probability that a run of the arm beats a run of the other arm; differences are "
        "the arm minus the other, over the pairs (run k of every arm shares its random "
        "streams)."
    ]
    notes = [lv.extension_sentence() for lv in levels]
    table.notes += [n for n in notes if n]
    return table


def extension_tables(
    levels: list[LevelStats], diagnostics: dict[int, dict[str, dict[str, Any]]]
) -> list[Table]:
    """The tables beyond the paper (the other arms against G* and G; how far a grammar
    learned online drifted), if any."""
    return [t for t in (extension_table(levels), drift_table(diagnostics)) if t is not None]


def recovery_rows(levels: list[LevelStats]) -> Table:
    """Tidy: one row per damage level and arm, every number in a column of its own
    (empty where there is none), for recovery.csv."""
    table = Table(
        "recovery",
        [
            Column("damage", "damage"),
            Column("segments", "segments"),
            Column("arm", "arm"),
            Column("runs", "runs"),
            Column("final mean", "final_mean"),
            Column("final low", "final_low"),
            Column("final high", "final_high"),
            Column("AUC mean", "auc_mean"),
            Column("median generations to 100%", "median_generations_to_100"),
            Column("share reaching 100%", "share_reaching_100"),
            Column("median generations to 90%", "median_generations_to_90"),
            Column("share reaching 90%", "share_reaching_90"),
            Column("p final (G* vs G)", "mann_whitney_p_final"),
            Column("A12 final (G* vs G)", "a12_final"),
            Column("p AUC (G* vs G)", "mann_whitney_p_auc"),
            Column("A12 AUC", "a12_auc"),
            Column("pairs", "pairs"),
            Column("Wilcoxon p final (G* vs G)", "wilcoxon_p_final"),
            Column("Wilcoxon p AUC (G* vs G)", "wilcoxon_p_auc"),
            Column("mean pair difference final", "mean_diff_final"),
            Column("SD of pair differences final", "sd_diff_final"),
            *(Column(f"MDD final {n} pairs", f"mdd_final_{n}") for n in MDD_PAIRS),
            *(Column(f"MDD AUC {n} pairs", f"mdd_auc_{n}") for n in MDD_PAIRS),
            Column("paper final", "paper_final"),
            Column("paper generations to 100%", "paper_generations_to_100"),
        ],
    )
    for lv in levels:
        for arm, a in lv.arms.items():
            paper = PAPER_RECOVERY.get(lv.damage, {}).get(arm)
            table.add(
                lv.damage,
                ";".join(map(str, lv.segments)),
                arm,
                a.runs,
                a.final_mean,
                *a.final_ci95,
                a.auc_mean,
                a.median_reach_100,
                a.share_reach_100,
                a.median_reach_90,
                a.share_reach_90,
                lv.p_final,
                lv.a12_final,
                lv.p_auc,
                lv.a12_auc,
                lv.paired.pairs,
                lv.paired.p_final,
                lv.paired.p_auc,
                lv.paired.mean_diff_final,
                lv.paired.sd_diff_final,
                *(lv.paired.mdd_final[n] for n in MDD_PAIRS),
                *(lv.paired.mdd_auc[n] for n in MDD_PAIRS),
                paper.final if paper else None,
                paper.generations if paper else None,
            )
    return table


def build_adapt_report(exp: ExperimentDir, stats: SweepStats | None = None) -> dict[str, Any]:
    """summary.json, the recovery table (CSV, Markdown) and Fig. 8, from the store;
    ``stats``: its :func:`sweep_stats` when the caller has them (else made here)."""
    from snakebot.analysis.figures import Panel, adaptation_figure

    fh, levels = stats if stats is not None else sweep_stats(exp)
    diagnostics = mechanism(exp)
    figures: list[str] = []
    tables: list[str] = []
    if levels:
        panels = [
            Panel(
                label=_plural(lv.damage) if lv.damage else "no damage (the control)",
                generations=np.arange(lv.last_generation + 1),
                arms={arm: _curves(exp, lv.damage, arm, lv.last_generation + 1) for arm in lv.arms},
            )
            for lv in levels
        ]
        figures = [
            exp.relative(p) for p in adaptation_figure(panels, exp.path / "figures" / "adaptation")
        ]
        more = [
            paired_table(levels),
            *extension_tables(levels, diagnostics),
            mechanism_table(diagnostics),
        ]
        text = to_markdown(recovery_table(levels, fh))
        text += "".join(f"\n## {t.title}\n\n{to_markdown(t)}" for t in more)
        exp.write_text("recovery.md", banner(exp) + text)
        exp.write_text("recovery.csv", to_csv(recovery_rows(levels)))
        tables = ["recovery.csv", "recovery.md"]
    requested, simulated = exp.store.counts()
    summary = {
        "kind": "adapt",
        "purpose": exp.config().purpose,
        "fh": fh,
        "healthy": exp.store.meta("healthy"),
        "levels": [_level_json(lv) for lv in levels],
        "mechanism": _finite({str(k): v for k, v in diagnostics.items()}),
        "figures": figures,
        "tables": tables,
        "evaluations_requested": requested,
        "evaluations_simulated": simulated,
    }
    exp.write_summary(summary)
    return summary


def banner(exp: ExperimentDir) -> str:
    """The warning every report of a test-sized experiment opens with (else empty)."""
    if exp.config().purpose == "results":
        return ""
    return (
        "> **Not results.** This experiment's config says `purpose: test` (shortened trials, "
        "tiny populations): its numbers only show that the pipeline runs.\n\n"
    )


def _curves(exp: ExperimentDir, damage: int, arm: str, length: int) -> np.ndarray:
    fh = float(exp.store.meta("fh") or "nan")
    runs = [
        [fd_fh(g.extra, g.best, fh) for g in exp.store.generations(run.key)]
        for run in exp.store.finished_runs()
        if len(run.damaged) == damage and run.arm == arm
    ]
    return carry_forward(runs, length)


def _level_json(lv: LevelStats) -> dict[str, Any]:
    out = asdict(lv)
    out["segments"] = list(lv.segments)
    for key in ("mdd_final", "mdd_auc"):
        out["paired"][key] = {str(n): v for n, v in out["paired"][key].items()}
    out["sentence"] = lv.sentence()
    for comparison in out["extension"]:
        for key in ("mdd_final", "mdd_auc"):
            comparison["paired"][key] = {str(n): v for n, v in comparison["paired"][key].items()}
    if out["extension"]:
        out["extension_sentence"] = lv.extension_sentence()
    else:
        del out["extension"]  # a sweep of the paper's arms: its summary as it always was
    for arm, a in lv.arms.items():
        out["arms"][arm]["share_reach_100"] = a.share_reach_100
        out["arms"][arm]["share_reach_90"] = a.share_reach_90
        out["arms"][arm]["final_ci95"] = list(a.final_ci95)
        paper = PAPER_RECOVERY.get(lv.damage, {}).get(arm)
        out["arms"][arm]["paper"] = paper._asdict() if paper else None
    return _finite(out)


def _finite(value: Any) -> Any:
    """NaN as null: JSON has no NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _interval(a: ArmStats) -> str:
    low, high = a.final_ci95
    if math.isnan(low):
        return f"{a.final_mean:.2f} (n = 1)"
    return f"{a.final_mean:.2f} [{low:.2f}, {high:.2f}]"


def _reach(median: float | None, share: float) -> str:
    text = "not reached" if median is None else f"{median:g}"
    return f"{text} ({share:.0%})"


def _paper_gens(paper: PaperRecovery | None) -> str | None:
    if paper is None:
        return None
    return "not reached" if paper.generations is None else str(paper.generations)


def _plural(n: int) -> str:
    return f"{n} segment" if n == 1 else f"{n} segments"


def _damaged(n: int) -> str:
    # Level 0 is the control: the healthy body evolved on for as long as the damaged ones.
    return "No segment damaged (the control)" if n == 0 else f"{_plural(n)} damaged"


def summary_arm_runs(summary: dict[str, Any], damage: int, arm: str) -> dict[str, list[float]]:
    """From an adapt experiment's summary.json (read as a mapping): the per-run final
    Fd/Fh (``final``) and area under the Fd/Fh curve (``auc``) of ``arm`` at ``damage``,
    in run-index order (run k of every arm of a sweep shares its random streams, so the
    lists of two arms pair by position). A ValueError names the level or arm it lacks.
    A summary of any version: the arms are keyed by name, as they always were."""
    levels = [lv for lv in summary.get("levels", []) if lv.get("damage") == damage]
    if not levels:
        raise ValueError(f"the summary has no damage level {damage}")
    arms = levels[0].get("arms", {})
    if arm not in arms:
        have = ", ".join(arms)
        raise ValueError(f"the summary's damage level {damage} has no arm {arm} (it has {have})")
    return {"final": list(arms[arm]["final"]), "auc": list(arms[arm]["auc"])}
