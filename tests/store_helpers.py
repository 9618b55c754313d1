"""Helpers shared by test folders: what a store says about results."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
import time
from pathlib import Path


def store_rows(directory: Path) -> dict[str, list[tuple]]:
    """Everything the store says about results (not wall or CPU times)."""
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        return {
            "runs": db.execute(
                "SELECT run_key, status, termination, best_fitness, "
                "best_generation, best_index, last_generation, result FROM runs "
                "ORDER BY ordinal"
            ).fetchall(),
            "generations": db.execute(
                "SELECT run_key, generation, best, mean, median, worst, std, "
                "diversity, requested, simulated, invalid, rng_state, extra, size_h_mean, "
                "size_h_max, depth_h_mean, depth_h_max, size_v_mean, size_v_max, "
                "depth_v_mean, depth_v_max FROM generations ORDER BY run_key, generation"
            ).fetchall(),
            "individuals": db.execute(
                "SELECT * FROM individuals ORDER BY run_key, generation, idx"
            ).fetchall(),
            "trials": db.execute(
                "SELECT run_key, fidelity, tables_hash, generation, fitness, valid, reason, "
                "direction_deg, displacement_m FROM trials "
                "ORDER BY run_key, fidelity, tables_hash"
            ).fetchall(),
        }
    finally:
        db.close()


def committed_generations(directory: Path) -> int:
    """How many generations the store of ``directory`` has committed (0 while it has none,
    or while a running experiment is creating it)."""
    try:
        db = sqlite3.connect(f"file:{directory / 'store.sqlite'}?mode=ro", uri=True)
        try:
            return int(db.execute("SELECT count(*) FROM generations").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def kill_after(args: list[str], out: Path, generations: int, timeout_s: float = 300) -> None:
    """Run ``snakegp ARGS --out OUT`` in a child and SIGKILL it once ``generations``
    generations are committed (the test fails if it finished first)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "snakegp.main", *args, "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + timeout_s
    while (
        time.monotonic() < deadline
        and proc.poll() is None
        and committed_generations(out) < generations
    ):
        time.sleep(0.02)
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.kill()
    proc.wait()
