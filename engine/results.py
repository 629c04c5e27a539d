"""Result objects → plain data: the JSON contract of the REST API and the browser app.

Names follow the service contract: ``scenario``, ``mobility``, ``paper``, ``stage1``, ``stage2``,
``region``, ``summary``. Arrays become lists, NaN/inf become None. Units: SI (s, m, rad, N, N·m).
``arrays=True`` gives the same structure with the arrays kept as numpy arrays (NaN where the
lists have None): for consumers that compute with them (the page's figures), without the cost of
a Python float per sample.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import explain
from .conflict import Conflict
from .cycle import Cycle, cycle_verdict
from .errors import ReachabilityError
from .mobility import mobility_table
from .model import ChainModel
from .paper import PAPER
from .params import ACTUATOR_NAMES, JOINT_NAMES, Scenario, scenario_to_dict
from .planning import plan_stage1
from .reasons import Reason, reason
from .region import RegionResult
from .sizing import Sizing
from .stage1 import Stage1Result, extra_motor, has_stopper, stopper_excess
from .stage2 import Interval, Stage2Result, Stage2Setup
from .stage3 import ACTUATOR_NAMES3, JOINT_NAMES3, SUBPHASES, Stage3Result

#: Stage 1's motor beyond eq. (19)'s seven (``stage1.extra_motor``) → its actuator name.
EXTRA_NAMES = {3: ["tau4"], 0: ["tau1l"]}

#: The optional parts of an analysis (``engine.pipeline.analyze(sc, parts=…)``): a single
#: analysis computes every one; a sweep only those that a summary key it keeps needs
#: (``SUMMARY_NEEDS``). No verdict depends on any of them.
PARTS: dict[str, str] = {
    "simulation": "eq. (29): stage 2's open-loop forward simulation (stage2.tip_simulated, "
    "theta4_simulated and their errors)",
    "conflict": "N20: an infeasible stage 2's contradicting ends drawn (stage2.conflict)",
    "raster": "N13: Coulomb mode consistency on a raster of the bound box "
    "(region.consistency.separates; the time-scaling point's modes are always computed)",
    "details": "what only the full result shows: the phase-plane band edges (stage2.phase), "
    "the tip paths, the stage 1 → 2 transition, the times of the ṡ0 interval's limits, the leg "
    "torques of the feet report unless bounds.leg_torque_max is set, cond(Ẽ), the centre of "
    "mass and the tip residual of stage 1",
}
ALL_PARTS = frozenset(PARTS)

#: The summary keys that need an optional part (``PARTS``); every other key is computed by
#: every analysis. A summary leaves out a key whose parts were not computed.
SUMMARY_NEEDS: dict[str, frozenset[str]] = {"tip_error_max_m": frozenset({"simulation"})}


def parts_for(keys: Iterable[str]) -> frozenset[str]:
    """The optional parts that the summary ``keys`` need (``SUMMARY_NEEDS``)."""
    return frozenset().union(*(SUMMARY_NEEDS.get(k, frozenset()) for k in keys))


@dataclass(frozen=True)
class Analysis:
    """The whole analysis of one scenario (``engine.pipeline.analyze``); ``timing_ms`` per part;
    ``parts`` the optional parts computed (``PARTS``; the full result needs every one)."""

    scenario: Scenario
    model: ChainModel
    stage1: Stage1Result
    setup: Stage2Setup
    stage2: Stage2Result
    region: RegionResult
    timing_ms: dict[str, float]
    conflict: Conflict | None = None  # an infeasible stage 2's contradicting ends (N20)
    parts: frozenset[str] = ALL_PARTS
    stage3: Stage3Result | None = None  # MODEL.md N-S3 (None: its plan is out of reach)
    cycle: Cycle | None = None
    stage3_unreachable: ReachabilityError | None = None
    sizing: Sizing | None = None  # every actuator against its drive (engine.sizing, N-DR4)
    bounds_applied: Scenario | None = None  # the scenario the stages ran on (N-DR3)

    def to_dict(self, arrays: bool = False, partial: bool = False) -> dict:
        """The result JSON contract (plain lists and floats; non-finite values become None);
        ``arrays``: the same with numpy arrays for the lists (NaN for None); ``partial``: see
        ``analysis_to_dict``."""
        return analysis_to_dict(self, arrays, partial)

    @property
    def gait_reason(self) -> Reason | None:
        """``gait_verdict`` of this analysis."""
        return gait_verdict(self)

    @property
    def cycle_reason(self) -> Reason:
        """``cycle_reason`` of this analysis (``feasible`` when the whole cycle holds)."""
        return cycle_reason(self)


#: The conditions of the whole step by a stable key, in the order ``gait_verdict`` checks them
#: (a failing one's reason code varies only for ``stage2``).
CONDITIONS = (
    "crutch_contact",
    "foot_contact",
    "crutch_slip",
    "foot_slip",
    "ankle_stopper",
    "stage2",
    "liftoff",
    "drives",
)


def check_conditions(a: Analysis) -> dict[str, Reason | None]:
    """Each condition of ``CONDITIONS`` → None when it holds, else its ``Reason``: stage-1
    contact (λn > 0 at the crutch, then the stance foot), stage-1 friction (the critical μ of
    eq. 22 within the user's, crutch then foot), no ankle past its stopper in stage 1 (N-J10),
    stage 2 under the chosen contact model
    (feasible and executable), lift-off at its start (eq. 32; not guaranteed without a swing),
    the chosen drives (``engine.sizing``; none under ``drives.preset = "none"``, N-DR4)."""
    sc, s1, s2, rg = a.scenario, a.stage1, a.stage2, a.region
    fr = sc.friction
    out: dict[str, Reason | None] = dict.fromkeys(CONDITIONS)
    if not s1.lambda_n_min > 0:
        out["crutch_contact"] = reason(
            "crutch_contact_lost_stage1",
            f"the crutch normal force falls to {s1.lambda_n_min:.4g} N in stage 1",
            explain.contact_lost("crutch", s1.lambda_n_min),
        )
    if not s1.foot_normal_min > 0:
        out["foot_contact"] = reason(
            "foot_contact_lost_stage1",
            f"the stance-foot normal force falls to {s1.foot_normal_min:.4g} N in stage 1",
            explain.contact_lost("foot", s1.foot_normal_min),
        )
    if not s1.mu_crutch <= fr.mu_crutch:
        out["crutch_slip"] = reason(
            "crutch_slip_stage1",
            f"stage 1 needs mu_crutch >= {s1.mu_crutch:.4g} (eq. 22), the scenario has "
            f"friction.mu_crutch = {fr.mu_crutch:.4g}",
            explain.slips("crutch", s1.mu_crutch, fr.mu_crutch),
        )
    if not s1.mu_foot <= fr.mu_foot:
        out["foot_slip"] = reason(
            "foot_slip_stage1",
            f"stage 1 needs mu_foot >= {s1.mu_foot:.4g} (eq. 22), the scenario has "
            f"friction.mu_foot = {fr.mu_foot:.4g}",
            explain.slips("foot", s1.mu_foot, fr.mu_foot),
        )
    out["ankle_stopper"] = stopper_reason(sc, s1.motion.q, s1.motion.t, 1)
    if not (s2.feasible and s2.executable):
        out["stage2"] = s2.reason
    if rg.inside is not True:
        out["liftoff"] = reason(
            "liftoff_not_guaranteed",
            "the time-scaling point (tau5, f6) at t0 is outside the eq. (32) region",
            explain.liftoff(rg.point),
        )
    if a.sizing is not None and a.sizing.drives_ok is False:
        out["drives"] = a.sizing.first_limit
    return out


def gait_verdict(a: Analysis) -> Reason | None:
    """The first failing condition of the whole step (``check_conditions``, in its order);
    None when every one holds."""
    return next((r for r in check_conditions(a).values() if r is not None), None)


#: The conditions of ``CONDITIONS`` that belong to stage 1 (before the heel strike).
STAGE1_CONDITIONS = ("crutch_contact", "foot_contact", "crutch_slip", "foot_slip", "ankle_stopper")


def stopper_check(
    sc: Scenario, q: np.ndarray, t: np.ndarray, stage: int
) -> tuple[float, Reason] | None:
    """How far the motion q (N, ≥ 9) at times t (N,) bends an ankle past its stopper
    (``stage1.stopper_excess`` [rad], > 0 fails; MODEL.md N-J10) with its reason
    ``ankle_past_stopper_stage{stage}``; None without a stopper."""
    ex = stopper_excess(sc, q)
    if ex is None:
        return None
    over, k, joint = ex
    stop = sc.joints.ankles.stop_angle
    detail = (
        f"{joint} reaches {stop + over:.4g} rad at t = {t[k]:.3f} s of stage {stage} "
        f"against joints.ankles.stop_angle = {stop:.4g} rad"
    )
    return over, reason(f"ankle_past_stopper_stage{stage}", detail)


def _within_stoppers(a: Analysis, stage: int) -> bool | None:
    """Whether stage 1's or 3's motion keeps every ankle within its stopper (N-J10); None
    without a stopper or a stage 3."""
    if not has_stopper(a.scenario):
        return None
    m = a.stage1.motion if stage == 1 else (a.stage3.motion if a.stage3 is not None else None)
    check = None if m is None else stopper_check(a.scenario, m.q, m.t, stage)
    return None if check is None else bool(check[0] <= 0)


def stopper_reason(sc: Scenario, q: np.ndarray, t: np.ndarray, stage: int) -> Reason | None:
    """``stopper_check``'s reason when an ankle is past its stopper, else None."""
    check = stopper_check(sc, q, t, stage)
    return check[1] if check is not None and check[0] > 0 else None


def cycle_reason(a: Analysis) -> Reason:
    """The cycle's verdict (``engine.cycle.cycle_verdict``): stage 1, heel strike, stage 2 and
    its lift-off, crutch touchdown, stage 3, closure, the drives — the first failing one."""
    cond = check_conditions(a)
    s2 = next((cond[k] for k in ("stage2", "liftoff") if cond[k] is not None), None)
    unreachable = None
    if a.stage3_unreachable is not None:
        unreachable = reason("plan_unreachable", f"stage 3: {a.stage3_unreachable}")
    stage1 = [cond[k] for k in STAGE1_CONDITIONS]
    stopper = None
    if a.stage3 is not None:
        stopper = stopper_reason(a.scenario, a.stage3.motion.q, a.stage3.motion.t, 3)
    return cycle_verdict(stage1, s2, a.stage3, a.cycle, unreachable, cond.get("drives"), stopper)


def stage3_dict(a: Analysis) -> dict[str, Any] | None:
    """The ``stage3`` part of the result (issue 29 contract), t on the step clock."""
    s3, cy = a.stage3, a.cycle
    if s3 is None or cy is None:
        return None
    m = s3.motion
    t0 = a.stage1.motion.t[-1] + cy.stage_times[1]

    def tn(f: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(f)

    return {
        "t": m.t + t0,
        "q": m.q,
        "qd": m.qd,
        "qdd": m.qdd,
        "tau": s3.tau,
        "actuators": s3.actuators,
        "joint_names": list(JOINT_NAMES3),
        "actuator_names": list(ACTUATOR_NAMES3),
        "subphase": [SUBPHASES[p] for p in s3.phase],
        "crutch_force": tn(s3.crutch_force),
        "front_force": tn(s3.front_force),
        "rear_force": tn(s3.rear_force),
        "rear_cop_x": s3.rear_cop_x,
        "front_cop_x": s3.front_cop_x,
        "mu_crutch": s3.mu_crutch,
        "mu_front": s3.mu_front,
        "mu_rear": s3.mu_rear,
        "contact_ok": s3.contact_ok,
        "within_bounds": s3.within_bounds,
        "feasible": s3.feasible,
        "reason": s3.reason.to_dict(),
        "peak": s3.peak,
        "redundancy": {
            "rule": "max-min contact margin within the actuator bounds, smoothed (N-S3.6)",
            "margin_min_N": s3.resolution.margin,
            "binding": [s3.conditions[i] for i in s3.resolution.binding],
            "feasible_samples": s3.resolution.feasible,
            "smoothing_samples": s3.smoothing_samples,
        },
    }


def _interval(iv: Interval) -> dict[str, Any]:
    return {
        "lo": iv.lo_limit.to_dict() if iv.lo_limit else None,
        "hi": iv.hi_limit.to_dict() if iv.hi_limit else None,
    }


_AS_IS = frozenset((str, int, bool, type(None)))


def _plain(x: Any, arrays: bool = False) -> Any:
    """``x`` with numpy scalars as Python numbers, non-finite floats as None and arrays as lists
    (``arrays``: as C-contiguous arrays, NaN for non-finite). Dispatched on the exact type first:
    the result holds ~1,200 nodes besides two lists of ~900 labels, most of them dicts, floats
    and arrays."""
    t = type(x)
    if t is dict:
        return {k: _plain(v, arrays) for k, v in x.items()}
    if t is float:
        return x if math.isfinite(x) else None
    if t in _AS_IS:
        return x
    if t is list and all(type(v) in _AS_IS for v in x):  # e.g. a label per sample
        return list(x)
    if isinstance(x, np.ndarray):
        finite = x.dtype.kind != "f" or np.isfinite(x).all()
        if arrays:  # C-contiguous (orjson serialises only those; np.where keeps an F order)
            return np.ascontiguousarray(x if finite else np.where(np.isfinite(x), x, np.nan))
        return x.tolist() if finite else [_plain(v) for v in x]
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, dict):
        return {k: _plain(v, arrays) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v, arrays) for v in x]
    return x


def _forces(f: np.ndarray) -> dict[str, Any]:
    return {"tangential": f[:, 0], "normal": f[:, 1]}


def analysis_to_dict(a: Analysis, arrays: bool = False, partial: bool = False) -> dict[str, Any]:
    """The full result; see the module docstring for names, units and ``arrays``. Raises
    ``ValueError`` for an analysis without every optional part (``PARTS``), unless ``partial``:
    then an analysis with at least ``details`` gives the same dict with the fields of the parts
    it left out as it holds them (NaN, None; the summary without their keys), for a view that
    reads none of them (the page's base and the panels that need no such part)."""
    missing = ALL_PARTS - a.parts
    if missing and not (partial and "details" in a.parts):
        need = ", ".join(sorted(missing if not partial else {"details"}))
        raise ValueError(f"the full result needs every part of the analysis; missing: {need}")
    sc, s1, s2, rg = a.scenario, a.stage1, a.stage2, a.region
    m = s1.motion
    iv, wd = s2.interval, s2.welded
    interval = [iv.lo, iv.hi] if iv.feasible else None
    welded = [wd.lo, wd.hi] if wd.feasible else None
    t2 = s2.t + float(m.t[-1]) if s2.t.size else s2.t
    stage1 = {
        "t": m.t,
        "q": m.q,
        "qd": m.qd,
        "qdd": m.qdd,
        "tau": s1.tau,
        "joint_names": list(JOINT_NAMES),
        "actuator_names": list(ACTUATOR_NAMES) + EXTRA_NAMES.get(extra_motor(sc), []),
        "redundancy": None
        if s1.redundancy is None
        else {
            "rule": "crutch normal force at the max-min contact margin within the drive "
            "bounds, smoothed (N-J11, N-S3.6)",
            "motor": EXTRA_NAMES[extra_motor(sc)][0],
            "free_forces": s1.redundancy.z[:, None],
            "margin_min_N": s1.redundancy.margin,
            "feasible_samples": s1.redundancy.feasible,
        },
        "crutch_force": _forces(s1.crutch_force),
        "foot_force": _forces(s1.foot_force),
        "friction_ratio": {"crutch": s1.friction_crutch, "foot": s1.friction_foot},
        "cond": s1.cond,
        "com": s1.com,
        "tip_residual_max_m": float(s1.tip_residual.max()),
        "mu_crutch": s1.mu_crutch,
        "mu_foot": s1.mu_foot,
        "contact_ok": s1.contact_ok,
        "peak": s1.peak,
        "peak_ratio": s1.peak_ratio,
    }
    stage2 = {
        "feasible": s2.feasible,
        "reason": s2.reason.to_dict(),
        "contacts": s2.contacts,
        "ankles": sc.stage2_ankles,
        "executable": s2.executable,
        "trajectory_scope": s2.trajectory_scope,
        "robust": s2.robust,
        "s": s2.s,
        "t": t2,
        "sdot": s2.sdot,
        "sddot": s2.sddot,
        "q": s2.q,
        "qd": s2.qd,
        "qdd": s2.qdd,
        "joint_names": ["theta4", "theta5", "d6"],
        "tau4": s2.tau4,
        "tau4_residual": s2.tau4_residual,
        "tau5": s2.tau5,
        "f6": s2.f6,
        "sdot0_interval": interval,
        "sdot0": s2.sdot0,
        "duration": s2.duration,
        "time_law": s2.time_law,
        "min_duration_s": s2.min_duration_s,
        "interval_limits": _interval(iv),
        "welded_interval": welded,
        "welded_interval_limits": _interval(wd),
        "singular_s": iv.singular_s if iv.singular_s is not None else wd.singular_s,
        "tip_desired": s2.tip_desired,
        "tip_nominal": s2.tip_nominal,
        "tip_simulated": s2.tip_simulated,
        "theta4_simulated": s2.theta4_simulated,
        "tip_error_max_m": s2.tip_error_max,
        "theta4_error_max_rad": s2.theta4_error_max,
        "phase": {
            "s": s2.grid_s,
            "w_lower": s2.w_lower,
            "w_upper": s2.w_upper,
            "w": s2.w_chosen,
            "feet_lower": s2.feet_lower,
            "feet_upper": s2.feet_upper,
        },
        "q_legs": a.setup.q_full_final,
        "feet": s2.feet.to_dict(t2) if s2.feet is not None else None,
        "transition": s2.transition.to_dict() if s2.transition is not None else None,
        "conflict": a.conflict.to_dict(float(m.t[-1])) if a.conflict is not None else None,
    }
    region = {
        "inequalities": [i.to_dict() for i in rg.inequalities],
        "polygon": rg.polygon,
        "point": list(rg.point) if rg.point else None,
        "inside": rg.inside,
        "segment": rg.segment,
        "box": list(rg.box),
        "velocity": rg.velocity,
        "tau4": rg.tau4,
        "degenerate_modes": list(rg.degenerate),
        "consistency": {  # beyond eq. (32): Coulomb mode consistency (MODEL.md N13)
            "tau5": rg.grid_tau5,
            "f6": rg.grid_f6,
            "separates": rg.grid_separates.astype(int) if rg.grid_separates is not None else None,
            "point_modes": rg.point_modes,
            "point_separates": None if rg.point_modes is None else not any(rg.point_modes.values()),
        },
    }
    return _plain(
        {
            "scenario": scenario_to_dict(sc),
            "mobility": mobility_table(sc.joints.lumbar.kind, sc.joints.ankles.kind),
            "paper": PAPER,
            "stage1": stage1,
            "stage2": stage2,
            "region": region,
            "stage3": stage3_dict(a),
            "cycle": a.cycle.to_dict() if a.cycle is not None else None,
            "summary": summary_dict(a),
            "sizing": a.sizing.to_dict() if a.sizing is not None else None,
        },
        arrays,
    )


def _ankle_apex(sc: Scenario) -> dict[str, float]:
    """The swing ankle's true apex (A16): ``t_s`` on the stage-1 clock and ``z_m``; the
    eq. (7) spline's maximum, not its H_ao knot."""
    t, z = plan_stage1(sc).ankle_apex()
    return {"t_s": t, "z_m": z}


def within_bounds(s2: Stage2Result, sc: Scenario) -> bool | None:
    """Stage 2's actuator efforts stay within their bounds (A19, the paper's fig. 11c claim):
    max |τ5| ≤ ``bounds.tau5_max`` and max |f6| ≤ ``bounds.f6_max``, to a relative 1e-9 (the
    time law meets its bounds to rounding); None when stage 2 is infeasible."""
    if not s2.feasible:
        return None
    b, rel = sc.bounds, 1 + 1e-9
    return bool(
        np.nanmax(np.abs(s2.tau5)) <= b.tau5_max * rel
        and np.nanmax(np.abs(s2.f6)) <= b.f6_max * rel
    )


def summary_dict(a: Analysis) -> dict[str, Any]:
    """The ``summary`` of the result: verdicts and scalars only (what a sweep keeps per point);
    the same values ``analysis_to_dict`` carries, built without the arrays. A key whose parts
    ``a`` did not compute (``SUMMARY_NEEDS``) is left out."""
    sc, s1, s2, rg = a.scenario, a.stage1, a.stage2, a.region
    iv, wd = s2.interval, s2.welded
    interval = [iv.lo, iv.hi] if iv.feasible else None
    welded = [wd.lo, wd.hi] if wd.feasible else None
    conditions = check_conditions(a)
    gait = next((r for r in conditions.values() if r is not None), None)  # gait_verdict
    cyc = cycle_reason(a)
    out = _plain(
        {
            "mu_crutch": s1.mu_crutch,
            "mu_foot": s1.mu_foot,
            "lambda_n_min": s1.lambda_n_min,
            "foot_normal_min": s1.foot_normal_min,
            "contact_ok": s1.contact_ok,
            "no_slip_crutch": conditions["crutch_slip"] is None,
            "no_slip_foot": conditions["foot_slip"] is None,
            "within_stoppers_stage1": _within_stoppers(a, 1),
            "within_stoppers_stage3": _within_stoppers(a, 3),
            "stage1_peak": s1.peak,
            "stage1_peak_ratio": s1.peak_ratio,
            "swing_ankle_apex": _ankle_apex(sc),
            "gait_feasible": gait is None,
            "gait_reason": gait.to_dict() if gait is not None else None,
            "stage2_feasible": s2.feasible,
            "stage2_reason": s2.reason.to_dict(),
            "stage2_contacts": s2.contacts,
            "stage2_executable": s2.executable,
            "stage2_trajectory_scope": s2.trajectory_scope,
            "sdot0_interval": interval,
            "welded_sdot0_interval": welded,
            "feet_min_fz_N": s2.feet.min_fz if s2.feet is not None else None,
            "feet_max_friction_ratio": s2.feet.max_friction_ratio if s2.feet is not None else None,
            "sdot0": s2.sdot0,
            "stage2_duration_s": s2.duration,
            "stage2_within_bounds": within_bounds(s2, a.bounds_applied or sc),
            "region_inside": rg.inside,
            "liftoff_by_consistency": None
            if rg.point_modes is None
            else not any(rg.point_modes.values()),
            "tip_error_max_m": s2.tip_error_max,
            "total_mass_kg": sc.total_mass,
            "stage3_feasible": a.stage3.feasible if a.stage3 is not None else None,
            "stage3_reason": a.stage3.reason.to_dict() if a.stage3 is not None else None,
            "walking_speed_mps": a.cycle.speed if a.cycle is not None else None,
            "cadence_per_min": 60.0 / a.cycle.step_time if a.cycle is not None else None,
            "step_time_s": a.cycle.step_time if a.cycle is not None else None,
            "crutch_peak_load_bw": a.cycle.crutch_peak_load_bw if a.cycle is not None else None,
            "cycle_closed": a.cycle.closure.ok if a.cycle is not None else None,
            "cycle_feasible": cyc.code == "feasible",
            "cycle_reason": cyc.to_dict() if cyc.code != "feasible" else None,
            "drives_ok": a.sizing.drives_ok if a.sizing is not None else None,
            "energy_per_step_J": a.sizing.per_step_J if a.sizing is not None else None,
            "energy_per_m_J": a.cycle.energy_per_m_J if a.cycle is not None else None,
            "timing_ms": a.timing_ms,
        }
    )
    return {k: v for k, v in out.items() if SUMMARY_NEEDS.get(k, frozenset()) <= a.parts}
