"""The Dask backend: same results as local processes, and a lost worker is survived."""

from __future__ import annotations

import os
import signal
import threading
import time

import distributed
import pytest
from evolution_helpers import SMOKE, invoke, store_rows

from snakebot.config import ExperimentConfig, load_config
from snakebot.errors import ExecutionError
from snakebot.execution import DaskExecutor
from snakebot.experiments.evolve import run_evolve


def test_dask_local_cluster_gives_the_local_results(smoke_evolve, tmp_path):
    out = tmp_path / "dask"
    result = invoke(
        "evolve", "--config", SMOKE, "--out", out, "--dask", "local", "--workers", "2", "--quiet"
    )
    assert result.exit_code == 0, result.output
    assert store_rows(out) == store_rows(smoke_evolve)


def test_unreachable_scheduler_is_a_user_error():
    with pytest.raises(
        ExecutionError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:1"
    ):
        DaskExecutor("tcp://127.0.0.1:1", connect_timeout_s=0.5)


def test_workers_with_other_code_are_refused(monkeypatch):
    import snakebot

    monkeypatch.setattr(snakebot, "__version__", "0.0.0-other")  # this process only
    with pytest.raises(ExecutionError, match="differ from this process"):
        DaskExecutor("local", workers=1)


def test_worker_killed_mid_generation_is_survived(smoke_evolve, tmp_path):
    config = load_config(ExperimentConfig, SMOKE, {"workers": 2})
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    executor = DaskExecutor(cluster.scheduler_address)
    client = executor.client
    first_generation = threading.Event()
    killed: dict[str, object] = {}

    def kill_one_worker_while_it_works() -> None:
        first_generation.wait(60)
        victim = next(iter(cluster.workers.values()))  # a Nanny; its worker is a process
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            busy = client.processing(workers=[victim.worker_address])
            if busy.get(victim.worker_address):
                victim.close_gracefully()  # the nanny must not restart it: the worker is lost
                os.kill(victim.pid, signal.SIGKILL)
                killed["worker"] = victim.worker_address
                killed["tasks"] = len(busy[victim.worker_address])
                return
            time.sleep(0.002)

    killer = threading.Thread(target=kill_one_worker_while_it_works, daemon=True)
    killer.start()
    try:
        run_evolve(
            config,
            tmp_path / "lost",
            executor,
            on_generation=lambda spec, record: first_generation.set(),
        )
        killer.join(5)
        alive = set(client.nthreads())
    finally:
        executor.close()
        cluster.close()
    assert killed.get("tasks", 0) >= 1, "no worker was caught mid-task"
    assert killed["worker"] not in alive and len(alive) == 1
    assert store_rows(tmp_path / "lost") == store_rows(smoke_evolve)
