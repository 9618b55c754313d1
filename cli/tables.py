"""Closing tables printed by the commands (rich renders plain text when not a terminal)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table


def print_evolve_summary(summary: dict[str, Any], out: Path) -> None:
    console = Console()
    table = Table(title=f"{summary['experiment']}: best of each run")
    for column in ["run", "best fitness", "generations", "termination", "gait"]:
        table.add_column(column, justify="right" if column != "termination" else "left")
    for run in summary["runs"]:
        if run.get("status") == "unfinished":
            table.add_row(str(run["run"]), "-", str(run["generations"]), "unfinished", "-")
            continue
        table.add_row(
            str(run["run"]),
            f"{run['best_fitness']:.2f}",
            str(run["generations"]),
            run["termination"],
            run["gait"],
        )
    console.print(table)
    console.print(summary["summary"])
    console.print(
        f"evaluations: {summary['evaluations_requested']} requested, "
        f"{summary['evaluations_simulated']} simulated"
    )
    console.print(f"results: {out}  (summary.json, store.sqlite, best/, figures/)")


def print_adapt_summary(summary: dict[str, Any], out: Path) -> None:
    console = Console()
    table = Table(title=f"Recovery Fd/Fh at the last generation (Fh = {summary['fh']:.2f})")
    for column in [
        "damage",
        "segments",
        "G mean [95% CI]",
        "G* mean [95% CI]",
        "G full recovery",
        "G* full recovery",
        "p (Mann-Whitney)",
    ]:
        table.add_column(column)
    for level in summary["levels"]:
        cells = [str(level["damage"]), ",".join(map(str, level["segments"]))]
        for arm in ("G", "G*"):
            a = level["arms"][arm]
            low, high = a["final_fd_fh_ci95"]
            cells.append(f"{a['final_fd_fh_mean']:.2f} [{low:.2f}, {high:.2f}]")
        for arm in ("G", "G*"):
            g = level["arms"][arm]["generations_to_full_recovery"]
            cells.append("not reached" if g is None else f"gen {g}")
        cells.append(f"{level['p_value']:.3g}")
        table.add_row(*cells)
    console.print(table)
    console.print(
        f"evaluations: {summary['evaluations_requested']} requested, "
        f"{summary['evaluations_simulated']} simulated"
    )
    console.print(f"results: {out}  (summary.json, recovery.csv, recovery.md, figures/)")
