"""Result objects → plain data: the JSON contract of the REST API and the browser app.

Names follow the service contract: ``scenario``, ``mobility``, ``paper``, ``stage1``, ``stage2``,
``region``, ``summary``. Arrays become lists, NaN/inf become None. Units: SI (s, m, rad, N, N·m).
``arrays=True`` gives the same structure with the arrays kept as numpy arrays (NaN where the
lists have None): for consumers that compute with them (the page's figures), without the cost of
a Python float per sample.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .mobility import mobility_table
from .params import JOINT_NAMES, scenario_to_dict
from .stage1 import ACTUATOR_NAMES

if TYPE_CHECKING:
    from .pipeline import Analysis


def _plain(x: Any, arrays: bool = False) -> Any:
    if isinstance(x, np.ndarray):
        finite = x.dtype.kind != "f" or np.isfinite(x).all()
        if arrays:  # C-contiguous (orjson serialises only those)
            return np.ascontiguousarray(x) if finite else np.where(np.isfinite(x), x, np.nan)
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


def analysis_to_dict(a: Analysis, arrays: bool = False) -> dict[str, Any]:
    """The full result; see the module docstring for names, units and ``arrays``."""
    from .pipeline import PAPER

    sc, s1, s2, rg = a.scenario, a.stage1, a.stage2, a.region
    m = s1.motion
    iv = s2.interval
    interval = [iv.lo, iv.hi] if iv.feasible else None
    t_offset = float(m.t[-1])
    stage1 = {
        "t": m.t,
        "q": m.q,
        "qd": m.qd,
        "qdd": m.qdd,
        "tau": s1.tau,
        "joint_names": list(JOINT_NAMES),
        "actuator_names": list(ACTUATOR_NAMES),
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
        "reason": s2.reason,
        "s": s2.s,
        "t": s2.t + t_offset if s2.t.size else s2.t,
        "sdot": s2.sdot,
        "sddot": s2.sddot,
        "q": s2.q,
        "qd": s2.qd,
        "qdd": s2.qdd,
        "joint_names": ["theta4", "theta5", "d6"],
        "tau4": s2.tau4,
        "tau5": s2.tau5,
        "f6": s2.f6,
        "sdot0_interval": interval,
        "sdot0": s2.sdot0,
        "duration": s2.duration,
        "interval_limits": {
            "lo": iv.lo_limit.to_dict() if iv.lo_limit else None,
            "hi": iv.hi_limit.to_dict() if iv.hi_limit else None,
        },
        "singular_s": iv.singular_s,
        "tip_desired": s2.tip_desired,
        "tip_nominal": s2.tip_nominal,
        "tip_simulated": s2.tip_simulated,
        "theta4_simulated": s2.theta4_simulated,
        "tip_error_max_m": s2.tip_error_max,
        "theta4_error_max_rad": s2.theta4_error_max,
        "phase": {"s": s2.grid_s, "w_lower": s2.w_lower, "w_upper": s2.w_upper, "w": s2.w_chosen},
        "q_legs": a.setup.q_full_final,
    }
    region = {
        "inequalities": [i.to_dict() for i in rg.inequalities],
        "polygon": rg.polygon,
        "point": list(rg.point) if rg.point else None,
        "inside": rg.inside,
        "segment": rg.segment,
        "box": list(rg.box),
        "velocity": rg.velocity,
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
            "mobility": mobility_table(),
            "paper": PAPER,
            "stage1": stage1,
            "stage2": stage2,
            "region": region,
            "summary": summary_dict(a),
        },
        arrays,
    )


def summary_dict(a: Analysis) -> dict[str, Any]:
    """The ``summary`` of the result: verdicts and scalars only (what a sweep keeps per point);
    the same values ``analysis_to_dict`` carries, built without the arrays."""
    sc, s1, s2, rg = a.scenario, a.stage1, a.stage2, a.region
    iv = s2.interval
    interval = [iv.lo, iv.hi] if iv.feasible else None
    return _plain({
        "mu_crutch": s1.mu_crutch,
        "mu_foot": s1.mu_foot,
        "lambda_n_min": s1.lambda_n_min,
        "foot_normal_min": s1.foot_normal_min,
        "contact_ok": s1.contact_ok,
        "no_slip_crutch": s1.mu_crutch <= sc.friction.mu_crutch,
        "no_slip_foot": s1.mu_foot <= sc.friction.mu_foot,
        "stage1_peak": s1.peak,
        "stage1_peak_ratio": s1.peak_ratio,
        "stage2_feasible": s2.feasible,
        "stage2_reason": s2.reason,
        "sdot0_interval": interval,
        "sdot0": s2.sdot0,
        "stage2_duration_s": s2.duration,
        "region_inside": rg.inside,
        "liftoff_by_consistency": None
        if rg.point_modes is None
        else not any(rg.point_modes.values()),
        "tip_error_max_m": s2.tip_error_max,
        "total_mass_kg": sc.total_mass,
        "timing_ms": a.timing_ms,
    })
