"""The two contrasts that isolate the grammar (docs/replication.md, "Two contrasts that
isolate the grammar"), beside the paper's protocol.

    snakegp adapt --from runs/paper/healthy --config experiments/contrast-no-champions.yaml \\
        --out runs/contrast-no-champions
    snakegp adapt --from runs/paper/healthy --config experiments/contrast-mutation-only.yaml \\
        --out runs/contrast-mutation-only
    python benchmarks/contrasts.py runs/contrast-*/summary.json \\
        --decisive docs/replication/paper/adapt/summary.json \\
        --json docs/replication/contrasts/contrasts.json

Per contrast (named by its config's ``name``) and damage level (1 and 4), and for the
decisive run's paper protocol at the same level: each arm's final Fd/Fh (mean, 95%
bootstrap interval from the summary) and area under the curve (mean, 95% t interval);
G* against G over the paired runs (:func:`snakebot.analysis.stats.paired_comparison`:
Wilcoxon and Mann-Whitney p, A12, the MDD at power 0.8); and the mechanism diagnostics
that say whether the grammar did the work: the mean log-likelihood ratio of G* over G
of the choices made at generation 0 and in mutation, who made generation 0's best
(drawn from the grammar or a champion), and the share of the final bests' ancestry
drawn from the grammar. Every test of a contrast is exploratory (a departure from the
paper); the raw p-values are given here, and benchmarks/comparisons.py corrects them
with every other exploratory test, as one family.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from snakebot.analysis.stats import mean_ci, paired_comparison
from snakebot.report.adapt import summary_arm_runs

LEVELS = (1, 4)
RUNS = 20
ARMS = ("G", "G*")
MEASURES = ("final", "auc")
PAPER = "paper protocol"


def mechanism(summary: dict[str, Any], damage: int, arm: str) -> dict[str, Any]:
    """The diagnostics of ``arm`` at ``damage`` that say whether the grammar did the work."""
    m = summary["mechanism"][str(damage)][arm]
    return {
        "log_likelihood_ratio_init": m["likelihood"]["init"]["mean"],
        "log_likelihood_ratio_mutation": m["likelihood"]["mutation"]["mean"],
        "generation0_best_made_by": m["generation0"]["best_made_by"],
        "ancestry_share_from_grammar": m["ancestry"]["mean_share"].get("init", 0.0),
    }


def level_result(summary: dict[str, Any], damage: int) -> dict[str, Any]:
    """Both arms, their paired tests and their diagnostics at ``damage``."""
    values = {arm: summary_arm_runs(summary, damage, arm) for arm in ARMS}
    for arm, v in values.items():
        if len(v["final"]) != RUNS:
            raise SystemExit(
                f"{arm} at damage {damage}: {len(v['final'])} finished runs, not {RUNS}"
            )
    (level,) = [lv for lv in summary["levels"] if lv["damage"] == damage]
    out: dict[str, Any] = {"arms": {}}
    for arm in ARMS:
        auc_mean, auc_low, auc_high = mean_ci(values[arm]["auc"])
        out["arms"][arm] = {
            "final_mean": level["arms"][arm]["final_mean"],
            "final_ci95": level["arms"][arm]["final_ci95"],
            "auc_mean": auc_mean,
            "auc_ci95": [auc_low, auc_high],
            "mechanism": mechanism(summary, damage, arm),
        }
    for measure in MEASURES:
        out[f"G* - G, {measure}"] = {
            "a": "G*",
            "b": "G",
            **paired_comparison(values["G*"][measure], values["G"][measure]),
        }
    return out


def contrast_name(summary_path: Path) -> str:
    """The contrast's name, from the config.yaml beside its summary.json."""
    return str(yaml.safe_load((summary_path.parent / "config.yaml").read_text())["name"])


def table(results: dict[str, dict[str, Any]]) -> str:
    """The markdown table of docs/replication.md: one row per contrast and level."""
    lines = [
        "| protocol | damage | G final [95% CI] | G* final | G* - G final: mean, p, A12 "
        "| G AUC | G* AUC | G* - G AUC: mean, p | MDD final | G* LLR init, mutation "
        "| gen-0 best from the grammar, G / G* | ancestry from the grammar, G / G* |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, levels in results.items():
        for damage, lv in levels.items():
            g, gs = lv["arms"]["G"], lv["arms"]["G*"]
            final, auc = lv["G* - G, final"], lv["G* - G, auc"]

            made = [a["mechanism"]["generation0_best_made_by"].get("init", 0) for a in (g, gs)]
            share = [a["mechanism"]["ancestry_share_from_grammar"] for a in (g, gs)]
            m = gs["mechanism"]
            lines.append(
                f"| {name} | {damage} "
                f"| {g['final_mean']:.3f} [{g['final_ci95'][0]:.3f}, {g['final_ci95'][1]:.3f}] "
                f"| {gs['final_mean']:.3f} [{gs['final_ci95'][0]:.3f}, {gs['final_ci95'][1]:.3f}] "
                f"| {final['mean_difference']:+.3f}, {final['wilcoxon_p']:.2g}, {final['a12']:.2f} "
                f"| {g['auc_mean']:.3f} | {gs['auc_mean']:.3f} "
                f"| {auc['mean_difference']:+.3f}, {auc['wilcoxon_p']:.2g} "
                f"| {final['mdd_power_0.8']:.3f} "
                f"| {m['log_likelihood_ratio_init']:.2f}, {m['log_likelihood_ratio_mutation']:.2f} "
                f"| {made[0]} / {made[1]} of {final['pairs']} | {share[0]:.2f} / {share[1]:.2f} |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summaries", type=Path, nargs="+", help="each contrast's summary.json")
    parser.add_argument(
        "--decisive", type=Path, required=True, help="the decisive run's adapt summary.json"
    )
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    decisive = json.loads(args.decisive.read_text())
    results: dict[str, dict[str, Any]] = {
        PAPER: {str(d): level_result(decisive, d) for d in LEVELS}
    }
    for path in args.summaries:
        summary = json.loads(path.read_text())
        results[contrast_name(path)] = {str(d): level_result(summary, d) for d in LEVELS}
    print(table(results))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps({"decisive": str(args.decisive), "results": results}, indent=1) + "\n"
        )


if __name__ == "__main__":
    main()
