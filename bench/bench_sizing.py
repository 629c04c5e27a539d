"""Benchmark: the pipeline with and without the sizing (issue 28), in one run (prints; exits 0).

Each round analyses the scenario twice, interleaved: ``engine.pipeline.analyze`` as shipped, and
the same call with ``engine.pipeline.sizing_of`` replaced by a stub returning None (no sizing,
no demand run of stage 2), so both see the same machine load; the order alternates round by
round, after ``WARMUP`` unmeasured rounds. Prints, in CPU time of this process
(the target's figure: the shared machine's load stays out) and in wall-clock time, the medians
and the median of the rounds' ratios with/without. Target: sizing adds ≤ 10 %. Scenarios:
each scenario preset of ``--scenarios`` (``engine.presets``) under each drives preset of
``--drives``.

    .venv/bin/python bench/bench_sizing.py [--rounds 30] [--drives none,mina-v2,myactuator-x15-450]
        [--scenarios "paper,lumbar actuator"]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine import pipeline  # noqa: E402  (after the path)
from engine.params import scenario_from_dict, scenario_to_dict  # noqa: E402
from engine.presets import PRESETS  # noqa: E402

#: Unmeasured rounds per case first: this machine's cores run slower after an idle spell.
WARMUP = 5


def one(sc, sizing: bool) -> tuple[float, float]:
    """One analysis [ms]: wall-clock and this process's CPU time (the machine is shared: CPU
    time leaves the other processes' load out)."""
    real = pipeline.sizing_of
    if not sizing:
        pipeline.sizing_of = lambda *args: None  # type: ignore[assignment]
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        a = pipeline.analyze(sc)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
    finally:
        pipeline.sizing_of = real
    assert (a.sizing is not None) == sizing
    return 1e3 * dt, 1e3 * dc


def _ratio(with_s: list[float], without: list[float]) -> float:
    return statistics.median(a / b for a, b in zip(with_s, without, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--drives", default="none,mina-v2,myactuator-x15-450")
    ap.add_argument("--scenarios", default="paper,lumbar actuator")
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()}")
    for name in args.scenarios.split(","):
        base = scenario_to_dict(PRESETS[name]())
        for preset in args.drives.split(","):
            sc = scenario_from_dict({**base, "drives": {"preset": preset}})
            for _ in range(WARMUP):  # imports, memoised model constants, the CPU's clock
                one(sc, True), one(sc, False)
            runs: dict[bool, list[tuple[float, float]]] = {True: [], False: []}
            for r in range(args.rounds):
                # the order alternates (with, without | without, with): a machine speeding up
                # or slowing down over a case no longer favours the second of each pair
                for sizing in (True, False) if r % 2 == 0 else (False, True):
                    runs[sizing].append(one(sc, sizing))
            (w, wc), (wo, woc) = ([[x[i] for x in runs[k]] for i in (0, 1)] for k in (True, False))
            print(
                f"{name:15s} drives.preset={preset:19s} CPU with sizing "
                f"{statistics.median(wc):7.2f} ms  without {statistics.median(woc):7.2f} ms  "
                f"ratio {_ratio(wc, woc):5.3f} | wall {statistics.median(w):7.2f} / "
                f"{statistics.median(wo):7.2f} ms, ratio {_ratio(w, wo):5.3f}"
            )
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
