"""Simultaneous requests: 16 different analyses in threads equal the sequential ones; identical
scenarios in flight are computed once."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import orjson
import pytest
from api_helpers import fast, in_threads, without_timing
from fastapi.testclient import TestClient

from app import services
from engine.params import scenario_from_dict
from engine.pipeline import analyze

SCENARIOS = [
    fast(gait={"v": 0.26 + 0.005 * i}, bounds={"f6_max": 2000.0 + 50 * i}) for i in range(16)
]


def test_parallel_analyses_equal_sequential(client: TestClient, empty_cache: None) -> None:
    sequential = [
        without_timing(orjson.loads(orjson.dumps(analyze(scenario_from_dict(body)).to_dict())))
        for body in SCENARIOS
    ]
    start = threading.Barrier(len(SCENARIOS))

    def call(body: dict[str, Any]) -> Any:
        start.wait()
        return client.post("/api/v1/analysis", json=body)

    with ThreadPoolExecutor(len(SCENARIOS)) as pool:
        responses = list(pool.map(call, SCENARIOS))
    assert [r.status_code for r in responses] == [200] * len(SCENARIOS)
    assert all(r.headers["x-cache"] == "miss" for r in responses)
    for got, want in zip(responses, sequential, strict=True):
        assert without_timing(got.json()) == want
    # and they are all in the cache now
    assert all(services.CACHE.lookup(scenario_from_dict(b)) for b in SCENARIOS)


@in_threads
def test_identical_requests_in_flight_compute_once(
    client: TestClient, empty_cache: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []
    real = services.analyze

    def counted(sc: Any) -> Any:
        calls.append(sc)
        return real(sc)

    monkeypatch.setattr(services, "analyze", counted)
    body = fast(gait={"v": 0.345})
    start = threading.Barrier(8)

    def call(_: int) -> Any:
        start.wait()
        return client.post("/api/v1/analysis", json=body)

    with ThreadPoolExecutor(8) as pool:
        responses = list(pool.map(call, range(8)))
    assert len(calls) == 1
    assert [r.headers["x-cache"] for r in responses].count("miss") == 1
    assert len({r.content for r in responses}) == 1


@in_threads
def test_an_error_in_flight_reaches_every_waiter(
    client: TestClient, empty_cache: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    start = threading.Barrier(4)
    body = fast(gait={"v": 0.355})

    def slow_reject(sc: Any) -> Any:
        import time

        from engine.errors import ParameterError

        time.sleep(0.2)
        raise ParameterError("gait.v", "rejected for the test")

    monkeypatch.setattr(services, "analyze", slow_reject)

    def call(_: int) -> Any:
        start.wait()
        return client.post("/api/v1/analysis", json=body)

    with ThreadPoolExecutor(4) as pool:
        responses = list(pool.map(call, range(4)))
    assert [r.status_code for r in responses] == [422] * 4
    assert all(r.json()["detail"][0]["loc"] == ["body", "gait", "v"] for r in responses)
    assert services.CACHE.lookup(scenario_from_dict(body)) is None  # errors are not cached
