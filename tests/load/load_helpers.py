"""Helpers of the load and fault tests and of ``bench/bench_load.py``: the real server as a
subprocess, plain ``http.client`` clients, request mixes, percentiles.

Imported as ``load_helpers`` (pytest puts this folder on ``sys.path``; the benchmark inserts it).
Everything runs on 127.0.0.1.
"""

from __future__ import annotations

import base64
import http.client
import itertools
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import orjson

from app.config import Settings

ROOT = Path(__file__).resolve().parents[2]
ANALYSIS = "/api/v1/analysis"
HEALTH = "/api/v1/health"
#: A client reuses a keep-alive connection only this long [s] after its last answer, 1 s
#: inside the server's idle cut (``Settings.head_timeout_s``), as httpx's ``keepalive_expiry``
#: does: a thread starved past the cut (both cores taken) would otherwise write its next
#: request into a socket the server has already closed and get a BrokenPipeError.
KEEPALIVE_EXPIRY_S = Settings().head_timeout_s - 1.0
#: What writing into a keep-alive connection the server has closed raises. Under a full load
#: the reading thread may still be starved past the cut (a 1.4 MB answer read long after the
#: server sent it), so ``client_loop`` sends such a request again once on a new connection.
STALE = (BrokenPipeError, ConnectionResetError, http.client.RemoteDisconnected)

#: The defaults: after the first request always an ``X-Cache: hit`` (a 1.4 MB answer).
CACHED: dict[str, Any] = {}
#: Cheap uncached analyses: 200 Hz output and a 101-point stage-2 grid (~25 ms of CPU, a
#: 0.28 MB answer); ``uncached(n)`` varies body.M4 by n mg, so every n is a new cache key.
CHEAP_SAMPLING = {"rate_hz": 200.0, "stage2_grid": 101}
#: The heaviest scenario the limits allow (0.3–1 s of compute, an 18 MB answer): the longest
#: stage is 1.44 s, so 13 kHz stays under the 20000-sample cap; the finest stage-2 grid.
EXPENSIVE: dict[str, Any] = {"sampling": {"rate_hz": 13000.0, "stage2_grid": 20001}}

_SERIAL = itertools.count()  # every server starts with an empty cache


def uncached(n: int | None = None) -> dict[str, Any]:
    """A cheap scenario no earlier call of this process asked for (or the ``n``-th one)."""
    n = next(_SERIAL) if n is None else n
    return {"sampling": dict(CHEAP_SAMPLING), "body": {"M4": round(5.0 + 1e-6 * n, 9)}}


def pct(values: list[float], q: float) -> float:
    """The ``q``-th percentile (nearest rank) of ``values``; NaN when empty."""
    if not values:
        return float("nan")
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q / 100 * (len(values) - 1))))]


def rss_mb(pid: int) -> float:
    """Resident set size [MB] of process ``pid`` (``VmRSS`` in ``/proc/<pid>/status``)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmRSS for pid {pid}")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ----------------------------------------------------------------------------- the server


def serve_command(port: int, viser_port: int) -> list[str]:
    """``exocrutch serve`` (the console script next to this Python, else ``-m app.cli``)."""
    script = Path(sys.executable).with_name("exocrutch")
    head = [str(script)] if script.exists() else [sys.executable, "-m", "app.cli"]
    return [
        *head,
        "serve",
        "--host",
        "127.0.0.1",
        "--port",
        str(port),
        "--viser-port",
        str(viser_port),
    ]


@dataclass
class Server:
    """``exocrutch serve`` in a subprocess on two free loopback ports; its stdout and stderr in
    anonymous temporary files (gone with this object)."""

    port: int
    viser_port: int
    env: dict[str, str] = field(default_factory=dict)
    proc: subprocess.Popen | None = None
    _out: Any = field(default_factory=tempfile.TemporaryFile, repr=False)
    _err: Any = field(default_factory=tempfile.TemporaryFile, repr=False)

    @classmethod
    def start(
        cls, port: int, viser_port: int, env: dict[str, str] | None = None, ready_s: float = 60.0
    ) -> Server:
        server = cls(port, viser_port, dict(env or {}))
        full_env = {**os.environ, "PYTHONUNBUFFERED": "1", **server.env}
        server.proc = subprocess.Popen(
            serve_command(port, viser_port),
            cwd=ROOT,
            env=full_env,
            stdout=server._out,
            stderr=server._err,
            stdin=subprocess.DEVNULL,
        )
        try:
            server.wait_ready(ready_s)
        except BaseException:
            server.stop()
            raise
        return server

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    def wait_ready(self, timeout: float) -> None:
        """Until ``GET /api/v1/health`` answers 200 (``RuntimeError`` if the process ends)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert self.proc is not None
            if self.proc.poll() is not None:
                raise RuntimeError(
                    f"the server exited with {self.proc.returncode}:\n{self.stderr()}"
                )
            try:
                if request(self.port, "GET", HEALTH, timeout=2)[0] == 200:
                    return
            except OSError:
                pass
            time.sleep(0.05)
        raise RuntimeError(f"the server did not answer {HEALTH} within {timeout} s")

    def rss_mb(self) -> float:
        return rss_mb(self.pid)

    @staticmethod
    def _text(f: Any) -> str:
        # pread: the child shares the file offset, so seeking would misplace its next writes.
        fd = f.fileno()
        return os.pread(fd, os.fstat(fd).st_size, 0).decode(errors="replace")

    def stdout(self) -> str:
        return self._text(self._out)

    def stderr(self) -> str:
        return self._text(self._err)

    def terminate(self) -> float:
        """SIGTERM; the seconds since, when the caller then waits on ``self.proc``."""
        assert self.proc is not None
        self.proc.send_signal(signal.SIGTERM)
        return time.monotonic()

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGTERM, then SIGKILL after ``timeout`` s; the exit code (negative: a signal)."""
        proc = self.proc
        if proc is None:
            return None
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
        return proc.returncode


# ----------------------------------------------------------------------------- clients


def request(
    port: int,
    method: str,
    path: str,
    body: Any = None,
    timeout: float = 30.0,
    conn: http.client.HTTPConnection | None = None,
    gzip: bool = False,
) -> tuple[int, dict[str, str], bytes]:
    """One request (a JSON body if ``body`` is not None; ``gzip``: accepting gzip, as a
    browser does, the content left compressed); ``(status, headers, content)``.

    With ``conn`` the keep-alive connection is reused (and left open), else a new one is
    closed after the answer."""
    own = conn is None
    c = conn or http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        data = None if body is None else orjson.dumps(body)
        headers = {"Content-Type": "application/json"} if data is not None else {}
        if gzip:
            headers["Accept-Encoding"] = "gzip"
        c.request(method, path, body=data, headers=headers)
        r = c.getresponse()
        content = r.read()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, content
    finally:
        if own:
            c.close()


@dataclass
class Sample:
    """One request of a load run."""

    kind: str  # "cached" or "uncached"
    start: float  # time.monotonic() when sent
    latency_s: float
    status: int | None  # None: no answer (see error)
    cache: str | None = None
    error: str | None = None


def check_analysis(status: int, headers: dict[str, str], content: bytes) -> str | None:
    """Why an analysis answer is not a good one (``None`` if it is): 200, JSON, a summary."""
    if status != 200:
        return f"status {status}: {content[:200]!r}"
    if not headers.get("content-type", "").startswith("application/json"):
        return f"content-type {headers.get('content-type')!r}"
    try:
        data = orjson.loads(content)
    except orjson.JSONDecodeError as exc:
        return f"invalid JSON: {exc}"
    if not isinstance(data, dict) or not isinstance(data.get("summary"), dict):
        return "no summary in the answer"
    return None


def client_loop(
    port: int,
    until: float,
    next_body: Callable[[int], tuple[str, Any]],
    out: list[Sample],
    parse: bool = True,
    max_requests: int | None = None,
    timeout: float = 60.0,
    gzip: bool = False,
) -> None:
    """Post analyses on one keep-alive connection until ``time.monotonic() >= until`` (or
    ``max_requests``); ``next_body(i)`` gives the i-th ``(kind, body)``. Every answer is
    checked (``parse``: also as JSON with a summary) and recorded in ``out``; a broken
    connection is recorded as an error and replaced, a refused one (nobody listens any
    more) is recorded and ends the loop, one idle past ``KEEPALIVE_EXPIRY_S`` is reopened.
    ``gzip``: accept gzip (then ``parse`` must be false)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    i = 0
    answered = time.monotonic()
    try:
        while time.monotonic() < until and (max_requests is None or i < max_requests):
            kind, body = next_body(i)
            i += 1
            t0 = time.monotonic()
            if t0 - answered > KEEPALIVE_EXPIRY_S:
                conn.close()  # the server may have closed it: open a new one (the next connect)
            try:
                try:
                    reused = conn.sock is not None
                    status, headers, content = request(
                        port, "POST", ANALYSIS, body, conn=conn, gzip=gzip
                    )
                except STALE:
                    if not reused:
                        raise
                    # closed by the server while this thread was starved past its idle cut:
                    # sent again once on a new connection, as urllib3 and httpx do
                    conn.close()
                    status, headers, content = request(
                        port, "POST", ANALYSIS, body, conn=conn, gzip=gzip
                    )
            except (OSError, http.client.HTTPException) as exc:
                out.append(
                    Sample(
                        kind, t0, time.monotonic() - t0, None, error=f"{type(exc).__name__}: {exc}"
                    )
                )
                conn.close()
                if isinstance(exc, ConnectionRefusedError):
                    return
                conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
                continue
            answered = time.monotonic()
            dt = answered - t0
            if parse:
                error = check_analysis(status, headers, content)
            else:
                error = None if status == 200 else f"status {status}: {content[:200]!r}"
            out.append(Sample(kind, t0, dt, status, headers.get("x-cache"), error))
    finally:
        conn.close()


def mixed(i: int) -> tuple[str, Any]:
    """Every other request the cached defaults, the others a new cheap scenario."""
    return ("cached", CACHED) if i % 2 == 0 else ("uncached", uncached())


def only_uncached(i: int) -> tuple[str, Any]:
    return "uncached", uncached()


def run_threads(
    port: int,
    clients: int,
    seconds: float | None,
    next_body: Callable[[int], tuple[str, Any]],
    parse: bool = True,
    max_requests: int | None = None,
) -> tuple[list[Sample], float]:
    """``clients`` threads of ``client_loop`` for ``seconds`` (or until each has sent
    ``max_requests``); all samples and the wall time [s]."""
    out: list[Sample] = []
    until = time.monotonic() + (seconds if seconds is not None else 1e9)
    threads = [
        threading.Thread(
            target=client_loop,
            args=(port, until, next_body, out),
            kwargs={"parse": parse, "max_requests": max_requests},
            daemon=True,
        )
        for _ in range(clients)
    ]
    t0 = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out, time.monotonic() - t0


def summarize(samples: list[Sample], wall_s: float, kinds: tuple[str, ...] = ()) -> list[str]:
    """Lines: throughput and p50/p95/max latency, overall and per kind."""
    lines = []
    for kind in ("all", *kinds):
        sel = [s for s in samples if kind == "all" or s.kind == kind]
        ok = [1e3 * s.latency_s for s in sel if s.error is None]
        errors = sum(s.error is not None for s in sel)
        lines.append(
            f"{kind:>8}: {len(sel):5d} requests, {len(sel) / wall_s:7.1f} req/s, "
            f"p50 {pct(ok, 50):7.1f} ms, p95 {pct(ok, 95):7.1f} ms, "
            f"max {max(ok, default=float('nan')):7.1f} ms, {errors} errors"
        )
    return lines


# ----------------------------------------------------------------------------- raw sockets


def raw_socket(port: int, timeout: float = 10.0) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def reset(s: socket.socket) -> None:
    """Close ``s`` abruptly: SO_LINGER 0 makes the kernel send RST instead of FIN."""
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
    s.close()


def post_head(length: int, path: str = ANALYSIS) -> bytes:
    return (
        f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        f"Content-Length: {length}\r\n\r\n"
    ).encode()


def read_response(s: socket.socket) -> tuple[int, bytes]:
    """Status and body of one HTTP/1.1 answer on a raw socket (Content-Length framing)."""
    f = s.makefile("rb")
    status = int(f.readline().split()[1])
    length = 0
    while line := f.readline().strip():
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value)
    return status, f.read(length)


def closed_by_peer(s: socket.socket, timeout: float) -> float | None:
    """Seconds until the server closes ``s`` (reading and discarding), ``None`` if it stays
    open for ``timeout`` s."""
    t0 = time.monotonic()
    while (left := timeout - (time.monotonic() - t0)) > 0:
        s.settimeout(left)
        try:
            if not s.recv(65536):
                return time.monotonic() - t0
        except TimeoutError:
            return None
        except ConnectionResetError:
            return time.monotonic() - t0
    return None


# ----------------------------------------------------------------------------- websockets


def ws_handshake(port: int, path: str, protocol: str | None = None) -> socket.socket:
    """A websocket opened by hand on a raw socket (to drop it at any byte): the socket after
    the server's 101 answer."""
    s = raw_socket(port)
    key = base64.b64encode(os.urandom(16)).decode()
    extra = f"Sec-WebSocket-Protocol: {protocol}\r\n" if protocol else ""
    s.sendall(
        (
            f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
            f"Sec-WebSocket-Version: 13\r\n{extra}\r\n"
        ).encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(4096)
        if not chunk:
            raise ConnectionError(f"websocket {path}: closed during the handshake: {head!r}")
        head += chunk
    if not head.startswith(b"HTTP/1.1 101"):
        raise ConnectionError(f"websocket {path}: {head.splitlines()[0]!r}")
    return s


def ws_frame(payload: bytes, opcode: int = 0x1) -> bytes:
    """One masked client frame (FIN set)."""
    mask = os.urandom(4)
    n = len(payload)
    if n < 126:
        head = bytes([0x80 | opcode, 0x80 | n])
    elif n < 65536:
        head = bytes([0x80 | opcode, 0x80 | 126]) + n.to_bytes(2, "big")
    else:
        head = bytes([0x80 | opcode, 0x80 | 127]) + n.to_bytes(8, "big")
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def viser_camera_message() -> bytes:
    """The first message a viser client sends (its camera): viser runs its connect callbacks,
    and so the pairing with a session, only when it arrives."""
    import msgspec
    from viser import _messages

    msg = _messages.ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(0.0, -3.0, 1.0),
        fov=1.0,
        near=0.01,
        far=100.0,
        image_height=480,
        image_width=640,
        look_at=(0.0, 0.0, 0.5),
        up_direction=(0.0, 0.0, 1.0),
    )
    return msgspec.msgpack.encode(msg.as_serializable_dict())


def viser_protocol() -> str:
    import viser

    return f"viser-v{viser.__version__}"


def session_state(port: int, sid: str) -> dict[str, Any] | None:
    """``GET /api/v1/ui/session/<sid>`` (``None``: no such session)."""
    status, _, content = request(port, "GET", f"/api/v1/ui/session/{sid}", timeout=10)
    return orjson.loads(content) if status == 200 else None


def session_count(port: int) -> int:
    return orjson.loads(request(port, "GET", "/api/v1/ui/sessions", timeout=10)[2])["count"]


def wait_for(predicate: Callable[[], Any], timeout: float, interval: float = 0.05) -> Any:
    """``predicate()`` polled until truthy (returned) or ``timeout`` s (the last value)."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(interval)


class HostileSockets:
    """Slow-loris clients in one background thread: ``half`` sockets that send a request line
    and then one header line a second (never the blank line that ends the head), and
    ``silent`` sockets that send nothing. ``closed_s[i]`` is when (seconds after the start)
    the server closed socket ``i``, ``None`` while it stays open; ``stop()`` closes the rest."""

    def __init__(self, port: int, half: int, silent: int) -> None:
        self.socks = [raw_socket(port) for _ in range(half + silent)]
        self.half = half
        self.closed_s: list[float | None] = [None] * len(self.socks)
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        for s in self.socks[:half]:
            s.sendall(f"POST {ANALYSIS} HTTP/1.1\r\nHost: 127.0.0.1\r\n".encode())
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        line = 0
        while not self._stop.wait(1.0):
            line += 1
            for i, s in enumerate(self.socks):
                if self.closed_s[i] is not None:
                    continue
                try:
                    if i < self.half:
                        s.sendall(f"X-Slow-{line}: {line}\r\n".encode())
                    s.setblocking(False)
                    try:
                        if s.recv(65536) == b"":
                            raise ConnectionResetError
                    except BlockingIOError:
                        pass  # still open, nothing to read
                    finally:
                        s.setblocking(True)
                except OSError:
                    self.closed_s[i] = time.monotonic() - self.t0

    def open_count(self) -> int:
        return sum(c is None for c in self.closed_s)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)
        for s in self.socks:
            s.close()
