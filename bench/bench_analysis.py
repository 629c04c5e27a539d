"""``engine.pipeline.analyze`` on the page's default scenario: a baseline commit's engine against
this working tree's, CPU time per analysis, interleaved in one run.

    python bench/bench_analysis.py [--base main] [--rounds 10] [--count 30]

The series is the page's slider benchmark: ``Scenario()`` with the trunk mass ``body.M4`` at
7.0 + 0.05·i kg, i < ``--count``. The baseline is checked out with ``git worktree add`` in a
temporary directory (removed whatever happens). Each side runs in its own worker process with
its tree as PYTHONPATH and cwd (the worker checks that ``engine`` comes from there), analyses
the series once to warm up (numba's caches, the catalogue) and then, on each request, the whole
series again, reporting its process CPU time (``time.process_time``; the machine is shared, so
the wall clock carries other processes' load). Rounds alternate the order (A B, B A, …).

Printed: each round's CPU ms per analysis for both sides and their ratio, then the medians over
the rounds, the ratio of the medians (working tree / baseline: < 1 is faster now), the median
of the rounds' ratios and each side's fastest round.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: One side's worker: ``sys.argv[1]`` its tree, ``sys.argv[2]`` the series' length. Each line on
#: stdin runs the series once and answers the CPU ms per analysis as JSON.
WORKER = """import dataclasses, json, sys, time
from pathlib import Path
tree, count = Path(sys.argv[1]).resolve(), int(sys.argv[2])
import engine
assert Path(engine.__file__).resolve().is_relative_to(tree), (engine.__file__, tree)
from engine.params import Scenario
from engine.pipeline import analyze
base = Scenario()
series = [
    dataclasses.replace(base, body=dataclasses.replace(base.body, M4=7.0 + 0.05 * i))
    for i in range(count)
]
for sc in series:
    analyze(sc)
print(json.dumps({"ready": engine.__file__}), flush=True)
for _ in sys.stdin:
    c0 = time.process_time()
    for sc in series:
        analyze(sc)
    print(json.dumps({"cpu_ms": 1e3 * (time.process_time() - c0) / count}), flush=True)
"""


class Worker:
    """One side's worker process (``WORKER``) on the tree ``tree``."""

    def __init__(self, tree: Path, count: int) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-c", WORKER, str(tree), str(count)],
            cwd=tree,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONPATH": str(tree)},
        )
        self.engine = self._answer()["ready"]

    def _answer(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"worker exited with {self.proc.wait()}")
        return json.loads(line)

    def series(self) -> float:
        """CPU ms per analysis of one pass over the series."""
        self.proc.stdin.write("run\n")
        self.proc.stdin.flush()
        return self._answer()["cpu_ms"]

    def stop(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def git(*args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="main", help="baseline commit (A)")
    ap.add_argument("--rounds", type=int, default=10, help="passes over the series per side")
    ap.add_argument("--count", type=int, default=30, help="scenarios in the series")
    args = ap.parse_args()
    base = git("rev-parse", "--short", args.base)
    head = git("describe", "--always", "--dirty")
    print(f"A = {base} (git worktree), B = working tree {ROOT} ({head})")
    cpu: dict[str, list[float]] = {"A": [], "B": []}
    with contextlib.ExitStack() as stack:
        tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="bench-analysis-"))
        tree = Path(tmp) / "base"
        git("worktree", "add", "--detach", "-q", str(tree), base)
        stack.callback(
            subprocess.run, ["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT
        )
        workers = {side: Worker(t, args.count) for side, t in (("A", tree), ("B", ROOT))}
        for w in workers.values():
            stack.callback(w.stop)
        print(f"engines: A {workers['A'].engine}, B {workers['B'].engine}")
        for r in range(args.rounds):
            for side in "AB" if r % 2 == 0 else "BA":
                cpu[side].append(workers[side].series())
            a, b = cpu["A"][-1], cpu["B"][-1]
            print(f"round {r + 1:2d}: A {a:6.2f} ms, B {b:6.2f} ms, B/A {b / a:5.3f}", flush=True)
    a, b = statistics.median(cpu["A"]), statistics.median(cpu["B"])
    per_round = statistics.median(y / x for x, y in zip(cpu["A"], cpu["B"], strict=True))
    print(
        f"CPU per analysis, median of {args.rounds} rounds of {args.count}: A {a:.2f} ms, "
        f"B {b:.2f} ms; B/A {b / a:.3f} (median of the rounds' ratios {per_round:.3f}; "
        f"fastest rounds A {min(cpu['A']):.2f}, B {min(cpu['B']):.2f} ms)"
    )


if __name__ == "__main__":
    main()
