"""Results recorded before the house was rebuilt: the same seeded smoke evolve and adapt
must give these bytes (individuals, generations, runs) whatever the code's layout.

The digests were taken with the code of the first layout (one sha256 over the
repr of every row of the columns that layout's store had); a change here means
a change of results, which needs a reason, not a new digest.
"""

from __future__ import annotations

import hashlib
import sqlite3
from pathlib import Path

import pytest
from evolution_helpers import SMOKE, invoke

RECORDED = {
    "evolve": {
        "individuals": "d591efe6471734deacdf83088519eee84e0b0508c7e0e13c7b5ef5b6ac396873",
        "generations": "29e591839130a326cfb6dc84bce5b77bd3e10c11036903e0d942b4e7a0f46c0a",
        "runs": [
            ["run-00", "generations > 3", 11.704747701838764, 3, 2, 3],
            ["run-01", "generations > 3", 26.22451670585779, 0, 0, 3],
        ],
    },
    "adapt": {
        "individuals": "1b8607df9daad85ff094eb22ccbe5b3a4ff4c270c0d23c2badebfbd2abcb18aa",
        "generations": "6214d4b72e789b519911d01d7d621ce5fa8964ca4452675020a705c60d8f147a",
        "runs": [
            ["d2-G-run-00", "generations > 2", 17.38344890821907, 2, 6, 2],
            ["d2-G-run-01", "generations > 2", 19.636496292148163, 0, 0, 2],
            ["d2-Gstar-run-00", "generations > 2", 15.014278338987681, 1, 0, 2],
            ["d2-Gstar-run-01", "generations > 2", 24.606622327651664, 1, 0, 2],
        ],
    },
}


def fingerprint(directory: Path) -> dict[str, object]:
    db = sqlite3.connect(directory / "store.sqlite")
    try:
        individuals = hashlib.sha256()
        for row in db.execute(
            # the digests were taken when a placed champion's origin was spelt 'seed'
            # (store schema 4 renamed it: snakebot.migrations.STORED_VALUES)
            "SELECT run_key, generation, idx, "
            "CASE origin WHEN 'champion' THEN 'seed' ELSE origin END, "
            "genotype_xml, tables_hash, fitness, valid, "
            "reason, direction_deg, displacement_m FROM individuals "
            "ORDER BY run_key, generation, idx"
        ):
            individuals.update(repr(row).encode())
        generations = hashlib.sha256()
        for row in db.execute(
            "SELECT run_key, generation, best, mean, median, worst, diversity, requested, "
            "simulated, invalid, rng_state FROM generations ORDER BY run_key, generation"
        ):
            generations.update(repr(row).encode())
        runs = [
            list(r)
            for r in db.execute(
                "SELECT run_key, termination, best_fitness, best_generation, best_index, "
                "last_generation FROM runs ORDER BY ordinal"
            )
        ]
    finally:
        db.close()
    return {
        "individuals": individuals.hexdigest(),
        "generations": generations.hexdigest(),
        "runs": runs,
    }


#: config_version 2 (the default until the confirmation study): taken with the code of
#: that version, seeded smoke evolve and adapt with ``config_version: 2`` in place of
#: ``purpose: test``.
RECORDED_VERSION_2 = {
    "evolve": {
        "individuals": "0a75bc7468dc509abb5aa477b84f21c66fd4487fb7fbf3a22261dfecf996ec00",
        "generations": "21e64961b328ba7ca98e208fece025eccff482df231ba1afd587cb31d0f73195",
        "runs": [
            ["run-00", "generations > 3", 19.06947398766072, 0, 0, 3],
            ["run-01", "generations > 3", 21.238855987450933, 2, 0, 3],
        ],
    },
    "adapt": {
        "individuals": "71f61c99db3b069c5b3bbec7f04cf16d813989d33fac2e8c0bfd2ab64db81dce",
        "generations": "0713ed8dd2145bc882fac507bdafbeb6a2761ccd42ac36e81da17c09ad897dd7",
        "runs": [
            ["d2-G-run-00", "generations > 2", 13.299750520547446, 2, 7, 2],
            ["d2-G-run-01", "generations > 2", 16.179557548055538, 0, 0, 2],
            ["d2-Gstar-run-00", "generations > 2", 16.49589032534279, 1, 0, 2],
            ["d2-Gstar-run-01", "generations > 2", 13.26400410552167, 1, 0, 2],
        ],
    },
}


#: config_version 3 (before the adaptation's generation 0 was drawn from the grammar):
#: taken with the code of that version, seeded smoke evolve and adapt with
#: ``config_version: 3`` in place of ``purpose: test``.
RECORDED_VERSION_3 = {
    "evolve": {
        "individuals": "78e6d86b207b71555338771aa71f806a9bdd48bcbd9e8a0cfefa9c92a08415e8",
        "generations": "e4025a775541b0109565e4c96fd0840b87c4b10c9a4872d7cc2e9871c8db47d5",
        "runs": [
            ["run-00", "generations > 3", 18.640587254451084, 1, 0, 3],
            ["run-01", "generations > 3", 14.377485194244475, 0, 0, 3],
        ],
    },
    "adapt": {
        "individuals": "25509bc64fa270043ba54383de83a0617ed5c0556869292945edbc629b7d5380",
        "generations": "a8b7f444f61316df651d980e4a33c735d8e22e97bcfb43b20f2bc927c0d4d67c",
        "runs": [
            ["d2-G-run-00", "generations > 2", 11.988426624450556, 1, 0, 2],
            ["d2-G-run-01", "generations > 2", 12.298727746833801, 0, 0, 2],
            ["d2-Gstar-run-00", "generations > 2", 11.988426624450556, 0, 0, 2],
            ["d2-Gstar-run-01", "generations > 2", 14.063740129970046, 0, 0, 2],
        ],
    },
}


@pytest.mark.parametrize(
    ("version", "recorded"),
    [(1, RECORDED), (2, RECORDED_VERSION_2), (3, RECORDED_VERSION_3)],
    ids=["v1", "v2", "v3"],
)
def test_smoke_evolve_and_adapt_give_the_recorded_results(tmp_path, version, recorded):
    # The smoke config of then, whose omitted keys mean the defaults of its version.
    old = tmp_path / f"smoke-v{version}.yaml"
    old.write_text(SMOKE.read_text().replace("purpose: test", f"config_version: {version}"))
    healthy, damaged = tmp_path / "h", tmp_path / "a"
    common = ["--config", old, "--workers", "1", "--quiet"]
    assert invoke("evolve", "--out", healthy, *common).exit_code == 0
    assert invoke("learn-grammar", "--from", healthy, "-q").exit_code == 0
    result = invoke("adapt", "--damaged", "2", "--from", healthy, "--out", damaged, *common)
    assert result.exit_code == 0, result.output
    assert fingerprint(healthy) == recorded["evolve"]
    assert fingerprint(damaged) == recorded["adapt"]


def test_the_healthy_smoke_evolve_of_today_gives_version_3_results(smoke_evolve):
    """Version 4 changed only the adaptation's generation 0: the healthy runs keep
    ramped half-and-half, so smoke.yaml as it is gives version 3's individuals."""
    assert fingerprint(smoke_evolve) == RECORDED_VERSION_3["evolve"]
