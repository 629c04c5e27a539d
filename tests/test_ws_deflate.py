"""The websockets' permessage-deflate level (``app.server.LeveledDeflate``, pgjones/hypercorn#307).

The patch replaces the name hypercorn's websocket handshake constructs its extension from and
makes wsproto's compressor itself, so it holds only for the pinned versions of both: the first
test fails on an upgrade of either, the others check the frames hypercorn's own handshake and
connection then produce: RFC 7692's, at the level asked for, or none at level 0."""

from __future__ import annotations

import importlib.metadata
import math
import re
import zlib
from pathlib import Path

import hypercorn.protocol.ws_stream as ws_stream
import pytest
from hypercorn.protocol.ws_stream import Handshake
from wsproto.events import TextMessage
from wsproto.extensions import PerMessageDeflate

from app.config import Settings
from app.server import install_ws_deflate, server_config

ROOT = Path(__file__).resolve().parents[1]
#: A browser's offer (Chromium sends exactly this).
OFFER = b"permessage-deflate; client_max_window_bits"
#: A message like a page answer: 64 kB of JSON numbers, which level 1 and level 6 pack apart.
TEXT = "[" + ",".join(f"{math.sin(0.013 * k) * 40:.5g}" for k in range(8000)) + "]"


@pytest.fixture(autouse=True)
def _restore(monkeypatch: pytest.MonkeyPatch) -> None:
    """The extension hypercorn makes, as it was before the test."""
    monkeypatch.setattr(ws_stream, "PerMessageDeflate", ws_stream.PerMessageDeflate)


def _pin(name: str) -> str:
    text = (ROOT / "requirements.lock").read_text()
    found = re.search(rf"^{name}==(\S+)", text, re.M)
    assert found, f"{name} is not pinned in requirements.lock"
    return found.group(1)


@pytest.mark.parametrize("name", ["hypercorn", "wsproto"])
def test_the_patched_packages_are_the_pinned_ones(name: str) -> None:
    assert importlib.metadata.version(name) == _pin(name), (
        f"{name} is not the version app.server.LeveledDeflate was written against: check that "
        "hypercorn's handshake still makes ws_stream.PerMessageDeflate() and that wsproto's "
        "PerMessageDeflate still makes its compressor in frame_outbound when _compressor is "
        "None (or use the upstream option, pgjones/hypercorn#307), then update the pins"
    )


def _send() -> tuple[dict[bytes, bytes], bool, bytes]:
    """Hypercorn's handshake of a browser's offer with the extension installed now, then
    ``TEXT`` sent on the connection it makes: its response headers, the frame's RSV1 bit and
    payload."""
    head = [
        (b"connection", b"Upgrade"),
        (b"upgrade", b"websocket"),
        (b"sec-websocket-version", b"13"),
        (b"sec-websocket-key", b"dGhlIHNhbXBsZSBub25jZQ=="),
        (b"sec-websocket-extensions", OFFER),
    ]
    status, headers, connection = Handshake(head, "1.1").accept(None, [])
    assert status == 101
    frame = connection.send(TextMessage(data=TEXT))
    size, at = frame[1] & 0x7F, 2
    assert not frame[1] & 0x80  # a server's frames are not masked
    if size == 126:
        size, at = int.from_bytes(frame[2:4], "big"), 4
    elif size == 127:
        size, at = int.from_bytes(frame[2:10], "big"), 10
    assert frame[0] & 0x8F == 0x81 and len(frame) == at + size  # one final text frame
    return dict(headers), bool(frame[0] & 0x40), frame[at:]


def _deflated(level: int, text: str) -> bytes:
    """RFC 7692 section 7.2.1: a raw deflate stream, sync-flushed, less its 4-byte tail."""
    c = zlib.compressobj(level, zlib.DEFLATED, -15)
    return (c.compress(text.encode()) + c.flush(zlib.Z_SYNC_FLUSH))[:-4]


@pytest.mark.parametrize("level", [1, 6, 9])
def test_frames_are_deflated_at_the_level_installed(level: int) -> None:
    install_ws_deflate(level)
    headers, rsv1, payload = _send()
    assert headers[b"sec-websocket-extensions"].startswith(b"permessage-deflate")
    assert rsv1
    assert payload == _deflated(level, TEXT)
    # what a browser's inflate (a raw stream with the tail put back) reads
    assert zlib.decompressobj(-15).decompress(payload + b"\x00\x00\xff\xff") == TEXT.encode()


def test_level_1_is_not_wsprotos_own_level() -> None:
    """The patch changes something: wsproto's own extension, in the same handshake, makes
    level 6's frames, smaller than level 1's."""
    ws_stream.PerMessageDeflate = PerMessageDeflate
    stock = _send()[2]
    install_ws_deflate(1)
    ours = _send()[2]
    assert stock == _deflated(6, TEXT) and ours == _deflated(1, TEXT)
    assert len(ours) > len(stock)


def test_level_0_declines_the_extension() -> None:
    install_ws_deflate(0)
    headers, rsv1, payload = _send()
    assert b"sec-websocket-extensions" not in headers
    assert not rsv1 and payload == TEXT.encode()


def test_server_config_installs_the_settings_level() -> None:
    server_config(Settings(ws_deflate_level=3), "127.0.0.1", 9)
    assert ws_stream.PerMessageDeflate.level == 3
    assert _send()[2] == _deflated(3, TEXT)
