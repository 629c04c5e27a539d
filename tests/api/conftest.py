"""Fixtures of the REST API tests: an app, its TestClient, light scenarios."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app import services
from app.config import Settings
from app.main import create_app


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
