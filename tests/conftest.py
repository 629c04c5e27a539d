"""Fixtures shared by every test folder."""

import socket
from collections.abc import Callable

import pytest


@pytest.fixture(scope="session")
def free_port() -> Callable[[], int]:
    """A function returning a TCP port on 127.0.0.1 that was free a moment ago.

    Call it once per port needed: ``api, scene = free_port(), free_port()``. Session-scoped,
    so that fixtures of any scope can use it. The port is released before it is returned, so
    another process could take it first; that is rare enough for tests.
    """

    def _free_port() -> int:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    return _free_port


@pytest.fixture(autouse=True, scope="session")
def _job_store(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Apps and servers the tests start keep their jobs in a throwaway SQLite file, never in
    the user's data directory (``EXOCRUTCH_DATABASE_URL``; subprocesses inherit it)."""
    import os

    path = tmp_path_factory.mktemp("store") / "exocrutch.sqlite3"
    os.environ.setdefault("EXOCRUTCH_DATABASE_URL", f"sqlite:///{path}")
