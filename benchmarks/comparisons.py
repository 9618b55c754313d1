"""Every test of the grammar's effect in one table: which are confirmatory, which are
exploratory, and the exploratory family corrected (docs/replication.md, "Multiple
comparisons").

    python benchmarks/comparisons.py --json docs/replication/comparisons.json

Confirmatory, each at alpha 0.05 as declared before its runs: the paper's claim, G*
against G on the final Fd/Fh at each damage level of the decisive run (paired
Wilcoxon, 20 pairs; 4 tests, one per level, each a claim of the paper), and the
declared test of the damage-1 lead (two-sided Wilcoxon of 40 new AUC pairs,
benchmarks/lead_confirmation.py), once its runs exist. Every other test is
exploratory: the decisive run's AUC tests, the control's, the G*+ sweeps', the
contrasts', the lead's secondary tests. They form one family whose p-values are
Holm-adjusted together; an exploratory test is a finding only if its adjusted p is
below 0.05. A source whose file does not exist yet is listed as not run.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from snakebot.analysis.stats import holm_adjusted

ROOT = Path(__file__).resolve().parent.parent
REPLICATION = ROOT / "docs" / "replication"
ALPHA = 0.05
#: the results each family of tests is read from (relative to docs/replication/)
SOURCES = {
    "decisive": "paper/adapt/summary.json",
    "control": "paper/control/summary.json",
    "online arm": "online-arm/summary.json",
    "lead": "confirm-damage1/confirmation.json",
    "contrasts": "contrasts/contrasts.json",
    "online rates": "online-rates/online_rates.json",
}


def _arm(comparison: dict[str, Any]) -> str:
    # summaries before the glossary's renames call the arm "grammar"
    return str(comparison.get("arm", comparison.get("grammar")))


def sweep_tests(summary: dict[str, Any], source: str, confirmatory_final: bool) -> list[dict]:
    """G* against G per level of an adapt summary (paired Wilcoxon, final and AUC), and
    its other arms' comparisons; the final tests are confirmatory for the decisive run."""
    out = []
    for level in summary["levels"]:
        paired = level["paired"]
        for measure in ("final", "auc"):
            out.append(
                {
                    "source": source,
                    "damage": level["damage"],
                    "test": f"G* - G, {measure}",
                    "pairs": paired["pairs"],
                    "p": paired[f"p_{measure}"],
                    "confirmatory": confirmatory_final and measure == "final",
                }
            )
        for comparison in level.get("extension", []):
            for measure in ("final", "auc"):
                out.append(
                    {
                        "source": source,
                        "damage": level["damage"],
                        "test": f"{_arm(comparison)} - {comparison['against']}, {measure}",
                        "pairs": comparison["paired"]["pairs"],
                        "p": comparison["paired"][f"p_{measure}"],
                        "confirmatory": False,
                    }
                )
    return out


def lead_tests(data: dict[str, Any]) -> list[dict]:
    """The declared test of the damage-1 lead (confirmatory) and its secondary tests."""
    out = []
    for key, test in data.items():
        if not isinstance(test, dict) or "wilcoxon_p" not in test:
            continue
        out.append(
            {
                "source": "lead",
                "damage": 1,
                "test": key.replace("_", " "),
                "pairs": test["pairs"],
                "p": test["wilcoxon_p"],
                "confirmatory": key == "new_auc",
            }
        )
    return out


def nested_tests(data: dict[str, Any], source: str) -> list[dict]:
    """The tests of benchmarks/contrasts.py or benchmarks/online_rates.py output."""
    out = []
    groups = (
        [(name, levels) for name, levels in data["results"].items() if name != "paper protocol"]
        if "results" in data
        else [
            (f"rate {s['online_rate']}, programs {s['online_programs']}", s["levels"])
            for s in data["sweeps"]
        ]
    )
    for name, levels in groups:
        for damage, level in levels.items():
            for key, test in level.items():
                if isinstance(test, dict) and "wilcoxon_p" in test:
                    out.append(
                        {
                            "source": f"{source}: {name}",
                            "damage": int(damage),
                            "test": key,
                            "pairs": test["pairs"],
                            "p": test["wilcoxon_p"],
                            "confirmatory": False,
                        }
                    )
    return out


def collect(replication: Path = REPLICATION) -> tuple[list[dict], list[str]]:
    """Every test found under ``replication``, and the sources not run yet."""
    tests: list[dict] = []
    missing = []
    for source, relative in SOURCES.items():
        path = replication / relative
        if not path.is_file():
            missing.append(f"{source} ({relative})")
            continue
        data = json.loads(path.read_text())
        if source == "lead":
            tests += lead_tests(data)
        elif source in ("contrasts", "online rates"):
            tests += nested_tests(data, source)
        else:
            tests += sweep_tests(data, source, confirmatory_final=source == "decisive")
    exploratory = [t for t in tests if not t["confirmatory"]]
    for test, adjusted in zip(
        exploratory, holm_adjusted([t["p"] for t in exploratory]), strict=True
    ):
        test["p_holm"] = adjusted
    for test in tests:
        judged = test["p"] if test["confirmatory"] else test["p_holm"]
        test["significant"] = judged < ALPHA
    return tests, missing


def _markdown(text: str) -> str:
    """``text`` as literal markdown: G*'s star is not emphasis."""
    return text.replace("*", "\\*")


def table(tests: list[dict], missing: list[str]) -> str:
    """The markdown table of docs/replication.md."""
    family = sum(not t["confirmatory"] for t in tests)
    lines = [
        f"| kind | source | damage | test | pairs | p | Holm p (family of {family}) | at 0.05 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for t in sorted(tests, key=lambda t: (not t["confirmatory"], t["p"])):
        kind = "confirmatory" if t["confirmatory"] else "exploratory"
        holm = "-" if t["confirmatory"] else f"{t['p_holm']:.3g}"
        lines.append(
            f"| {kind} | {t['source']} | {t['damage']} | {_markdown(t['test'])} | {t['pairs']} "
            f"| {t['p']:.3g} | {holm} | {'yes' if t['significant'] else 'no'} |"
        )
    if missing:
        lines.append("")
        lines.append("Not run yet: " + "; ".join(missing) + ".")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replication", type=Path, default=REPLICATION)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    tests, missing = collect(args.replication)
    print(table(tests, missing))
    if args.json:
        args.json.write_text(json.dumps({"tests": tests, "not_run": missing}, indent=1) + "\n")


if __name__ == "__main__":
    main()
