"""Full garbage collections when the server is idle, not inside a request.

The analysis cache holds up to 64 result dicts (the JSON contract: nested lists, ~20 000 list
objects per scenario). CPython's automatic generation-2 collection traverses every one of them
and, on this 2-core machine, pauses the process for 35–80 ms each time it triggers — every ten
or so new analyses, in the middle of the request that happened to allocate last
(``bench/bench_gc.py`` measures it). ``IdleCollector`` turns the automatic generation-2
collection off (generations 0 and 1, which free short-lived cycles, keep their thresholds) and
runs it itself once requests have stopped for ``idle_s``, or after ``max_s`` at the latest
under unbroken load. Result dicts hold no reference cycles, so evicted entries are freed by
reference counting either way; the deferred collection only sweeps rare long-lived cycles.

A full collection of a filled cache still costs ~200 ms of CPU, holding the GIL: a user who
pauses half a second and moves a slider again would wait for it. So after each collection the
survivors are frozen (``gc.freeze()``: moved to a generation no collection traverses, still
freed by reference counting) and the next idle collection only visits what was allocated since;
every ``full_s`` the frozen objects are thawed and collected once too (cycles among them).
"""

from __future__ import annotations

import gc
import threading
import time

from starlette.types import ASGIApp, Receive, Scope, Send

#: A generation-2 threshold no server reaches: automatic full collections off.
_NEVER = 2**30

# The thresholds are the process's: the first collector to start saves and changes them, the
# last to stop restores them (several apps may run in one process, e.g. in tests).
_LOCK = threading.Lock()
_active = 0
_saved: tuple[int, int, int] | None = None


def _acquire() -> None:
    global _active, _saved
    with _LOCK:
        if _active == 0:
            _saved = gc.get_threshold()
            gc.set_threshold(_saved[0], _saved[1], _NEVER)
        _active += 1


def _release() -> None:
    global _active
    with _LOCK:
        _active -= 1
        if _active == 0 and _saved is not None:
            gc.set_threshold(*_saved)
            gc.unfreeze()


class IdleCollector:
    """Runs ``gc.collect()`` after ``idle_s`` [s] without requests (at most every ``max_s``
    under load) and freezes the survivors, thawing them for the collection every ``full_s``;
    ``touch()`` marks activity. Automatic full collections are off (and frozen objects stay
    frozen) from the first ``start()`` to the last ``stop()`` in the process."""

    def __init__(
        self, idle_s: float = 0.5, max_s: float = 30.0, poll_s: float = 0.25, full_s: float = 300.0
    ) -> None:
        self.idle_s, self.max_s, self.poll_s, self.full_s = idle_s, max_s, poll_s, full_s
        self.collections = 0
        self.full_collections = 0
        self._full_at = time.monotonic()
        self._last = time.monotonic()
        self._dirty = False
        self._since = time.monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def touch(self) -> None:
        self._last = time.monotonic()
        self._dirty = True

    def start(self) -> None:
        if self._thread is not None:
            return
        _acquire()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="exocrutch-gc", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join(timeout=5)
        self._thread = None
        _release()

    def _run(self) -> None:
        while not self._stop.wait(self.poll_s):
            now = time.monotonic()
            idle = now - self._last >= self.idle_s
            overdue = now - self._since >= self.max_s
            if self._dirty and (idle or overdue):
                self._dirty = False
                if now - self._full_at >= self.full_s:
                    gc.unfreeze()
                    self._full_at = now
                    self.full_collections += 1
                gc.collect()
                gc.freeze()
                self.collections += 1
                self._since = time.monotonic()


class TouchMiddleware:
    """Marks the collector busy at the start and the end of every HTTP request."""

    def __init__(self, app: ASGIApp, collector: IdleCollector) -> None:
        self.app = app
        self.collector = collector

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        self.collector.touch()
        try:
            await self.app(scope, receive, send)
        finally:
            self.collector.touch()
