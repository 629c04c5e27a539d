"""What gzip costs and saves on loopback: each answer fetched with and without
``Accept-Encoding: gzip`` from the same uvicorn server in one run, per gzip level.

    .venv/bin/python bench/bench_gzip.py [--levels 1,6,9] [--n 30]

For each level a server (``app.main:create_app``, ``EXOCRUTCH_GZIP_LEVEL``) runs in a
subprocess; a keep-alive ``http.client`` connection fetches, alternately, the identity and the
gzip answer of the full analysis (cached, 1.45 MB), a decimated one, the page's plotly.min.js
and the health answer (under ``gzip_min_bytes``: never compressed), inflating the gzip body as
a browser would. Prints bytes, p50 time per request (fetch + inflate) and the ratios gzip /
identity of the same run. On loopback the bytes cost nothing, so the ratio > 1 is the CPU
price; over a network the saved bytes pay for it (1 MB at 100 Mbit/s is 80 ms).
"""

from __future__ import annotations

import argparse
import http.client
import os
import socket
import statistics
import subprocess
import sys
import time
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TARGETS = (
    ("analysis", "POST", "/api/v1/analysis"),
    ("analysis ?decimate=10", "POST", "/api/v1/analysis?decimate=10"),
    ("plotly.min.js", "GET", "/vendor/plotly.min.js"),
    ("health", "GET", "/api/v1/health"),
)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def fetch(
    conn: http.client.HTTPConnection, method: str, path: str, gzip: bool
) -> tuple[float, int, int]:
    """(ms to fetch and inflate, bytes on the wire, bytes of the answer)."""
    headers = {"Accept-Encoding": "gzip" if gzip else "identity"}
    if method == "POST":
        headers["Content-Type"] = "application/json"
    t0 = time.perf_counter()
    conn.request(method, path, body=b"{}" if method == "POST" else None, headers=headers)
    r = conn.getresponse()
    wire = r.read()
    body = (
        zlib.decompress(wire, 16 + zlib.MAX_WBITS)
        if r.getheader("Content-Encoding") == "gzip"
        else wire
    )
    ms = 1e3 * (time.perf_counter() - t0)
    assert r.status == 200, (path, r.status)
    return ms, len(wire), len(body)


def serve(level: int, port: int) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "EXOCRUTCH_GZIP_LEVEL": str(level)}
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "uvicorn",
            "app.main:create_app",
            "--factory",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--log-level",
            "warning",
            "--no-access-log",
        ],
        cwd=ROOT,
        env=env,
    )
    deadline = time.time() + 60
    while True:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return server
        except OSError:
            if time.time() > deadline:
                server.kill()
                raise
            time.sleep(0.1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--levels", default="1,6,9")
    ap.add_argument("--n", type=int, default=30, help="requests per answer and encoding")
    args = ap.parse_args()
    for level in map(int, args.levels.split(",")):
        port = free_port()
        server = serve(level, port)
        try:
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
            print(f"gzip level {level}:")
            for label, method, path in TARGETS:
                for gz in (False, True):  # warm: the cache and the first compression
                    fetch(conn, method, path, gz)
                times: dict[bool, list[float]] = {False: [], True: []}
                sizes: dict[bool, int] = {}
                for _ in range(args.n):
                    for gz in (False, True):
                        ms, wire, size = fetch(conn, method, path, gz)
                        times[gz].append(ms)
                        sizes[gz] = wire
                ident, gzip = (statistics.median(times[g]) for g in (False, True))
                print(
                    f"  {label:22s} {size / 1e3:8.1f} kB → {sizes[True] / 1e3:8.1f} kB "
                    f"(× {sizes[True] / sizes[False]:.2f})   identity {ident:7.2f} ms  gzip "
                    f"{gzip:7.2f} ms (× {gzip / ident:.2f}, +{gzip - ident:.2f} ms)",
                    flush=True,
                )
            conn.close()
        finally:
            server.terminate()
            server.wait(timeout=30)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
