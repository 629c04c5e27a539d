"""gzip: answers of at least ``gzip_min_bytes`` are compressed for a client that accepts it,
and decompress to the identity answer; small answers, zip files and clients that do not
accept gzip get the bytes as they are."""

from __future__ import annotations

import gzip
import io
import zipfile

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app

LIGHT = {"sampling": {"rate_hz": 200}}
GZIP, IDENTITY = {"Accept-Encoding": "gzip"}, {"Accept-Encoding": "identity"}


def _raw(
    client: TestClient, method: str, path: str, headers: dict, status: int = 200, **kw
) -> tuple[dict, bytes]:
    """Headers and the bytes on the wire (httpx would inflate ``.content``)."""
    with client.stream(method, path, headers=headers, **kw) as r:
        assert r.status_code == status, r.read()
        return dict(r.headers), b"".join(r.iter_raw())


def test_a_large_answer_is_gzip_and_inflates_to_the_identity_answer(client: TestClient) -> None:
    h_id, plain = _raw(client, "POST", "/api/v1/analysis", IDENTITY, json=LIGHT)
    h_gz, packed = _raw(client, "POST", "/api/v1/analysis", GZIP, json=LIGHT)
    assert "content-encoding" not in h_id and int(h_id["content-length"]) == len(plain)
    assert h_gz["content-encoding"] == "gzip" and "accept-encoding" in h_gz["vary"].lower()
    assert gzip.decompress(packed) == plain
    assert len(packed) < 0.5 * len(plain)  # numbers as text: ~0.43 at level 1
    assert h_gz["x-cache"] == "hit" and "server-timing" in h_gz  # headers pass through


def test_small_answers_and_zip_files_are_sent_as_they_are(client: TestClient) -> None:
    h, body = _raw(client, "GET", "/api/v1/health", GZIP)
    assert len(body) < 1000 and "content-encoding" not in h
    h, body = _raw(client, "POST", "/api/v1/export?format=csv", GZIP, json=LIGHT)
    assert "content-encoding" not in h and len(body) > 1000  # a zip is compressed already
    assert "stage1.csv" in zipfile.ZipFile(io.BytesIO(body)).namelist()


def test_an_error_body_over_the_threshold_is_compressed_too() -> None:
    with TestClient(create_app(Settings(gzip_min_bytes=50))) as c:
        h, body = _raw(c, "POST", "/api/v1/analysis", GZIP, 422, json={"gait": {"d": -1}})
    assert h["content-encoding"] == "gzip"
    assert b'"loc":["body","gait","d"]' in gzip.decompress(body)


@pytest.mark.parametrize(("level", "min_bytes"), [(0, 1000), (1, 10**8)])
def test_settings_turn_it_off(level: int, min_bytes: int) -> None:
    with TestClient(create_app(Settings(gzip_level=level, gzip_min_bytes=min_bytes))) as c:
        h, body = _raw(c, "POST", "/api/v1/analysis", GZIP, json=LIGHT)
    assert "content-encoding" not in h and int(h["content-length"]) == len(body)
