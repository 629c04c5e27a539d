"""One call from a scenario to every result: stage 1, stage 2, the lift-off region.

``analyze(scenario) -> Analysis``; ``Analysis.to_dict()`` is the JSON contract the REST API and
the browser app serve (see ``engine.results``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .model import ChainModel, full_model
from .params import Scenario
from .region import RegionResult, region_analysis
from .stage1 import Stage1Result, stage1_analysis
from .stage2 import Stage2Result, Stage2Setup, stage2_analysis, stage2_setup

#: The paper's reported values, carried beside ours (eq. 22, figs. 8, 11, 12, the stage-1 text).
PAPER = {
    "mu_crutch": 0.2878,
    "mu_foot": 0.1197,
    "lambda_n_positive": True,
    "stage1_peak_fraction_of_smallest_bound": 0.01,
    "stage2_within_bounds": True,
    "region_inside": True,
    "mobility": [
        {"stage": 1, "dof": 7, "actuated": 7},
        {"stage": 2, "dof": 7, "actuated": 6},
        {"stage": 3, "dof": 6, "actuated": 6},
    ],
}


@dataclass(frozen=True)
class Analysis:
    """The whole analysis of one scenario; ``timing_ms`` per part."""

    scenario: Scenario
    model: ChainModel
    stage1: Stage1Result
    setup: Stage2Setup
    stage2: Stage2Result
    region: RegionResult
    timing_ms: dict[str, float]

    def to_dict(self, arrays: bool = False) -> dict:
        """The result JSON contract (plain lists and floats; non-finite values become None);
        ``arrays``: the same with numpy arrays for the lists (NaN for None)."""
        from .results import analysis_to_dict

        return analysis_to_dict(self, arrays)


def analyze(sc: Scenario) -> Analysis:
    """Stage 1 (eqs. 19–22), stage 2 (eqs. 23–29) and the separation region (eqs. 30–32)."""
    clock = time.perf_counter
    t0 = clock()
    model = full_model(sc)
    s1 = stage1_analysis(sc, model=model)
    t1 = clock()
    setup = stage2_setup(sc, s1.motion.q[-1], model)
    s2 = stage2_analysis(sc, setup)
    t2 = clock()
    rest = np.zeros(3)
    if s2.feasible:
        q0, point = s2.q[0], (float(s2.tau5[0]), float(s2.f6[0]))
        qd0 = s2.qd[0] if sc.options.region_velocity == "planned" else rest
        iv = s2.interval
        segment = None
        if s2.P0 is not None and s2.Q0 is not None and iv.lo is not None and iv.hi is not None:
            segment = np.array([s2.P0 * iv.lo**2 + s2.Q0, s2.P0 * iv.hi**2 + s2.Q0])
    else:
        q0 = setup.path(np.array([setup.plan.s0]), sc).q[0]
        qd0, point, segment = rest, None, None
    box = (sc.bounds.tau5_max, sc.bounds.f6_max)
    region = region_analysis(
        setup.model, q0, qd0, sc.friction.mu_crutch, box, point, segment, sc.options.region_velocity
    )
    t3 = clock()
    timing = {
        "stage1": 1e3 * (t1 - t0),
        "stage2": 1e3 * (t2 - t1),
        "region": 1e3 * (t3 - t2),
        "total": 1e3 * (t3 - t0),
    }
    return Analysis(sc, model, s1, setup, s2, region, timing)
