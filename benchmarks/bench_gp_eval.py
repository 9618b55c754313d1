"""Microseconds to evaluate a genotype on the full 180 x 14 grid (snakebot.gp.phenotype).

Run: python benchmarks/bench_gp_eval.py [--repeat N]
Target: well under 200 us for a ~50-symbol genotype (a physics trial takes 20-200 ms).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from snakebot.config import TreeLimits
from snakebot.gp import Genotype, genotype_from_sexprs, grid_tables, random_genotype
from snakebot.grammar import context_free_grammar

REFERENCE = genotype_from_sexprs(
    "(* 0.5 (* 0.5 (sin (+ (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id)) 1.5708))))",
    "(* 0.5 (sin (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id))))",
)


def _of_size(low: int, high: int, seed: int) -> Genotype:
    """The first random genotype (fixed seed) whose total size is in [low, high]."""
    rng = np.random.default_rng(seed)
    limits = TreeLimits()
    while True:
        g = random_genotype(context_free_grammar(), rng, limits, depth=6, method="full")
        if low <= sum(g.sizes()) <= high:
            return g


def _microseconds(genotype: Genotype, repeat: int) -> float:
    grid_tables(genotype)
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeat):
            grid_tables(genotype)
        best = min(best, (time.perf_counter() - start) / repeat)
    return best * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000)
    args = parser.parse_args()
    cases = [
        ("reference gait (size 16 + 12)", REFERENCE),
        ("random genotype, total size ~50", _of_size(45, 55, 1)),
        ("random genotype, total size ~100", _of_size(95, 120, 2)),
    ]
    for name, genotype in cases:
        us = _microseconds(genotype, args.repeat)
        print(f"{name:36s} sizes {genotype.sizes()}  {us:8.1f} us per grid_tables()")


if __name__ == "__main__":
    main()
