"""Executors return results in task order, and local processes survive a lost worker."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from snakebot.errors import ExecutionError
from snakebot.execution import InlineExecutor, ProcessExecutor, make_executor


def square_or_die_once(arg: tuple[int, str]) -> int:
    """Squares; the first call for 3 kills its own worker process (a lost worker)."""
    value, marker = arg
    if value == 3 and not os.path.exists(marker):
        Path(marker).write_text("died")
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


def always_die(_: int) -> int:
    os.kill(os.getpid(), signal.SIGKILL)
    return 0


def test_make_executor_backends():
    assert isinstance(make_executor(1), InlineExecutor)
    with make_executor(2) as executor:
        assert isinstance(executor, ProcessExecutor) and executor.workers == 2
        assert executor.describe() == {"backend": "processes", "workers": 2}


def test_lost_worker_process_is_replaced(tmp_path):
    marker = str(tmp_path / "died")
    with ProcessExecutor(2) as executor:
        out = executor.map(square_or_die_once, [(i, marker) for i in range(8)])
        assert out == [i * i for i in range(8)]
        assert executor.replaced_pools == 1
        assert os.path.exists(marker)  # a worker did die


def test_workers_that_keep_dying_are_reported():
    with ProcessExecutor(1) as executor:
        with pytest.raises(ExecutionError, match="died 3 times"):
            executor.map(always_die, [1])
