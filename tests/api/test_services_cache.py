"""The analysis cache is bounded in entries and in estimated bytes."""

from __future__ import annotations

from app.services import AnalysisCache, entry_cost
from engine.params import scenario_from_dict


def _sc(m4: float):
    return scenario_from_dict({"body": {"M4": m4}, "sampling": {"rate_hz": 200.0}})


def test_cache_evicts_by_bytes_and_by_count():
    probe = AnalysisCache()
    one = probe.entry(_sc(5.0))[0]
    assert one.cost == entry_cost(one.analysis) > 0
    cache = AnalysisCache(maxsize=10, max_bytes=int(1.5 * one.cost))
    for m4 in (5.0, 5.1, 5.2):
        cache.entry(_sc(m4))
    assert len(cache._items) == 1 and cache.bytes <= cache.max_bytes
    assert cache.entry(_sc(5.2))[1] is True  # the newest stays: a hit
    assert cache.entry(_sc(5.0))[1] is False  # evicted: computed again
    counted = AnalysisCache(maxsize=2)
    for m4 in (5.0, 5.1, 5.2):
        counted.entry(_sc(m4))
    assert len(counted._items) == 2
    assert counted.bytes == sum(e.cost for e in counted._items.values())
    counted.clear()
    assert counted.bytes == 0
