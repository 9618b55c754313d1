"""Runs of a sweep proceed side by side; an error in one stops them all."""

from __future__ import annotations

import sqlite3
import threading

import pytest

from snakebot.evolution.loop import RunSpec
from snakebot.evolution.sweep import Sweep, SweepStopped, parallel_runs


def specs(n: int) -> list[RunSpec]:
    return [RunSpec(key=f"run-{k:02d}", ordinal=k, seed=0, spawn_key=(0, k)) for k in range(n)]


def test_parallel_runs_rule():
    assert parallel_runs(0, workers=1, runs=10) == 1
    assert parallel_runs(0, workers=2, runs=10) == 3
    assert parallel_runs(0, workers=64, runs=10) == 10
    assert parallel_runs(4, workers=1, runs=10) == 4
    assert parallel_runs(4, workers=8, runs=2) == 2


def test_runs_really_overlap():
    # Each run waits for the other at a barrier: this only finishes if they overlap.
    barrier = threading.Barrier(2, timeout=10)
    done = []

    def run_one(spec: RunSpec) -> None:
        barrier.wait()
        done.append(spec.key)

    Sweep(run_one, parallel=2).run(specs(2))
    assert sorted(done) == ["run-00", "run-01"]


def test_first_error_stops_the_others_and_is_raised():
    started, stopped = [], []
    both_started = threading.Barrier(2, timeout=10)

    def run_one(spec: RunSpec) -> None:
        started.append(spec.key)
        both_started.wait()
        if spec.key == "run-00":
            raise RuntimeError("run-00 broke")
        # generations until the sweep stops it (sweep.check() runs after each commit): a
        # fixed number of them raced the other thread's error on a loaded machine
        for _ in range(600_000):  # a hang guard only: about ten minutes
            try:
                sweep.check()
            except SweepStopped:
                stopped.append(spec.key)
                raise
            threading.Event().wait(0.001)

    sweep = Sweep(run_one, parallel=2)
    with pytest.raises(RuntimeError, match="run-00 broke"):
        sweep.run(specs(5))
    assert stopped == ["run-01"]
    assert len(started) == 2  # runs 2..4 never started


def test_concurrent_runs_interleave_in_the_store(smoke_evolve):
    # smoke_evolve ran 2 runs on 2 workers: its generations were committed interleaved.
    db = sqlite3.connect(smoke_evolve / "store.sqlite")
    order = [row[0] for row in db.execute("SELECT run_key FROM generations ORDER BY rowid")]
    db.close()
    assert order.index("run-01") < len(order) - 1 - order[::-1].index("run-00")
