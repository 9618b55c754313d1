"""The store is the truth: a config.yaml, best/ files, recordings or a summary.json
that are not its own are refused, rebuilt from it, or simulated again."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from hardening_helpers import SMOKE, one_line_error, run, succeeded

# -- a store or best/ files of another experiment ----------------------------------------


@pytest.fixture(scope="module")
def seed4(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed4") / "h4"
    succeeded(
        run("evolve", "--config", SMOKE, "--seed", "4", "--out", out, "--workers", "1", "--quiet")
    )
    return out


def test_a_store_copied_into_another_experiment_is_refused(healthy, seed4):
    for name in ("store.sqlite-wal", "store.sqlite-shm"):
        (healthy / name).unlink(missing_ok=True)
    shutil.copy(seed4 / "store.sqlite", healthy / "store.sqlite")
    summary = (healthy / "summary.json").read_bytes()
    for command in (
        ("report", healthy),
        ("learn-grammar", "--from", healthy, "-q"),
        ("adapt", "--from", healthy, "--config", SMOKE, "--out", healthy.parent / "a", "--quiet"),
    ):
        one_line_error(run(*command), "is not the config its store was made with", "'seed'")
    assert (healthy / "summary.json").read_bytes() == summary
    assert not (healthy.parent / "a").exists()


def test_best_files_of_another_experiment_are_not_used(healthy, seed4, tmp_path):
    clean = tmp_path / "clean"
    shutil.copytree(healthy, clean)
    succeeded(run("learn-grammar", "--from", clean, "--out", tmp_path / "g-clean", "-q"))
    for name in ("run-00.xml", "run-00.sexp", "run-00.npz"):
        shutil.copy(seed4 / "best" / name, healthy / "best" / name)
    succeeded(run("learn-grammar", "--from", healthy, "--out", tmp_path / "g", "-q"))
    entries = [
        json.loads((tmp_path / f"{n}.json").read_text())["entries"] for n in ("g-clean", "g")
    ]
    assert entries[0] == entries[1]
    succeeded(run("report", healthy))
    for name in ("run-00.xml", "run-00.sexp"):  # put back from the store
        assert (healthy / "best" / name).read_bytes() == (clean / "best" / name).read_bytes()
    mine = json.loads((clean / "summary.json").read_text())["runs"][0]
    assert json.loads((healthy / "summary.json").read_text())["runs"][0] == mine
    assert _analysis(healthy) == _analysis(clean)


def _analysis(directory: Path) -> list[dict]:
    """The gait analysis of every best-of-run (but whether it was simulated again)."""
    runs = json.loads(succeeded(run("analyze", "--from", directory, "--json")).stdout)["runs"]
    return [{k: v for k, v in r.items() if k != "re_recorded"} for r in runs]


def test_learn_grammar_and_report_use_the_store_for_best_files(healthy):
    grammar = json.loads((healthy / "grammar.json").read_text())["entries"]
    (healthy / "best" / "run-00.xml").unlink()
    (healthy / "best" / "run-01.xml").write_text("<genotype>garbage")
    succeeded(run("learn-grammar", "--from", healthy, "-q"))
    assert json.loads((healthy / "grammar.json").read_text())["entries"] == grammar
    succeeded(run("report", healthy))
    from snakebot.gp import load_genotype

    for key in ("run-00", "run-01"):
        load_genotype(healthy / "best" / f"{key}.xml")  # whole again


# -- a damaged recording is simulated again ----------------------------------------------


def _damage_recording(path: Path, how: str) -> None:
    import numpy as np

    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    if how == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
        return
    if how == "shape":
        arrays["trajectory"] = arrays["trajectory"][:, :3]
    elif how == "key":
        del arrays["ground_contacts"]
    elif how == "nan":
        arrays["trajectory"][5, 2, 0] = np.nan
    np.savez(path, **arrays)


def test_a_damaged_recording_is_simulated_again(healthy, tmp_path):
    expected = _analysis(healthy)
    whole = {key: (healthy / "best" / f"{key}.npz").read_bytes() for key in ("run-00", "run-01")}
    for first, second in (("truncated", "shape"), ("key", "nan")):  # one per run, two rounds
        for key, data in whole.items():
            (healthy / "best" / f"{key}.npz").write_bytes(data)
        _damage_recording(healthy / "best" / "run-00.npz", first)
        _damage_recording(healthy / "best" / "run-01.npz", second)
        succeeded(run("report", healthy))
        assert _analysis(healthy) == expected
    succeeded(
        run(
            "replay",
            "--from",
            healthy,
            "--run",
            "run-00",
            "--frames",
            "2",
            "--out",
            tmp_path / "a.gif",
        )
    )
    assert (tmp_path / "a.gif").stat().st_size > 0


# -- a directory without a store ---------------------------------------------------------


def test_a_summary_never_leads_out_of_its_directory(healthy, tmp_path):
    hand = tmp_path / "hand"  # a directory made by hand: a summary and its files, no store
    hand.mkdir()
    secret = tmp_path / "secret.xml"
    secret.write_text("top secret line\n")
    summary = json.loads((healthy / "summary.json").read_text())
    summary["runs"][0]["best_xml"] = "../secret.xml"
    (hand / "summary.json").write_text(json.dumps(summary))
    line = one_line_error(run("learn-grammar", "--from", hand, "-q"), "outside")
    assert "top secret" not in line
