"""Benchmark of POST /api/v1/analysis (prints; exits 0).

1. Uncached, server side: the default scenario through the app in-process (ASGI, no network),
   the cache cleared before every request, so each one validates, analyses, builds the result
   dict and serialises it. Prints p50/p95 of the request time and of the Server-Timing parts.
2. Cached, on loopback: a real uvicorn server (``app.main:create_app``) in a subprocess, the
   cache warmed with one request, then ``--clients`` client processes (keep-alive; ``http.client``,
   the HTTP layer of urllib, or ``httpx``, which costs the client more CPU on the same cores)
   each sending ``--requests`` identical requests. Prints p50/p95 latency and throughput.

    .venv/bin/python bench/bench_api.py [--uncached 30] [--clients 2] [--requests 500]
                                        [--decimate 1] [--client http.client|httpx]

Targets (the issue): uncached p50 ≤ 50 ms; cached ≥ 500 req/s.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def pct(values: list[float], q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q / 100 * (len(values) - 1))))]


def timing_parts(header: str) -> dict[str, float]:
    out = {}
    for part in header.split(","):
        name, _, dur = part.strip().partition(";dur=")
        out[name] = float(dur)
    return out


def uncached(n: int, decimate: int) -> None:
    from fastapi.testclient import TestClient

    from app import services
    from app.main import create_app

    with TestClient(create_app()) as client:
        client.post("/api/v1/analysis")  # imports, first-call costs
        total, parts, size = [], {"analysis": [], "serialize": []}, 0
        for _ in range(n):
            services.CACHE.clear()
            t0 = time.perf_counter()
            r = client.post(f"/api/v1/analysis?decimate={decimate}")
            total.append(1e3 * (time.perf_counter() - t0))
            assert r.status_code == 200 and r.headers["x-cache"] == "miss"
            for k, v in timing_parts(r.headers["server-timing"]).items():
                parts[k].append(v)
            size = len(r.content)
    print(
        f"uncached, in-process (ASGI), default scenario, decimate={decimate}, n={n}, "
        f"payload {size / 1e6:.2f} MB"
    )
    print(f"  request   p50 {pct(total, 50):7.1f} ms   p95 {pct(total, 95):7.1f} ms")
    for k, v in parts.items():
        print(f"  {k:9} p50 {pct(v, 50):7.1f} ms   p95 {pct(v, 95):7.1f} ms")


def _client(kind: str, port: int, path: str, n: int, start: float, out: mp.Queue) -> None:
    lat = []
    if kind == "httpx":
        import httpx

        c = httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30)

        def post() -> tuple[int, str | None]:
            r = c.post(path)
            r.read()
            return r.status_code, r.headers.get("x-cache")
    else:
        import http.client

        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)

        def post() -> tuple[int, str | None]:
            conn.request("POST", path)
            r = conn.getresponse()
            r.read()
            return r.status, r.getheader("x-cache")

    while time.time() < start:
        time.sleep(0.001)
    for _ in range(n):
        t0 = time.perf_counter()
        status, cache = post()
        lat.append(1e3 * (time.perf_counter() - t0))
        if status != 200 or cache != "hit":
            raise SystemExit(f"unexpected answer {status} X-Cache={cache}")
    out.put(lat)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cached(clients: int, requests: int, decimate: int, kind: str) -> None:
    import httpx

    port = free_port()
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
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    path = f"/api/v1/analysis?decimate={decimate}"
    url = f"http://127.0.0.1:{port}{path}"
    try:
        deadline = time.time() + 60
        while True:
            try:
                r = httpx.post(url, timeout=60)
                break
            except httpx.TransportError:
                if time.time() > deadline:
                    raise
                time.sleep(0.1)
        size = len(r.content)
        out: mp.Queue = mp.Queue()
        start = time.time() + 1.0
        procs = [
            mp.Process(target=_client, args=(kind, port, path, requests, start, out))
            for _ in range(clients)
        ]
        for p in procs:
            p.start()
        lat = [x for _ in procs for x in out.get(timeout=600)]
        wall = time.time() - start
        for p in procs:
            p.join()
    finally:
        server.terminate()
        server.wait(timeout=30)
    print(
        f"cached, uvicorn on loopback, {clients} {kind} client processes × {requests} "
        f"requests, decimate={decimate}, payload {size / 1e6:.2f} MB"
    )
    print(
        f"  latency   p50 {pct(lat, 50):7.2f} ms   p95 {pct(lat, 95):7.2f} ms   "
        f"mean {statistics.fmean(lat):.2f} ms"
    )
    print(
        f"  throughput {len(lat) / wall:7.0f} req/s  ({len(lat)} requests in {wall:.2f} s, "
        f"{len(lat) * size / wall / 1e6:.0f} MB/s)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--uncached", type=int, default=30, help="uncached requests")
    ap.add_argument("--clients", type=int, default=2, help="client processes (cached)")
    ap.add_argument("--requests", type=int, default=500, help="requests per client (cached)")
    ap.add_argument("--decimate", type=int, default=1, help="?decimate=N of every request")
    ap.add_argument(
        "--client",
        choices=("http.client", "httpx"),
        default="http.client",
        help="HTTP client of the load processes",
    )
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    if args.uncached:
        uncached(args.uncached, args.decimate)
    if args.requests:
        cached(args.clients, args.requests, args.decimate, args.client)


if __name__ == "__main__":
    main()
