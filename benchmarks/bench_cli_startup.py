"""Start-up time of the command line: `snakegp --help` and every command's `--help`,
the median wall time of fresh processes (the target is under 0.5 s on an idle
machine: commands are imported when they run, and each imports the library only
once it runs, so help imports neither scipy nor matplotlib nor the reports).

    .venv/bin/python benchmarks/bench_cli_startup.py [--repeat 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

from snakegp.main import COMMANDS as NAMES

COMMANDS = {"snakegp --help": ["--help"]} | {
    f"snakegp {name} --help": [name, "--help"] for name in NAMES
}


def startup_s(args: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "snakegp.main", *args], check=True, stdout=subprocess.DEVNULL
        )
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    options = parser.parse_args()
    results = {name: startup_s(args, options.repeat) for name, args in COMMANDS.items()}
    if options.json:
        print(json.dumps(results, indent=1))
    else:
        for name, seconds in results.items():
            print(f"{name}: {seconds:.3f} s (median of {options.repeat})")


if __name__ == "__main__":
    main()
