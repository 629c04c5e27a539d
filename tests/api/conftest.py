"""Fixtures of the REST API tests: an app, its TestClient, light scenarios."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app import services
from app.config import Settings
from app.main import create_app


@pytest.fixture(autouse=True)
def _no_gc_freeze(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every app of these tests without ``gc_freeze`` (unless a test passes it): the freeze's
    ``gc.collect`` at each app's start walks this test process's whole heap, 0.3–1.2 s per
    app once a few hundred tests have run (a server starts once). ``tests/test_gc_policy.py``
    checks the freeze."""
    monkeypatch.setenv("EXOCRUTCH_GC_FREEZE", "false")


@pytest.fixture
def settings() -> Settings:
    return Settings(compute_timeout_s=120.0)


@pytest.fixture
def client(settings: Settings) -> Iterator[TestClient]:
    """A client that raises server exceptions (a 500 fails the test loudly)."""
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture
def lenient_client(settings: Settings) -> Iterator[TestClient]:
    """A client that returns 500 responses instead of raising (to check their body)."""
    with TestClient(create_app(settings), raise_server_exceptions=False) as c:
        yield c


@pytest.fixture
def empty_cache() -> Iterator[None]:
    services.CACHE.clear()
    yield
    services.CACHE.clear()
