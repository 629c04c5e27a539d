"""``python -m engine.verify [PRESET]``: MuJoCo verification tables for a preset scenario
(default ``paper``): stage 1 (eq. 21 and a forward simulation), the stage-2 open-loop replay
and the lift-off region (a 21 × 21 grid of the bound box). Exit status 1 if a check fails."""

from __future__ import annotations

import sys

from ..params import PRESETS
from ..pipeline import analyze
from .liftoff import compare_liftoff
from .report import format_table
from .stage1 import verify_stage1
from .stage2 import verify_stage2


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    name = args[0] if args else "paper"
    if name not in PRESETS:
        print(f"unknown preset {name!r}; known: {', '.join(PRESETS)}", file=sys.stderr)
        return 2
    sc = PRESETS[name]()
    an = analyze(sc)
    reports = [verify_stage1(sc, an.stage1, simulate=True)]
    if an.stage2.feasible:
        reports.append(verify_stage2(sc, an.stage2))
    else:
        print(f"stage 2 infeasible ({an.stage2.reason}): no replay")
    cmp = compare_liftoff(sc, an.region.inequalities, n=21)
    reports.append(cmp.report)
    for r in reports:
        print(format_table(r), end="\n\n")
    for d in cmp.disagreements:
        print(
            "lift-off disagreement:",
            ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items()),
        )
    return 0 if all(r.passed for r in reports) else 1


if __name__ == "__main__":
    raise SystemExit(main())
