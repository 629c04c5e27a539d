"""app.gc_policy: full collections move out of requests into idle time."""

from __future__ import annotations

import gc
import threading
import time
import weakref

from fastapi.testclient import TestClient

from app.config import Settings
from app.gc_policy import IdleCollector
from app.main import create_app


def test_no_automatic_full_collection_while_started_and_thresholds_restored():
    before = gc.get_threshold()
    c = IdleCollector(idle_s=60, max_s=60)
    c.start()
    try:
        assert gc.get_threshold()[:2] == before[:2] and gc.get_threshold()[2] > 10**6
        here = threading.get_ident()
        full_here: list[int] = []

        def watch(phase: str, info: dict) -> None:
            if phase == "start" and info["generation"] == 2 and threading.get_ident() == here:
                full_here.append(1)

        gc.callbacks.append(watch)
        try:
            junk = [[[i] for i in range(50)] for _ in range(20000)]  # ~1M tracked containers
            del junk
        finally:
            gc.callbacks.remove(watch)
        assert not full_here  # generation 2 never ran by itself in this thread
    finally:
        c.stop()
    assert gc.get_threshold() == before


def test_collects_once_idle_and_only_after_activity():
    c = IdleCollector(idle_s=0.1, max_s=60, poll_s=0.02)
    c.start()
    try:
        time.sleep(0.3)
        assert c.collections == 0  # nothing happened: nothing to collect
        c.touch()
        deadline = time.monotonic() + 5
        while c.collections == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert c.collections == 1
        time.sleep(0.3)
        assert c.collections == 1
    finally:
        c.stop()


def test_collects_under_unbroken_load_after_max_s():
    c = IdleCollector(idle_s=10, max_s=0.2, poll_s=0.02)
    c.start()
    try:
        deadline = time.monotonic() + 5
        while c.collections == 0 and time.monotonic() < deadline:
            c.touch()  # never idle
            time.sleep(0.01)
        assert c.collections >= 1
    finally:
        c.stop()


def test_nested_collectors_restore_the_thresholds_once_the_last_stops():
    before = gc.get_threshold()
    a, b = IdleCollector(idle_s=60), IdleCollector(idle_s=60)
    a.start()
    b.start()
    a.stop()
    assert gc.get_threshold()[2] > 10**6  # b still runs
    b.stop()
    assert gc.get_threshold() == before


def test_app_runs_it_and_requests_mark_activity():
    before = gc.get_threshold()
    app = create_app(Settings(gc_idle_s=0.05))
    with TestClient(app) as client:
        assert gc.get_threshold()[2] > 10**6
        assert client.get("/api/v1/health").status_code == 200
        deadline = time.monotonic() + 5
        while app.state.gc.collections == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert app.state.gc.collections >= 1
    assert gc.get_threshold() == before
    assert create_app(Settings(gc_idle_s=0)).state.gc is None


class _Node:
    """A reference cycle (``self.me = self``) whose collection a weakref reveals."""

    def __init__(self) -> None:
        self.me = self


def _wait(pred, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.01)
    return pred()


def test_survivors_are_frozen_new_cycles_collected_frozen_ones_at_the_full_collection():
    c = IdleCollector(idle_s=0.05, max_s=60, poll_s=0.01, full_s=3600)
    c.start()
    try:
        keep = [[i] for i in range(100_000)]  # long-lived, like the cache's result dicts
        old = _Node()
        old_ref = weakref.ref(old)
        c.touch()
        assert _wait(lambda: c.collections >= 1)
        assert gc.get_freeze_count() >= len(keep)  # the next collections skip them
        del old  # a cycle that was frozen while alive: left for the full collection
        new = _Node()
        new_ref = weakref.ref(new)
        del new
        n = c.collections
        c.touch()
        assert _wait(lambda: c.collections > n)
        assert new_ref() is None  # allocated after the freeze: collected when idle
        assert old_ref() is not None and c.full_collections == 0
        c.full_s = 0.0  # the periodic full collection thaws and collects everything
        c.touch()
        assert _wait(lambda: c.full_collections >= 1 and old_ref() is None)
        del keep
    finally:
        c.stop()
    assert gc.get_freeze_count() == 0  # the last stop thaws
