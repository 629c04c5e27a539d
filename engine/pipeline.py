"""One call from a scenario to every result: stage 1, stage 2, the lift-off region.

``analyze(scenario) -> Analysis`` (``engine.results``); ``Analysis.to_dict()`` is the JSON
contract the REST API and the browser app serve.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Iterable

import numpy as np

from .conflict import conflict
from .cycle import analyze_cycle, cycle_energy
from .drives import Limits, limits
from .errors import ReachabilityError
from .model import ChainModel, full_model
from .params import Drives, Scenario
from .region import region_analysis
from .results import ALL_PARTS, PARTS, Analysis
from .sizing import Sizing, size_step
from .stage1 import Stage1Result, stage1_analysis
from .stage2 import (
    DemandMotion,
    GridSolution,
    Stage2Result,
    Stage2Setup,
    demand_motion,
    stage2_setup,
    stage2_solution,
)


@functools.cache
def _no_drives() -> Drives:
    """``Drives()``: built once, its check reads the catalogue's preset names."""
    return Drives()


def sizing_of(
    user: Scenario,
    lim: Limits,
    setup: Stage2Setup,
    model: ChainModel,
    s1: Stage1Result,
    s2: Stage2Result,
    on_grid: GridSolution,
) -> Sizing:
    """``engine.sizing.size_step`` of the analysed step: the user's scenario ``user`` and its
    ``lim`` (``engine.drives.limits``: the stages ran on ``lim.scenario``). When stage 2 has no
    trajectory under the drives' limits, the plan's demand under the user's bounds (and
    ``joints.lumbar.torque_max``) and without the drives' speed limits is sized instead (the
    leg torques kept for the check; ``stage2_trajectory = "bounds"``, not executable; N-DR3),
    on the analysis' own path grid
    ``on_grid`` (its coefficients, eq. (27)'s solution and the feet bounds are reused)."""
    sized: Stage2Result | DemandMotion | None = s2
    scope = "limits" if s2.has_trajectory else None
    if not s2.has_trajectory and lim.drives:
        eff = lim.scenario
        leg_max = eff.bounds.leg_torque_max
        if eff.options.stage2_time_law == "passive" and on_grid.co.damping is None and on_grid.geo:
            # eq. (27)'s law on the grid: only what the sizing reads (``demand_motion``)
            bounds = (user.bounds.tau5_max, user.bounds.f6_max)
            sized = demand_motion(eff, setup, model, on_grid, bounds, leg_max)
        else:
            demand = dataclasses.replace(
                eff,
                bounds=dataclasses.replace(user.bounds, leg_torque_max=leg_max),
                joints=user.joints,  # the lumbar motor's own bound, not its drive's (N-DR8)
                drives=_no_drives(),  # no speed limits in the interval (the armature stays)
            )
            sized, _ = stage2_solution(
                demand, setup, model, open_loop=False, details=False, grid_of=on_grid
            )
        scope = "bounds" if sized is not None and sized.has_trajectory else None
    return size_step(user, lim, s1, sized, scope)


def analyze(sc: Scenario, *, parts: Iterable[str] = ALL_PARTS) -> Analysis:
    """Stage 1 (eqs. 19–22), stage 2 (eqs. 23–29, with the feet under ``whole_body``), the
    sizing of every actuator (``engine.sizing``; the chosen drives' peaks replace ``bounds.*``,
    N-DR3; right after stage 2, whose grid solution its demand run reuses), the separation
    region (eqs. 30–32), stage 3 and the cycle (``engine.cycle``, MODEL.md N-S3; a stage-3
    plan out of reach is kept as ``stage3_unreachable``), with the optional ``parts``
    (``engine.results.PARTS``: the eq. (29) simulation, the conflict drawing, the consistency
    raster, the details; default all of them, the full result). No verdict and no summary key
    outside ``SUMMARY_NEEDS`` depends on them; a part left out is computed nowhere else, so
    every value is the same either way.
    Raises ``ValueError`` naming an unknown part."""
    parts = frozenset(parts)
    if not parts <= ALL_PARTS:
        unknown = ", ".join(sorted(parts - ALL_PARTS))
        raise ValueError(f"unknown analysis parts: {unknown}; known: {', '.join(PARTS)}")
    details = "details" in parts
    clock = time.perf_counter
    t0 = clock()
    user, lim = sc, limits(sc)
    sc = lim.scenario  # the chosen drives' peaks in place of bounds.* (MODEL.md N-DR3)
    model = full_model(sc)
    s1 = stage1_analysis(sc, model=model, details=details)
    t1 = clock()
    setup = stage2_setup(sc, s1.motion.q[-1], model, s1.motion.qd[-1])
    s2, on_grid = stage2_solution(
        sc, setup, model, open_loop="simulation" in parts, details=details
    )
    clash = conflict(sc, setup, model, s2, on_grid) if "conflict" in parts else None
    t2 = clock()
    # the sizing's demand run while stage 2's grid solution is fresh in the caches
    sizing = sizing_of(user, lim, setup, model, s1, s2, on_grid)
    t3 = clock()
    rest = np.zeros(3)
    tau4 = 0.0  # the lumbar torque at t0: fig. 12 is the slice at it (N-J13)
    if s2.has_trajectory:
        q0, point = s2.q[0], (float(s2.tau5[0]), float(s2.f6[0]))
        tau4 = float(s2.tau4[0]) if s2.tau4.size else 0.0
        qd0 = s2.qd[0] if sc.options.region_velocity == "planned" else rest
        iv = s2.interval if s2.trajectory_scope == sc.options.stage2_contacts else s2.welded
        segment = None
        if s2.P0 is not None and s2.Q0 is not None and iv.lo is not None and iv.hi is not None:
            segment = np.array([s2.P0 * iv.lo**2 + s2.Q0, s2.P0 * iv.hi**2 + s2.Q0])
    else:
        q0 = setup.path(np.array([setup.plan.s0]), sc).q[0]
        qd0, point, segment = rest, None, None
    box = (sc.bounds.tau5_max, sc.bounds.f6_max)
    region = region_analysis(
        setup.model,
        q0,
        qd0,
        sc.friction.mu_crutch,
        box,
        point,
        segment,
        sc.options.region_velocity,
        raster="raster" in parts,
        tau4=tau4,
    )
    t4 = clock()
    # Stage 3 and the cycle (MODEL.md N-S3): after everything stages 1-2 need, changing none.
    s3 = cy = unreachable = None
    try:
        s3, cy = analyze_cycle(sc, model, s1, setup, s2)
    except ReachabilityError as exc:
        unreachable = exc
    if s3 is not None and cy is not None and sizing is not None:
        cy = dataclasses.replace(cy, energy=cycle_energy(user, s3, sizing, cy.step_length))
    t5 = clock()
    timing = {
        "stage1": 1e3 * (t1 - t0),
        "stage2": 1e3 * (t2 - t1),
        "region": 1e3 * (t4 - t3),
        "stage3": 1e3 * (t5 - t4),  # with the cycle's energy
        "sizing": 1e3 * (t3 - t2),
        "total": 1e3 * (t5 - t0),
    }
    return Analysis(
        scenario=user,
        model=model,
        stage1=s1,
        setup=setup,
        stage2=s2,
        region=region,
        timing_ms=timing,
        conflict=clash,
        parts=parts,
        stage3=s3,
        cycle=cy,
        stage3_unreachable=unreachable,
        sizing=sizing,
        bounds_applied=sc,
    )
