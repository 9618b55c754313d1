"""A seed beyond 64 bits reads back exactly from the SQL views, as from the export."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from click.testing import CliRunner
from snakegp.main import main

REPO = Path(__file__).resolve().parents[2]
SEED = 2**64 + 1


def test_a_seed_beyond_64_bits_is_exact_in_v_runs(tmp_path):
    out = tmp_path / "big"
    result = CliRunner().invoke(
        main,
        [
            "evolve",
            "--config",
            str(REPO / "experiments" / "smoke.yaml"),
            "--out",
            str(out),
            "--seed",
            str(SEED),
            "--runs",
            "1",
            "--generations",
            "0",
            "--workers",
            "1",
            "--quiet",
        ],
    )
    assert result.exit_code == 0, result.output
    db = sqlite3.connect(out / "store.sqlite")
    try:
        (seed,) = db.execute("SELECT seed FROM v_runs").fetchone()
    finally:
        db.close()
    assert seed == str(SEED)
