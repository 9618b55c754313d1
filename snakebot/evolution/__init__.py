"""The generation loop, selection, termination and seeding of runs."""

from snakebot.evolution.loop import RunOutcome, RunSpec, run_evolution
from snakebot.evolution.selection import tournament

__all__ = ["RunOutcome", "RunSpec", "run_evolution", "tournament"]
