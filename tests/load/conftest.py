"""Fixtures of the load and fault tests: the real server (``exocrutch serve``) as a subprocess on
free 127.0.0.1 ports, always stopped (SIGTERM, then SIGKILL), and a report of the measured
numbers printed at the end of the pytest run (section "load test report").

Run them with ``.venv/bin/python -m pytest -m load tests/load`` (80–110 s on 2 cores).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest
from load_helpers import Server

_REPORT: list[str] = []


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    if _REPORT:
        terminalreporter.write_sep("-", "load test report")
        for line in _REPORT:
            terminalreporter.write_line(line)


@pytest.fixture
def report(request: pytest.FixtureRequest) -> Callable[[str], None]:
    """``report(line)``: a line for the "load test report" section (and the test's stdout)."""

    def add(line: str) -> None:
        print(line)
        _REPORT.append(f"{request.node.name}: {line}")

    return add


@pytest.fixture
def start_server(free_port: Callable[[], int]) -> Iterator[Callable[..., Server]]:
    """``start_server(env={...})``: one more server for this test (e.g. other ``EXOCRUTCH_*``
    limits); every one still running at the end is stopped."""
    started: list[Server] = []

    def start(env: dict[str, str] | None = None) -> Server:
        server = Server.start(free_port(), free_port(), env)
        started.append(server)
        return server

    yield start
    for server in started:
        server.stop()


@pytest.fixture(scope="module")
def server(free_port: Callable[[], int]) -> Iterator[Server]:
    """The server shared by the tests of one module. At the end it must stop on SIGTERM with
    exit code 0 and without a traceback in its stderr (the tests' abuse included)."""
    srv = Server.start(free_port(), free_port())
    try:
        yield srv
    finally:
        code = srv.stop()
    err = srv.stderr()
    assert code == 0, f"the server exited with {code}:\n{err}"
    assert "Traceback" not in err, err
