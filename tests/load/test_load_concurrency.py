"""Many concurrent clients on POST /api/v1/analysis against the real server (loopback): no
errors for a fixed time, and a server memory that does not grow across 1,000 analyses."""

from __future__ import annotations

import pytest
from load_helpers import (
    ANALYSIS,
    CACHED,
    Server,
    mixed,
    only_uncached,
    request,
    run_threads,
    summarize,
)

from app.services import CACHE

pytestmark = [pytest.mark.load, pytest.mark.slow]

CLIENTS = 16
SECONDS = 10.0


def test_concurrent_clients_get_no_errors(server: Server, report) -> None:
    """16 keep-alive clients for 10 s, every other request the cached defaults, the others a
    new cheap scenario (a cache miss): every answer is a 200 with a JSON summary."""
    assert request(server.port, "POST", ANALYSIS, CACHED)[0] == 200  # now cached
    samples, wall = run_threads(server.port, CLIENTS, SECONDS, mixed)
    for line in summarize(samples, wall, ("cached", "uncached")):
        report(f"{CLIENTS} clients × {SECONDS:g} s: {line}")
    errors = [s.error for s in samples if s.error is not None]
    assert not errors, f"{len(errors)} of {len(samples)} failed, e.g. {errors[:3]}"
    hits = {s.cache for s in samples if s.kind == "cached"}
    misses = {s.cache for s in samples if s.kind == "uncached"}
    assert hits == {"hit"} and misses == {"miss"}
    # Every client got answers throughout: none starved behind the others.
    assert len(samples) >= CLIENTS * 2
    assert max(s.latency_s for s in samples) < 15.0


# The LRU cache (app.services.AnalysisCache) keeps 64 analyses. One entry of the cheap
# scenario used here (200 Hz, a 101-point stage-2 grid) is ~0.8 MB (the Analysis arrays and
# its result dict, measured with tracemalloc) + its 0.28 MB JSON answer ≈ 1.1 MB, so the
# full cache is ~70 MB (the server's RSS grows by ~75 MB from an empty to a full cache).
# The warm-up fills it (WARMUP > 64 distinct scenarios) before the first measurement, so
# the 1,000 distinct scenarios after it only replace entries of the same size: the expected
# growth is ~0. A leak of one entry per request would be ~1.1 GB, of even 1/20 entry
# ~55 MB; the bound leaves 50 MB for the allocator (arenas of the worker and threadpool
# threads, fragmentation), less than the cache itself.
CACHE_ENTRIES = CACHE.maxsize  # the server's cache has the same default size (64)
WARMUP = 2 * CACHE_ENTRIES  # RSS is flat from ~1.5× the cache size on (measured)
REQUESTS = 1000
GROWTH_BOUND_MB = 50.0
# Two clients: the analyses hold the GIL, so more clients only queue (and on 2 cores the
# two compute workers contending for it are slower than one; see bench/bench_load.py).
CLIENTS_MEM = 2


def test_memory_does_not_grow_across_1000_analyses(server: Server, report) -> None:
    """The server's RSS after 1,000 distinct analyses (each a miss that evicts the oldest
    entry) stays within GROWTH_BOUND_MB of its RSS once the cache is full."""
    run_threads(server.port, CLIENTS_MEM, None, only_uncached, max_requests=WARMUP // CLIENTS_MEM)
    before = server.rss_mb()
    samples, wall = run_threads(
        server.port, CLIENTS_MEM, None, only_uncached, max_requests=REQUESTS // CLIENTS_MEM
    )
    after = server.rss_mb()
    assert len(samples) == REQUESTS
    errors = [s.error for s in samples if s.error is not None]
    assert not errors, f"{len(errors)} failed, e.g. {errors[:3]}"
    assert {s.cache for s in samples} == {"miss"}  # all distinct: the cache churned
    report(
        f"RSS {before:.1f} MB after {WARMUP} warm-up analyses, {after:.1f} MB after "
        f"{REQUESTS} more distinct ones ({after - before:+.1f} MB; bound "
        f"{GROWTH_BOUND_MB:g} MB); {summarize(samples, wall)[0].strip()}"
    )
    assert after - before < GROWTH_BOUND_MB
