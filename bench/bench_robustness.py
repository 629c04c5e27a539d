"""Robustness benchmark: closed-loop MuJoCo rollouts of both stages per second, serial vs
K worker processes in the same run (issue 19's target: 200 rollouts ≤ 60 s, ≥ 1.7× on 2).

Run: .venv/bin/python bench/bench_robustness.py [--rollouts N] [--workers K]   (prints)

A rollout = stage 1 (7 actuators, tip contact, 1441 control ticks × 10 physics steps) and
stage 2 (TVLQR, ~184 ticks) closed loop on one sampled plant (10 % masses, 2 % lengths, 5 % COM,
5 ms delay). Each worker builds the nominal plan and the Riccati gains once (initializer, not
timed); serial time is measured on the same machine in the same run, so the ratio is fair even
though absolute times on this shared VM move with the other load (also printed: CPU time).
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from engine.control import ControlSettings
from engine.params import Friction, Options, Scenario
from engine.perturbation import Criteria, Perturbation
from engine.verify.closed_loop import nominal, rollout_stage1, rollout_stage2, sample_plant

SC = Scenario(
    friction=Friction(mu_crutch=2.5, mu_foot=0.6), options=Options(stage2_contacts="legs_welded")
)  # the paper's scope (welded legs)
PERT = Perturbation(mass_error=0.1, length_error=0.02, com_error=0.05)


def warm() -> None:
    nominal(SC, ControlSettings())


def closed_rollout(i: int) -> tuple[bool, float]:
    """Both stages closed loop on plant i; (success, CPU seconds)."""
    c0 = time.process_time()
    nom = nominal(SC, ControlSettings())
    plant = sample_plant(nom, PERT, np.random.default_rng([0, i]))
    ok = all(
        roll(nom, plant, PERT, Criteria(), True).success
        for roll in (rollout_stage1, rollout_stage2)
    )
    return ok, time.process_time() - c0


def run(n: int, workers: int) -> tuple[float, list[tuple[bool, float]]]:
    if workers == 1:
        warm()
        t0 = time.perf_counter()
        out = [closed_rollout(i) for i in range(n)]
        return time.perf_counter() - t0, out
    with ProcessPoolExecutor(workers, initializer=warm) as pool:
        list(pool.map(warm_noop, range(workers)))  # the pool is up and warm
        t0 = time.perf_counter()
        out = list(pool.map(closed_rollout, range(n)))
        return time.perf_counter() - t0, out


def warm_noop(_: int) -> None:
    return None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rollouts", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    n = args.rollouts
    print(
        f"{n} closed-loop rollouts of both stages; {os.cpu_count()} CPUs, "
        f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}"
    )
    serial, out1 = run(n, 1)
    par, outk = run(n, args.workers)
    assert [o[0] for o in out1] == [o[0] for o in outk], "the same plants, the same verdicts"
    cpu = float(np.mean([o[1] for o in out1]))
    print(
        f"serial    : {serial:7.2f} s  {n / serial:6.2f} rollouts/s  "
        f"(CPU {1e3 * cpu:.0f} ms per rollout; success {sum(o[0] for o in out1)}/{n})"
    )
    print(f"{args.workers} workers : {par:7.2f} s  {n / par:6.2f} rollouts/s")
    print(f"speed-up  : {serial / par:7.2f} x   (target >= 1.7 on 2 workers)")
    print(f"load average at the end: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print(
        f"200 rollouts, extrapolated: serial {200 * serial / n:.0f} s, "
        f"{args.workers} workers {200 * par / n:.0f} s (target <= 60 s); "
        f"at the CPU time per rollout on {args.workers} free cores: "
        f"{200 * cpu / args.workers:.0f} s"
    )


if __name__ == "__main__":
    main()
