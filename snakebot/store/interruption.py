"""What Ctrl-C keeps of an experiment, says, and cleans: :class:`Interruption`.

A command that writes an experiment directory tells its interruption which
directory and what continues the work, before anything is written; an experiment
that replaces another (``--force``) tells it when it was swapped in. Whoever
catches the interrupt (the command line's entry point) asks it for the message,
which also removes what the command had begun to write when nothing was committed.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from snakebot.errors import SnakegpError
from snakebot.store.database import DB_NAME, Store


@dataclass
class Interruption:
    """The clean-up context of one command: its experiment directory, what that held
    before the command started, and the command that continues it."""

    #: The command that continues what is running (None: no such command).
    resume_hint: str | None = None
    #: The experiment directory the command writes (None: it writes none).
    out: Path | None = None
    #: The names ``out`` held before the command started (None: it did not exist).
    held: frozenset[str] | None = None
    #: Whether the command replaces the experiment in ``out`` (``--force``).
    replacing: bool = False
    #: Whether the command is still starting (its code not loaded yet): nothing was done.
    starting: bool = True
    #: The directories whose experiment this command replaced (``--force``, swapped in
    #: after the new one's first commit): the old one is gone, the new one is kept.
    replaced: set[Path] = field(default_factory=set)

    def expect(self, resume_hint: str, out: Path | None = None, replacing: bool = False) -> None:
        """Record the command that continues what is running and, with ``out``, the
        experiment directory it writes (call it before anything is written) and
        whether it replaces the one there (``--force``)."""
        self.resume_hint = resume_hint
        if out is not None:
            self.out = out
            self.held = frozenset(p.name for p in out.iterdir()) if out.is_dir() else None
            self.replacing = replacing and self.held is not None and DB_NAME in self.held

    def note_replaced(self, target: Path) -> None:
        """Record that the experiment in ``target`` was replaced by this command's new
        one (:meth:`~snakebot.store.directory.ExperimentDir.settle`)."""
        self.replaced.add(target)

    def message(self) -> str:
        """What Ctrl-C says: what is kept and how to continue; when nothing was committed
        yet, that nothing was saved, after removing what the command had begun to write."""
        if self.starting:
            return "Interrupted while starting: nothing was done"
        out, held = self.out, self.held
        if out is not None and self.replacing:
            if out not in self.replaced and out.resolve() not in self.replaced:
                # the new experiment was built aside and removed; the old one was not touched
                return (
                    "Interrupted before the new experiment committed a generation: nothing of "
                    f"it was saved, and the experiment in {out} is kept as it was"
                )
        if out is not None and not _committed(out, held):
            if not held:
                begun = out.is_dir() and any(out.iterdir())
                if held is None:
                    shutil.rmtree(out, ignore_errors=True)
                elif out.is_dir():  # an empty directory the user gave: keep it empty
                    for path in out.iterdir():
                        shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)
                removed = f" ({out} removed)" if begun else ""
                return f"Interrupted before anything was committed: nothing was saved{removed}"
            return "Interrupted before anything new was committed"
        more = f"; continue with: {self.resume_hint}" if self.resume_hint else ""
        return f"Interrupted: every committed generation is kept{more}"


def _committed(out: Path, held: frozenset[str] | None) -> bool:
    """Whether the store in ``out`` holds a committed generation (a store this command
    did not begin and cannot read is not ours to judge, nor to remove)."""
    if not (out / DB_NAME).is_file():
        return False
    try:
        store = Store.open(out, readonly=True)
    except SnakegpError:
        return bool(held)
    try:
        return store.counts() != (0, 0)
    except SnakegpError:
        return bool(held)
    finally:
        store.close()
