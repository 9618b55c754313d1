"""G*+ at learning rates that move it (docs/replication.md, "G*+ at rates that move it").

    for f in experiments/online-rate-*.yaml; do
        snakegp adapt --from runs/paper/healthy --config $f --out runs/$(basename $f .yaml)
    done
    python benchmarks/online_rates.py runs/online-rate-*/summary.json \\
        --decisive docs/replication/paper/adapt/summary.json \\
        --json docs/replication/online-rates/online_rates.json

Each sweep is the G*+ arm alone at damage 4 and 8, 20 runs, at one ``online_rate`` and
``online_programs`` (read from the sweep's config.yaml); its run k has the seed of the
decisive run's G and G* run k at that level, so each G*+ run pairs with them. Per sweep
and level: how far G*+'s table drifted from G* (the mean and the largest total
variation distance of a context's distribution, per generation, from the sweep's
mechanism diagnostics), and G*+ against G* and against G on the final Fd/Fh and the
area under the curve (:func:`snakebot.analysis.stats.paired_comparison`). Every test
here is exploratory (beyond the paper): the raw p-values are given here, and
benchmarks/comparisons.py corrects them with every other exploratory test, as one
family.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from snakebot.analysis.stats import mean_ci, paired_comparison
from snakebot.report.adapt import summary_arm_runs

LEVELS = (4, 8)
RUNS = 20
MEASURES = ("final", "auc")


def sweep_settings(summary_path: Path) -> dict[str, Any]:
    """The G*+ settings of the sweep whose summary.json is ``summary_path``."""
    config = yaml.safe_load((summary_path.parent / "config.yaml").read_text())
    adaptation = config["adaptation"]
    return {
        "online_rate": adaptation["online_rate"],
        "online_programs": adaptation["online_programs"],
    }


def drift(summary: dict[str, Any], damage: int) -> dict[str, Any]:
    """G*+'s drift from G* at ``damage``: per generation the mean over runs of the mean
    and the largest total variation distance of a context's distribution."""
    rows = summary["mechanism"][str(damage)]["G*+"]["online"]["drift"]
    return {
        "mean_tv": [r["mean_tv"] for r in rows],
        "max_tv": [r["max_tv"] for r in rows],
        "moved": [r["moved"] for r in rows],
        "contexts": rows[-1]["contexts"],
    }


def sweep_result(path: Path, decisive: dict[str, Any]) -> dict[str, Any]:
    """One sweep's drift and tests at every level, paired with the decisive run."""
    summary = json.loads(path.read_text())
    out: dict[str, Any] = {"summary": str(path), **sweep_settings(path), "levels": {}}
    for damage in LEVELS:
        plus = summary_arm_runs(summary, damage, "G*+")
        others = {arm: summary_arm_runs(decisive, damage, arm) for arm in ("G*", "G")}
        for arm, values in (("G*+", plus), *others.items()):
            if len(values["final"]) != RUNS:
                raise SystemExit(
                    f"{arm} at damage {damage}: {len(values['final'])} runs, not {RUNS}"
                )
        level: dict[str, Any] = {"drift": drift(summary, damage)}
        mean, low, high = mean_ci(plus["final"])
        level["G*+ final"] = {"mean": mean, "ci95": [low, high]}
        for arm, values in others.items():
            for measure in MEASURES:
                level[f"G*+ - {arm}, {measure}"] = {
                    "a": "G*+",
                    "b": arm,
                    **paired_comparison(plus[measure], values[measure]),
                }
        out["levels"][str(damage)] = level
    return out


def table(sweeps: list[dict[str, Any]]) -> str:
    """The markdown table of docs/replication.md."""
    lines = [
        "| rate, programs | damage | drift from G* at the end: mean TV (largest) "
        "| G*+ final [95% CI] "
        "| G*+ - G*: final | AUC | G*+ - G: final | AUC "
        "| MDD final vs G* |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in sweeps:
        for damage, lv in s["levels"].items():
            d = lv["drift"]
            cells = []
            for arm in ("G*", "G"):
                for measure in MEASURES:
                    t = lv[f"G*+ - {arm}, {measure}"]
                    cells.append(f"{t['mean_difference']:+.3f} (p {t['wilcoxon_p']:.2g})")
            final = lv["G*+ final"]
            lines.append(
                f"| {s['online_rate']}, {s['online_programs']} | {damage} "
                f"| {d['mean_tv'][-1]:.2f} ({d['max_tv'][-1]:.2f}) "
                f"| {final['mean']:.3f} [{final['ci95'][0]:.3f}, {final['ci95'][1]:.3f}] | "
                + " | ".join(cells)
                + f" | {lv['G*+ - G*, final']['mdd_power_0.8']:.3f} |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summaries", type=Path, nargs="+", help="each G*+ sweep's summary.json")
    parser.add_argument(
        "--decisive",
        type=Path,
        required=True,
        help="the decisive run's adapt summary.json (G and G*)",
    )
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    decisive = json.loads(args.decisive.read_text())
    sweeps = [sweep_result(path, decisive) for path in args.summaries]
    print(table(sweeps))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps({"decisive": str(args.decisive), "sweeps": sweeps}, indent=1) + "\n"
        )


if __name__ == "__main__":
    main()
