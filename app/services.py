"""Services shared by the REST API, the CLI and the viser scene: scenario resolution and a
cached analysis. No HTTP or UI code here."""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from typing import Any

from engine.params import Scenario, scenario_from_dict, scenario_to_dict
from engine.pipeline import Analysis, analyze


def resolve_scenario(data: dict[str, Any] | None) -> Scenario:
    """Merge a partial scenario onto the paper's defaults (raises ``ParameterError``)."""
    return scenario_from_dict(data or {})


def canonical_key(sc: Scenario) -> str:
    """Canonical form of a scenario: sorted JSON of every field."""
    return json.dumps(scenario_to_dict(sc), sort_keys=True, separators=(",", ":"))


class AnalysisCache:
    """Thread-safe LRU cache of analyses and their result dicts, keyed by the canonical scenario."""

    def __init__(self, maxsize: int = 64) -> None:
        self.maxsize = maxsize
        self._items: OrderedDict[str, tuple[Analysis, dict[str, Any]]] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, sc: Scenario) -> tuple[Analysis, dict[str, Any]]:
        key = canonical_key(sc)
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                self.hits += 1
                return self._items[key]
        result = analyze(sc)
        item = (result, result.to_dict())
        with self._lock:
            self.misses += 1
            self._items[key] = item
            self._items.move_to_end(key)
            while len(self._items) > self.maxsize:
                self._items.popitem(last=False)
        return item

    def clear(self) -> None:
        with self._lock:
            self._items.clear()


CACHE = AnalysisCache()


def analysis(sc: Scenario) -> Analysis:
    """The (cached) analysis object of ``sc``."""
    return CACHE.get(sc)[0]


def analysis_dict(sc: Scenario) -> dict[str, Any]:
    """The (cached) result dict of ``sc`` (the JSON contract). Do not mutate it."""
    return CACHE.get(sc)[1]
