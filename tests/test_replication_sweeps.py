"""scripts/replication_sweeps.sh: the replication's sweeps in order, each started once,
resumed if its directory exists, skipped once its summary.json does (a stand-in
snakegp records the calls; no evolution runs)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
from pathlib import Path

from snakebot.config import ExperimentConfig, load_config

REPO = Path(__file__).resolve().parents[1]
SWEEPS = (
    "confirm-damage1",
    "contrast-no-champions",
    "contrast-mutation-only",
    "online-rate-0.1-programs-1",
    "online-rate-0.3-programs-1",
    "online-rate-0.1-programs-5",
)

#: A stand-in for snakegp: logs its arguments; an experiment it "starts" or "resumes"
#: gets a directory, and one named in FINISH (or the healthy one) also a summary.json;
#: learn-grammar writes the healthy experiment's grammar.json.
STAND_IN = """#!/bin/bash
echo "$*" >> "$LOG"
if [ "$1" = learn-grammar ]; then echo '{}' > runs/paper/healthy/grammar.json; exit 0; fi
out=""
while [ $# -gt 0 ]; do
  case "$1" in --out|--resume) out="$2"; shift;; esac
  shift
done
[ -n "$out" ] && mkdir -p "$out"
case " $FINISH " in *" $(basename "$out") "*) echo '{}' > "$out/summary.json";; esac
if [ "$out" = runs/paper/healthy ]; then echo '{}' > "$out/summary.json"; fi
exit 0
"""


def _run(root: Path, finish: str) -> list[str]:
    log = root / "calls.log"
    log.unlink(missing_ok=True)
    env = {**os.environ, "SNAKEGP": str(root / "snakegp"), "LOG": str(log), "FINISH": finish}
    done = subprocess.run(
        ["bash", str(root / "scripts" / "replication_sweeps.sh")],
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return log.read_text().splitlines() if log.is_file() else []


def test_every_sweep_is_a_config_that_loads():
    for name in SWEEPS:
        config = load_config(ExperimentConfig, REPO / "experiments" / f"{name}.yaml")
        assert config.config_version == 4, name  # the decisive run's reading
    text = (REPO / "scripts" / "replication_sweeps.sh").read_text()
    assert all(name in text for name in SWEEPS)


def test_the_sweeps_start_then_resume_then_skip(tmp_path):
    root = tmp_path / "repo"
    (root / "scripts").mkdir(parents=True)
    shutil.copy(REPO / "scripts" / "replication_sweeps.sh", root / "scripts")
    stand_in = root / "snakegp"
    stand_in.write_text(STAND_IN)
    stand_in.chmod(stand_in.stat().st_mode | stat.S_IEXEC)
    # first pass: nothing exists; every step starts, none finishes but the healthy one
    first = _run(root, finish="")
    assert first[0].startswith("evolve --config experiments/paper.yaml --set config_version=4")
    assert first[1] == "learn-grammar --from runs/paper/healthy"
    started = [c for c in first if c.startswith("adapt --from runs/paper/healthy")]
    assert [c.split("--out runs/")[1].split()[0] for c in started] == list(SWEEPS)
    # second pass: the healthy step is done; the others resume; two of them finish
    second = _run(root, finish="confirm-damage1 contrast-no-champions")
    assert not any(c.startswith(("evolve", "learn-grammar")) for c in second)
    assert second == [f"adapt --resume runs/{name} --quiet" for name in SWEEPS]
    # third pass: the finished two are skipped
    third = _run(root, finish="")
    assert third == [f"adapt --resume runs/{name} --quiet" for name in SWEEPS[2:]]
