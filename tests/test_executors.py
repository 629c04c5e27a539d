"""Executors: worker processes and a dask LocalCluster give the points of a serial loop; the
ordered map keeps order, bounds what is in flight and stops on cancel."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import distributed
import pytest

from app.jobs.executors import (
    DaskCluster,
    LocalProcesses,
    _finished,
    batch_map,
    chunk_size,
    ordered_map,
)
from engine.params import Sampling, Scenario
from engine.sweep import plan_sweep, run_sweep

FAST = Scenario(sampling=Sampling(rate_hz=200.0, stage2_grid=401))
GRID = [
    {"path": "gait.d", "values": [0.25, 0.27]},
    {"path": "body.L1", "values": [0.1, 0.4, 0.42]},
]  # d = 0.27, L1 = 0.1: unreachable


def no_timing(points: list[dict[str, Any] | None]) -> list[dict[str, Any]]:
    out = []
    for p in points:
        assert p is not None
        summary = (
            None
            if p["summary"] is None
            else {k: v for k, v in p["summary"].items() if k != "timing_ms"}
        )
        out.append(p | {"summary": summary})
    return out


@pytest.fixture(scope="module")
def serial() -> list[dict[str, Any]]:
    return no_timing(run_sweep(plan_sweep(FAST, GRID)))


def test_worker_processes_give_the_serial_points(serial: list[dict[str, Any]]) -> None:
    ex = LocalProcesses(2)
    try:
        got = run_sweep(plan_sweep(FAST, GRID), ordered_map(ex), chunk_size=2)
    finally:
        ex.shutdown()
    assert no_timing(got) == serial
    assert [p["limit"] == "error" for p in serial] == [False] * 3 + [True, False, False]


def test_batch_map_runs_in_process_for_one_worker_and_in_order_on_processes(monkeypatch) -> None:
    monkeypatch.delenv("EXOCRUTCH_DASK_SCHEDULER", raising=False)
    with batch_map(1) as m:
        assert m is map
    with batch_map(2) as m:
        assert m.workers == 2 and list(m(abs, [-3, 2, -1, 5])) == [3, 2, 1, 5]


def test_dask_local_cluster_gives_the_same_points(
    serial: list[dict[str, Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        ex = DaskCluster(cluster.scheduler_address)
        try:
            assert ex.workers == 2
            got = run_sweep(plan_sweep(FAST, GRID), ordered_map(ex), chunk_size=2)
        finally:
            ex.shutdown()
        # the variable names the scheduler for every command, even with one local worker
        monkeypatch.setenv("EXOCRUTCH_DASK_SCHEDULER", cluster.scheduler_address)
        with batch_map(1) as m:
            assert m is not map and list(m(abs, [-3, 2, -1])) == [3, 2, 1]
    assert no_timing(got) == serial


class Threads:
    """An executor of threads, counting what runs at once."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = ThreadPoolExecutor(workers)
        self.submitted = 0

    def submit(self, fn, *args):
        self.submitted += 1
        return self.pool.submit(fn, *args)

    def shutdown(self) -> None:
        self.pool.shutdown(cancel_futures=True)


def _slow(x: int) -> int:
    time.sleep(0.05)
    return x


def test_ordered_map_keeps_order_bounds_its_window_and_cancels() -> None:
    ex = Threads(2)
    try:
        assert list(ordered_map(ex, window=3)(_slow, range(10))) == list(range(10))
        stop = threading.Event()
        got = []
        for x in ordered_map(ex, stop.is_set, window=3)(_slow, range(1000)):
            got.append(x)
            if x == 4:
                stop.set()
        # no further result once cancelled (the map ends instead of running to 1000), and only
        # the window was ever submitted ahead
        assert got == list(range(5))
        assert ex.submitted <= 10 + 5 + 3
    finally:
        ex.shutdown()


def test_a_waiting_map_wakes_when_its_task_ends_not_at_a_poll() -> None:
    """The map waits on the future itself: a 10 ms task (a designer's evaluation) is not held
    up to a poll period, and a wait of 10 s ends as soon as the task does."""
    pool = ThreadPoolExecutor(1)
    try:
        slow = pool.submit(time.sleep, 0.5)
        assert _finished(slow, 0.01) is False
        t0 = time.perf_counter()
        assert _finished(slow, 10.0) is True
        assert time.perf_counter() - t0 < 5.0  # woken by the task, not the 10 s timeout
        failing = pool.submit(int, "x")
        assert _finished(failing, 10.0) is True  # a failed task is done; result() raises
    finally:
        pool.shutdown()


def test_chunk_sizes() -> None:
    assert chunk_size(400, 2) == 16 and chunk_size(20, 2) == 3 and chunk_size(1, 8) == 1


def test_an_app_ends_only_after_its_workers_started(monkeypatch) -> None:
    """A lifespan shorter than the worker processes' start waits for it: a pool made after the
    interpreter's exit began is never told to stop, and the exit waits for its processes (a
    test's interpreter hung so once)."""
    from fastapi.testclient import TestClient

    from app.config import Settings
    from app.main import create_app

    started = threading.Event()

    def slow_start(self: LocalProcesses) -> None:
        time.sleep(1.0)  # a spawn under load: the engine's import in each worker
        started.set()

    monkeypatch.setattr(LocalProcesses, "start", slow_start)
    app = create_app(Settings(compute_processes=True, gc_freeze=False, resume_jobs=False))
    with TestClient(app):
        pass  # the lifespan's start and end, at once
    assert started.is_set()
    assert not app.state.starting_workers.is_alive()
