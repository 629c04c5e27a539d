"""The analysis cache is bounded in entries and in estimated bytes."""

from __future__ import annotations

import pytest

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


def test_an_entry_without_some_parts_is_replaced_by_one_with_them():
    """The page's entries leave optional analysis parts out (issue 33): a request for the full
    result (the REST API's default) does not get one of them, it gets the analysis with every
    part in its place, with every shared number the same."""
    from engine.results import ALL_PARTS

    cache, sc = AnalysisCache(), _sc(5.0)
    page, hit = cache.entry(sc, parts=frozenset({"details"}))
    assert not hit and page.parts == {"details"}
    assert page.analysis.stage2.tip_error_max is None  # eq. (29) not simulated
    assert cache.lookup(sc) is None and cache.pending(sc) is None
    assert cache.lookup(sc, parts=frozenset({"details"})) is page
    assert cache.entry(sc, parts=frozenset())[0] is page  # fewer parts: a hit
    full, hit = cache.entry(sc)
    assert not hit and full.parts == ALL_PARTS and full.analysis.stage2.tip_error_max > 0
    assert cache.lookup(sc) is full and len(cache._items) == 1
    assert cache.bytes == full.cost
    assert page.arrays["summary"] == {
        k: v for k, v in full.arrays["summary"].items() if k not in ("timing_ms", "tip_error_max_m")
    } | {"timing_ms": page.arrays["summary"]["timing_ms"]}
    with pytest.raises(ValueError, match="simulation"):  # the REST contract: every part
        assert page.result is None
