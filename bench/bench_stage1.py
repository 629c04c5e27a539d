"""Benchmark: the stage-1 analysis of the paper's scenario, warm.

    .venv/bin/python bench/bench_stage1.py [--runs 200] [--parts]

Times ``stage1_analysis(Scenario())`` (planning, inverse kinematics and the constrained inverse
dynamics of eqs. 19–22 at 1 kHz) after one warm-up call and prints the median and the spread of
``--runs`` calls (wall clock and process CPU time) with the sample count. ``--parts`` also times
the inverse kinematics (``stage1_motion``) and the dynamics on a given motion separately.
Target: ≤ 5 ms median on the 2-core development machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.model import full_model  # noqa: E402  (after the path set-up above)
from engine.params import Scenario  # noqa: E402
from engine.stage1 import stage1_analysis, stage1_motion  # noqa: E402


def measure(fn: Callable[[], object], runs: int) -> tuple[list[float], list[float]]:
    """Wall-clock and CPU seconds of ``runs`` calls after one warm-up call."""
    fn()
    wall, cpu = [], []
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return wall, cpu


def report(name: str, wall: list[float], cpu: list[float]) -> None:
    q = statistics.quantiles(wall, n=10)
    print(
        f"{name:34s} median {1e3 * statistics.median(wall):7.2f} ms   "
        f"p10 {1e3 * q[0]:7.2f}   p90 {1e3 * q[-1]:7.2f}   min {1e3 * min(wall):7.2f}   "
        f"cpu median {1e3 * statistics.median(cpu):7.2f} ms"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="timed calls (≥ 50)")
    ap.add_argument("--parts", action="store_true", help="also time IK and dynamics alone")
    args = ap.parse_args()
    runs = max(args.runs, 50)
    sc = Scenario()
    result = stage1_analysis(sc)
    n = result.motion.t.size
    print(
        f"stage 1 of the paper's scenario: {n} samples at {sc.sampling.rate_hz:g} Hz "
        f"({result.motion.t[0]:.2f}..{result.motion.t[-1]:.2f} s), {runs} warm runs"
    )
    report("stage1_analysis(Scenario())", *measure(lambda: stage1_analysis(sc), runs))
    if args.parts:
        model = full_model(sc)
        motion = stage1_motion(sc, model=model)
        report(
            "  stage1_motion (plan + IK)", *measure(lambda: stage1_motion(sc, model=model), runs)
        )
        report(
            "  stage1_analysis(motion, model)",
            *measure(lambda: stage1_analysis(sc, motion, model), runs),
        )
        report("  full_model", *measure(lambda: full_model(sc), runs))


if __name__ == "__main__":
    main()
