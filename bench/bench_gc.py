"""Garbage-collection pauses in the analysis service: the time of new analyses (cache misses
through ``app.services.analysis``, as the page and the REST API run them) with CPython's
automatic collection alone and with one ``gc.freeze()`` after start-up
(``app.gc_policy.freeze_startup_objects``, what the app does), in turns.

    python bench/bench_gc.py [--n 80] [--repeat 1]
    python bench/bench_gc.py --startup [--n 400]

Prints p50 / p95 / max per policy and the full-collection pauses inside requests
(gc.callbacks), then what one full collection costs with the cache filled: traversing
everything, and after the survivors were frozen. This warms the analysis before it freezes.

``--startup`` compares the server's start-up freeze as it was and as it is, each in a fresh
interpreter: the freeze before the first request, and after ``app.main.first_request``. Each
then makes ``--n`` page changes (analysis, page payload, scene frames) and prints the full
collections inside them and the objects the collector tracks at the end.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.gc_policy import freeze_startup_objects  # noqa: E402
from app.services import CACHE, analysis, resolve_scenario  # noqa: E402


@contextlib.contextmanager
def full_collections() -> Iterator[list[float]]:
    """The pauses [ms] of the full (generation-2) collections while the block runs."""
    pauses: list[float] = []
    t_start = [0.0]

    def watch(phase: str, info: dict) -> None:
        if info["generation"] != 2:
            return
        if phase == "start":
            t_start[0] = time.perf_counter()
        else:
            pauses.append(1e3 * (time.perf_counter() - t_start[0]))

    gc.callbacks.append(watch)
    try:
        yield pauses
    finally:
        gc.callbacks.remove(watch)


def run(n: int, offset: float) -> tuple[list[float], list[float]]:
    times = []
    with full_collections() as pauses:
        for i in range(n):
            sc = resolve_scenario({"body": {"M4": round(offset + 0.05 * i, 6)}})
            t0 = time.perf_counter()
            analysis(sc)
            times.append(1e3 * (time.perf_counter() - t0))
            time.sleep(0.01)  # a client's think time shorter than the idle threshold
    return times, pauses


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q * (len(xs) - 1)))]


def startup(when: str, n: int) -> None:
    """One fresh interpreter's start-up freeze ``when`` ("before" the first request or
    "after" it, ``app.main.first_request``), then ``n`` page changes (``--startup``)."""
    from app.main import first_request
    from app.scene.frames import build_frames
    from app.web.sessions import payload_of

    freeze_startup_objects(first_request if when == "after" else None)
    with full_collections() as pauses:
        for i in range(n):
            sc = resolve_scenario({"body": {"M4": round(3.0 + 0.01 * i, 6)}})
            entry = CACHE.entry(sc)[0]
            payload_of(entry)[0].body()
            build_frames(entry.analysis)
    gc.collect(1)  # the young garbage, not a full pass
    took = f" ({', '.join(f'{p:.0f}' for p in pauses)} ms)" if pauses else ""
    print(
        f"freeze {when:6s} the first request: {len(pauses)} full collections in {n} page "
        f"changes{took}; {len(gc.get_objects())} objects tracked at the end",
        flush=True,
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=80)
    ap.add_argument("--repeat", type=int, default=1, help="rounds of all policies (in turn)")
    ap.add_argument("--startup", action="store_true", help="the start-up freeze, as it was and is")
    ap.add_argument("--_startup", choices=("before", "after"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args._startup:
        startup(args._startup, args.n)
        return 0
    if args.startup:
        for when in ("before", "after"):
            cmd = [sys.executable, __file__, "--_startup", when, "--n", str(args.n)]
            subprocess.run(cmd, check=True)
        return 0
    analysis(resolve_scenario({}))  # warm
    policies = (("automatic", False), ("freeze", True))
    for r in range(args.repeat):
        for k, (label, policy) in enumerate(policies):
            offset = 5.0 + 4.0 * (r * len(policies) + k)  # new scenarios: every request a miss
            CACHE.clear()
            gc.collect()
            if policy:
                freeze_startup_objects()
            try:
                times, pauses = run(args.n, offset)
            finally:
                gc.unfreeze()
            print(
                f"{label:9s}: analysis p50 {statistics.median(times):6.1f} ms  p95 "
                f"{pct(times, 0.95):6.1f} ms  max {max(times):6.1f} ms; full collections "
                f"during requests: {len(pauses)} ({', '.join(f'{p:.0f}' for p in pauses)} ms)",
                flush=True,
            )
    t0 = time.perf_counter()
    gc.collect()
    full = 1e3 * (time.perf_counter() - t0)
    gc.freeze()
    try:
        analysis(resolve_scenario({"body": {"M4": 4.0}}))  # one more request's worth
        t0 = time.perf_counter()
        gc.collect()
        thawed = 1e3 * (time.perf_counter() - t0)
    finally:
        gc.unfreeze()
    print(
        f"idle collection, cache filled ({CACHE.misses} analyses): {full:.0f} ms traversing all,"
        f" {thawed:.1f} ms after freezing the survivors"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
