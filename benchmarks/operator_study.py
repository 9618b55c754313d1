"""Telling operators apart with experiments/study.yaml: today's mutation against a
constant-only point mutation (docs/extending.md, "Telling operators apart").

    .venv/bin/python benchmarks/operator_study.py --out runs/operator-study \\
        --json benchmarks/results/operator_study.json

Both arms are the preset with the same seed, so their runs start from the same
generation 0 (the initialization draws nothing the mutation does) and pair by
run index; they differ only in ``evolution.mutation``: ``grammar`` (the built-in
grammar-guided subtree mutation) or ``lab_operators:constant_point``
(benchmarks/lab_operators.py: one constant drawn again). Reported per arm: the
best-of-run fitnesses, their median and mean with its 95% interval, the core-seconds
and wall time; between the arms: the paired Wilcoxon signed-rank p of the
best-of-run fitnesses, the mean pair difference with its interval, A12, and the
minimal detectable mean difference of the pairs at power 0.8. The test was chosen
before the runs; nothing was tuned on their outcome.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from snakebot.analysis.stats import mean_ci, paired_comparison

HERE = Path(__file__).resolve().parent
PRESET = HERE.parent / "experiments" / "study.yaml"
ARMS = {"grammar": "grammar", "constant_point": "lab_operators:constant_point"}


def run_arm(name: str, mutation: str, out: Path) -> dict[str, Any]:
    """Evolve the preset with ``mutation`` into ``out/name`` (resumed if begun)."""
    target = out / name
    resume = ["--resume"] if (target / "store.sqlite").is_file() else []
    snakegp = Path(sys.executable).with_name("snakegp")
    started = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(
        [
            str(snakegp),
            "evolve",
            "--config",
            str(PRESET),
            "--out",
            str(target),
            "--quiet",
            "--set",
            f"evolution.mutation={mutation}",
            *resume,
        ],
        check=True,
        env={**os.environ, "PYTHONPATH": str(HERE)},
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    summary = json.loads((target / "summary.json").read_text())
    bests = [r["best_fitness"] for r in summary["runs"]]
    mean, low, high = mean_ci(bests)
    return {
        "mutation": mutation,
        "best_of_run": bests,
        "median": statistics.median(bests),
        "mean": mean,
        "mean_ci95": [low, high],
        "evaluations_requested": summary["evaluations_requested"],
        "core_s": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime),
        "wall_s": time.perf_counter() - started,
        "resumed": bool(resume),
    }


def compare(a: list[float], b: list[float]) -> dict[str, Any]:
    """``b`` against ``a``, paired by run (:func:`snakebot.analysis.stats.
    paired_comparison`, under the names the committed results use)."""
    got = paired_comparison(b, a)
    return {
        "pairs": got["pairs"],
        "wilcoxon_p": got["wilcoxon_p"],
        "mean_difference": got["mean_difference"],
        "mean_difference_ci95": got["difference_ci95"],
        "a12": got["a12"],
        "mdd_power_0.8": got["mdd_power_0.8"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/operator-study"))
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    arms = {name: run_arm(name, mutation, args.out) for name, mutation in ARMS.items()}
    result = {
        "preset": "experiments/study.yaml",
        "arms": arms,
        "constant_point_vs_grammar": compare(
            arms["grammar"]["best_of_run"], arms["constant_point"]["best_of_run"]
        ),
    }
    text = json.dumps(result, indent=1)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
