"""The confirmatory test of the damage-1 lead (docs/replication.md, "Confirmation").

    snakegp adapt --from runs/paper/healthy --config experiments/confirm-damage1.yaml \\
        --out runs/confirm-damage1
    snakegp report --from runs/confirm-damage1
    python benchmarks/lead_confirmation.py runs/confirm-damage1/summary.json \\
        --earlier docs/replication/paper/adapt/summary.json \\
        --json docs/replication/confirm-damage1/confirmation.json

The lead: in the decisive run (config_version 4, damage 1, 20 pairs) G*'s area under
the recovery curve was larger than G's (paired Wilcoxon p = 0.048), one of 8 tests,
so a lead and not a finding. The test, declared here before its runs were made:

- **confirmatory**: the two-sided Wilcoxon signed-rank test of the 40 new pairs'
  AUC differences (G* - G) at alpha 0.05 (runs 20..59 of damage 1, whose random streams share
  nothing with the decisive run's runs 0..19: ``adaptation.first_run: 20``);
- reported beside it: the same test of the final Fd/Fh, the mean AUC difference with
  its 95% Student-t interval, Vargha-Delaney A12 of the AUCs, and the minimal
  detectable mean difference of 40 pairs at power 0.8;
- **secondary**: the same tests on the 60 pairs pooled with the decisive run's 20.

The result is stated whichever way it falls.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from snakebot.analysis.stats import paired_comparison

ALPHA = 0.05
DAMAGE = 1
NEW_PAIRS = 40


def pairs(summary_path: Path) -> dict[str, tuple[list[float], list[float]]]:
    """Per measure ("auc", "final"): the G and G* values of the damage-1 level, in run
    order (summary.json lists both arms' runs by run index; the pairs share it)."""
    data = json.loads(summary_path.read_text())
    (level,) = [lv for lv in data["levels"] if lv["damage"] == DAMAGE]
    g, gstar = level["arms"]["G"], level["arms"]["G*"]
    if g["runs"] != gstar["runs"]:
        raise SystemExit(f"{summary_path}: {g['runs']} G runs against {gstar['runs']} G* runs")
    return {m: (g[m], gstar[m]) for m in ("auc", "final")}


def tests(g: list[float], gstar: list[float]) -> dict[str, Any]:
    """G* against G over the pairs: ``a`` is G*, ``b`` is G (differences G* - G)."""
    return {"a": "G*", "b": "G", **paired_comparison(gstar, g)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summary", type=Path, help="summary.json of the 40 new pairs")
    parser.add_argument("--earlier", type=Path, required=True, help="the decisive run's")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    new, earlier = pairs(args.summary), pairs(args.earlier)
    if len(new["auc"][0]) != NEW_PAIRS:
        raise SystemExit(
            f"{args.summary}: {len(new['auc'][0])} pairs, not the declared {NEW_PAIRS}"
        )
    out: dict[str, Any] = {
        "declared": "two-sided Wilcoxon signed-rank, 40 AUC pair differences, alpha 0.05"
    }
    for measure in ("auc", "final"):
        out[f"new_{measure}"] = tests(*new[measure])
        pooled_g = earlier[measure][0] + new[measure][0]
        pooled_gstar = earlier[measure][1] + new[measure][1]
        out[f"pooled_{measure}"] = tests(pooled_g, pooled_gstar)
    p = out["new_auc"]["wilcoxon_p"]
    if p >= ALPHA:
        out["result"] = f"not confirmed: p = {p:.3g} >= {ALPHA}; the lead is retired"
    elif out["new_auc"]["mean_difference"] > 0:
        out["result"] = f"confirmed: G*'s AUC is larger than G's (p = {p:.3g} < {ALPHA})"
    else:
        out["result"] = f"contradicted: G*'s AUC is smaller than G's (p = {p:.3g} < {ALPHA})"
    print(json.dumps(out, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
