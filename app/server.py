"""The one server factory: ``exocrutch serve``, the container (whose command is ``exocrutch
serve``) and the browser tests (``app.live``) all run the app through ``server_config`` and
``serve``, so they are configured alike (``tests/test_server.py`` compares them).

The ASGI server is Hypercorn. Uvicorn times a connection out only after a response, so a
client that never finishes its request head holds its connection for ever (issue 30, item 1).
Hypercorn's idle timer (``keep_alive_timeout``) runs from the moment a connection is accepted
until a whole request head has arrived, and again from the end of each response: a silent
socket, a head trickled a line a second and an idle keep-alive connection are all closed
``Settings.head_timeout_s`` after they last had a complete head (``bench/bench_slow_heads.py``
measures it). Hypercorn has no connection limit; ``Settings.max_connections`` bounds the
requests in flight instead (``app.api.limits.InFlightLimit``), which idle sockets never reach.
Hypercorn agrees to permessage-deflate whenever a websocket client offers it, at wsproto's
fixed zlib level 6, with no setting for either (pgjones/hypercorn#307): ``LeveledDeflate`` is
that extension at ``Settings.ws_deflate_level``, put where hypercorn's websocket handshake
takes it from (``install_ws_deflate``; the pinned hypercorn and wsproto,
``tests/test_ws_deflate.py`` guards both).
"""

from __future__ import annotations

import asyncio
import logging
import socket
import sys
import threading
import time
import zlib
from dataclasses import dataclass, field

import hypercorn.protocol.ws_stream
from hypercorn.asyncio import serve as hypercorn_serve
from hypercorn.config import Config
from starlette.types import ASGIApp
from wsproto.extensions import PerMessageDeflate
from wsproto.frame_protocol import FrameDecoder, FrameProtocol, Opcode, RsvBits

from app.api.limits import HostGuard
from app.config import Settings, allowed_hosts


class LeveledDeflate(PerMessageDeflate):
    """wsproto's permessage-deflate with its compressor at zlib level ``level`` (wsproto's own
    is level 6), or declined at level 0. The frames are those of the extension (RFC 7692,
    section 7.2.1); only the effort spent on them differs."""

    level = 6

    def accept(self, offer: str) -> str | bool | None:
        return None if self.level == 0 else super().accept(offer)

    def frame_outbound(
        self,
        proto: FrameDecoder | FrameProtocol,
        opcode: Opcode,
        rsv: RsvBits,
        data: bytes,
        fin: bool,
    ) -> tuple[RsvBits, bytes]:
        # wsproto makes its compressor with the first frame of a message when it has none
        # (none yet, or none kept between messages): this one is made first, at ``level``.
        if self._compressor is None and opcode in (Opcode.TEXT, Opcode.BINARY):
            bits = self.client_max_window_bits if proto.client else self.server_max_window_bits
            self._compressor = zlib.compressobj(self.level, zlib.DEFLATED, -int(bits))
        return super().frame_outbound(proto, opcode, rsv, data, fin)


def install_ws_deflate(level: int) -> None:
    """Every websocket this process's hypercorn accepts from now on deflates at ``level``
    (``LeveledDeflate``; 0 declines the extension). Hypercorn's handshake makes the extension
    it offers as ``ws_stream.PerMessageDeflate()``."""
    hypercorn.protocol.ws_stream.PerMessageDeflate = type(  # type: ignore[misc]
        "LeveledDeflate", (LeveledDeflate,), {"level": level}
    )


def server_config(settings: Settings, host: str, port: int) -> Config:
    """Hypercorn's configuration for the app on ``host:port`` under ``settings`` (and its
    websockets' deflate level, ``install_ws_deflate``)."""
    install_ws_deflate(settings.ws_deflate_level)
    config = Config()
    config.bind = [f"[{host}]:{port}" if ":" in host else f"{host}:{port}"]
    config.keep_alive_timeout = settings.head_timeout_s
    config.graceful_timeout = settings.shutdown_grace_s
    config.h11_max_incomplete_size = settings.max_head_bytes
    config.include_server_header = False
    config.loglevel = "WARNING"
    config.accesslog = None  # writes are logged by the app (app.api.audit)
    return config


def guarded(app: ASGIApp, settings: Settings, host: str) -> ASGIApp:
    """``app`` behind the Host and Origin check (``app.api.limits.HostGuard``): a server's
    concern, so the TestClient-based tests (host ``testserver``) talk to the app itself."""
    return HostGuard(app, allowed_hosts(settings, host))


async def serve(app: ASGIApp, config: Config, stop: asyncio.Event) -> None:
    """Serve ``app`` until ``stop`` is set, then shut down gracefully (open requests get
    ``config.graceful_timeout``, then the app's lifespan shutdown runs)."""
    asyncio.get_running_loop().set_exception_handler(_quiet_cancel)
    await hypercorn_serve(app, config, shutdown_trigger=stop.wait)  # type: ignore[arg-type]


def _quiet_cancel(loop: asyncio.AbstractEventLoop, context: dict) -> None:
    """The loop's exception handler, less the connections cancelled past the graceful
    timeout: Python 3.11's stream server logs each as "Exception in callback" with a
    traceback (``asyncio.streams``' ``connection_made`` callback calls ``task.exception()`` on
    the cancelled task)."""
    if not isinstance(context.get("exception"), asyncio.CancelledError):
        loop.default_exception_handler(context)


@dataclass
class ThreadedServer:
    """``serve`` in a thread of this process with its own event loop (the browser tests and
    benchmarks); ``start()`` returns once the port accepts connections, ``stop()`` ends it."""

    app: ASGIApp
    config: Config
    host: str
    port: int
    _loop: asyncio.AbstractEventLoop | None = field(default=None, repr=False)
    _stop: asyncio.Event | None = field(default=None, repr=False)
    _thread: threading.Thread | None = field(default=None, repr=False)
    _error: BaseException | None = field(default=None, repr=False)

    def _run(self) -> None:
        async def main() -> None:
            self._loop, self._stop = asyncio.get_running_loop(), asyncio.Event()
            await serve(self.app, self.config, self._stop)

        try:
            asyncio.run(main())
        except BaseException as exc:  # reported by start() if it happens before listening
            self._error = exc

    def start(self, timeout: float = 20.0) -> None:
        self._thread = threading.Thread(target=self._run, name="exocrutch-api", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not _accepts(self.host, self.port):
            if time.monotonic() > deadline or not self._thread.is_alive():
                self.stop()
                raise RuntimeError(
                    f"the API server did not start on {self.host}:{self.port}: {self._error!r}"
                )
            time.sleep(0.05)

    def stop(self, timeout: float = 15.0) -> None:
        if self._loop is not None and self._stop is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._stop.set)
        if self._thread is not None:
            self._thread.join(timeout)


def _accepts(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.5):
            return True
    except OSError:
        return False


def install_audit_handler() -> None:
    """Print the audit lines on stderr with their UTC time (once per process)."""
    log = logging.getLogger("exocrutch.audit")
    if log.handlers:
        return
    handler = logging.StreamHandler(sys.stderr)
    formatter = logging.Formatter("%(asctime)s %(message)s", "%Y-%m-%dT%H:%M:%SZ")
    formatter.converter = time.gmtime
    handler.setFormatter(formatter)
    log.addHandler(handler)
    log.setLevel(logging.INFO)
