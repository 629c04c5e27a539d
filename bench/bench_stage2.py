"""Stage-2 benchmark: exact ṡ0 interval vs the paper's shooting search, and the whole pipeline.

Run: .venv/bin/python bench/bench_stage2.py   (prints; never gates)
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from engine.params import Scenario
from engine.pipeline import analyze
from engine.stage2 import coefficients, exact_interval, shooting_interval


def median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def main() -> None:
    sc = Scenario()
    a = analyze(sc)
    grid = np.linspace(0, sc.gait.T_crutch, sc.sampling.stage2_grid)
    co = coefficients(a.setup.model, a.setup.path(grid, sc))
    bounds = (sc.bounds.tau5_max, sc.bounds.f6_max)
    exact_ms = median_ms(lambda: exact_interval(co, bounds), 50)
    t0 = time.perf_counter()
    shoot = shooting_interval(co, bounds)
    shoot_ms = 1e3 * (time.perf_counter() - t0)
    exact, _ = exact_interval(co, bounds)
    print(f"path grid: {grid.size} points over s in [0, {sc.gait.T_crutch:.3f}] s")
    print(f"exact interval   : {exact_ms:8.3f} ms  [{exact.lo:.6f}, {exact.hi:.6f}] 1/s")
    print(f"shooting interval: {shoot_ms:8.1f} ms  [{shoot.lo:.6f}, {shoot.hi:.6f}] 1/s")
    print(f"speed-up         : {shoot_ms / exact_ms:8.0f} x")
    print(
        f"agreement        : |dlo| = {abs(shoot.lo - exact.lo):.2e}, "
        f"|dhi| = {abs(shoot.hi - exact.hi):.2e}"
    )
    coef_ms = median_ms(lambda: coefficients(a.setup.model, a.setup.path(grid, sc)), 20)
    print(f"path + coefficients on the grid: {coef_ms:.2f} ms")
    parts = {k: [] for k in a.timing_ms}
    for _ in range(20):
        r = analyze(sc)
        for k, v in r.timing_ms.items():
            parts[k].append(v)
    print("pipeline (median of 20, warm):")
    for k, v in parts.items():
        print(f"  {k:7s}: {statistics.median(v):7.2f} ms")
    print(f"  samples: stage 1 {a.stage1.motion.t.size}, stage 2 {a.stage2.t.size}")


if __name__ == "__main__":
    main()
