"""Crutch lift-off at the start of stage 2 checked with a real MuJoCo tip–ground contact.

At the stage-2 start pose (legs and pelvis frozen at the stage-1 final pose, θ4, θ5, d6 from
it, q̇ = 0) a constant (τ5, f6) is applied with τ4 = 0 for a short window. The tip sphere
touches the ground plane (friction μ = ``friction.mu_crutch``, elliptic cone, stiff
solref/solimp, ``engine.export``). A point *separates* when, at the end of the window, the
tip has risen by more than ``rise_tol`` and the contact carries no normal force. MuJoCo's
instantaneous normal force at t = 0 (``mj_forward``) is recorded too.

The engine's permissible region (eq. 32, A20) is an intersection of half-planes
a·τ5 + b·f6 + c ≤ 0, given as dicts ``{"mode", "a", "b", "c"}``; inside it the engine
predicts separation. Distances are measured in bound-normalised coordinates
(τ5/tau5_max, f6/f6_max): signed, negative inside the region, exact (nearest point of the
polygon, not clipped to the bound box).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from ..params import Scenario
from ..stage1 import stage1_motion
from .mj import load, set_state
from .report import Check, Report

JOINTS = ("theta4", "theta5", "d6")
#: Contact experiment settings (see docs/verification.md).
TIMESTEP = 1e-5
WINDOW = 0.005
#: A separating tip must rise this much in the window [m]. Fast sliding in MuJoCo's soft convex
#: contact makes the tip chatter/hover by up to ~1e-5 m (dt-dependent) without leaving the
#: ground, so the threshold sits above that: it detects upward accelerations ≳ 1.6 m/s².
RISE_TOL = 2e-5


@dataclass(frozen=True)
class LiftoffExperiment:
    """MuJoCo's answer at G points: ``tau5``, ``f6`` (G,); ``separated`` (G,) bool;
    ``normal_force0`` (G,) [N] at t = 0; ``rise`` (G,) tip height change at the window's end
    [m]; ``slide`` (G,) tip x change [m]; ``normal_force_end`` (G,) [N]."""

    tau5: np.ndarray
    f6: np.ndarray
    separated: np.ndarray
    normal_force0: np.ndarray
    rise: np.ndarray
    slide: np.ndarray
    normal_force_end: np.ndarray


def _normal_force(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    out = np.zeros(6)
    total = 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, out)
        total += out[0]  # normal component, contact frame
    return total


def liftoff_experiment(
    sc: Scenario,
    tau5: np.ndarray,
    f6: np.ndarray,
    *,
    legs: np.ndarray | None = None,
    pose: np.ndarray | None = None,
    window: float = WINDOW,
    timestep: float = TIMESTEP,
    rise_tol: float = RISE_TOL,
) -> LiftoffExperiment:
    """Apply each (τ5[i], f6[i]) from rest for ``window`` s (``implicitfast``, ``timestep``).

    ``legs`` (θ1l, θ2l, θ3l) and ``pose`` (θ4, θ5, d6) default to the stage-1 final pose."""
    tau5 = np.atleast_1d(np.asarray(tau5, dtype=float))
    f6 = np.atleast_1d(np.asarray(f6, dtype=float))
    if tau5.shape != f6.shape or tau5.ndim != 1:
        raise ValueError(f"tau5 and f6 must be equal 1-D arrays, got {tau5.shape} and {f6.shape}")
    if legs is None or pose is None:
        qf = stage1_motion(sc).q[-1]
        legs = qf[:3] if legs is None else legs
        pose = qf[3:6] if pose is None else pose
    model, data = load(
        sc, frozen_legs=np.asarray(legs, dtype=float), timestep=timestep, integrator="implicitfast"
    )
    a5, a6 = model.actuator("tau5").id, model.actuator("f6").id
    sid = model.site("crutch_tip").id
    steps = max(1, int(round(window / timestep)))
    G = len(tau5)
    sep = np.zeros(G, dtype=bool)
    fn0, rise, slide, fn1 = (np.zeros(G) for _ in range(4))
    for i in range(G):
        mujoco.mj_resetData(model, data)
        set_state(model, data, np.asarray(pose, dtype=float), np.zeros(3), JOINTS)
        data.ctrl[a5], data.ctrl[a6] = tau5[i], f6[i]
        mujoco.mj_forward(model, data)
        fn0[i] = _normal_force(model, data)
        x0, z0 = data.site_xpos[sid][[0, 2]]
        for _ in range(steps):
            mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        x1, z1 = data.site_xpos[sid][[0, 2]]
        fn1[i] = _normal_force(model, data)
        rise[i], slide[i] = z1 - z0, x1 - x0
        sep[i] = rise[i] > rise_tol and fn1[i] <= 0.0
    return LiftoffExperiment(tau5, f6, sep, fn0, rise, slide, fn1)


def _field(ineq: Any, key: str) -> Any:
    return ineq[key] if isinstance(ineq, Mapping) else getattr(ineq, key)


def _as_halfplanes(inequalities: Sequence[Any]) -> tuple[list[str], np.ndarray]:
    """Rows (a, b, c) of dicts ``{mode, a, b, c}`` or objects with those attributes
    (``engine.region.Inequality``)."""
    if len(inequalities) == 0:
        raise ValueError("inequalities: need at least one {mode, a, b, c}")
    modes, rows = [], []
    for k, ineq in enumerate(inequalities):
        try:
            rows.append(
                [float(_field(ineq, "a")), float(_field(ineq, "b")), float(_field(ineq, "c"))]
            )
        except (KeyError, AttributeError, TypeError, ValueError) as exc:
            raise ValueError(f"inequalities[{k}] must have numeric a, b, c; got {ineq!r}") from exc
        try:
            modes.append(str(_field(ineq, "mode")))
        except (KeyError, AttributeError):
            modes.append(str(k))
    return modes, np.array(rows)


def region_distance(
    inequalities: Sequence[Any],
    tau5: np.ndarray,
    f6: np.ndarray,
    scale: tuple[float, float] = (1.0, 1.0),
) -> np.ndarray:
    """Signed Euclidean distance (G,) of the points to the boundary of the region
    {u : a·τ5 + b·f6 + c ≤ 0 for all rows}, in coordinates (τ5/scale[0], f6/scale[1]):
    negative inside, +inf outside an empty region. Exact for a convex polygon (possibly
    unbounded): inside, the nearest line; outside, the nearest feasible line projection or
    vertex."""
    _, H = _as_halfplanes(inequalities)
    A = H[:, :2] * np.asarray(scale, dtype=float)  # rows in normalised coordinates
    norm = np.linalg.norm(A, axis=1)
    if np.any(norm == 0):
        raise ValueError("inequalities: a row with a = b = 0 has no boundary")
    A, c = A / norm[:, None], H[:, 2] / norm
    P = np.stack(
        [np.asarray(tau5, dtype=float) / scale[0], np.asarray(f6, dtype=float) / scale[1]], axis=-1
    )
    s = P @ A.T + c  # signed distances to each line (G, m)
    out = s.max(axis=1)
    feas_tol = 1e-12

    def feasible(x: np.ndarray) -> bool:
        return bool(np.all(A @ x + c <= feas_tol))

    verts = []
    for i, j in itertools.combinations(range(len(A)), 2):
        Mij = A[[i, j]]
        if abs(np.linalg.det(Mij)) > 1e-14:
            v = np.linalg.solve(Mij, -c[[i, j]])
            if feasible(v):
                verts.append(v)
    for g in np.flatnonzero(out > 0):
        p = P[g]
        cands = [np.linalg.norm(p - v) for v in verts]
        for i in range(len(A)):
            foot = p - s[g, i] * A[i]
            if feasible(foot):
                cands.append(abs(s[g, i]))
        out[g] = min(cands) if cands else np.inf
    return out


@dataclass(frozen=True)
class LiftoffComparison:
    """Engine region vs MuJoCo at G grid points. ``predicted``/``observed`` (G,) bool
    (separation); ``distance`` (G,) signed bound-normalised distance to the region boundary
    (negative inside); ``agreement`` the fraction of equal answers; ``disagreements`` one dict
    per differing point; ``experiment`` MuJoCo's raw data; ``report`` a summary."""

    predicted: np.ndarray
    observed: np.ndarray
    distance: np.ndarray
    agreement: float
    disagreements: tuple[dict[str, float], ...]
    experiment: LiftoffExperiment
    report: Report


def compare_liftoff(
    sc: Scenario,
    inequalities: Sequence[Any],
    *,
    tau5: np.ndarray | None = None,
    f6: np.ndarray | None = None,
    n: int = 11,
    band: float = 0.02,
    **experiment: Any,
) -> LiftoffComparison:
    """Grid the bound box (n × n points unless ``tau5``/``f6`` point lists are given), run
    ``liftoff_experiment`` and compare with the engine's half-planes. The report's check
    counts disagreements farther than ``band`` (bound-normalised) from the boundary
    (informational: the engine's "every contact mode infeasible" test may legitimately be
    stricter than a full contact solution)."""
    b = sc.bounds
    if tau5 is None or f6 is None:
        T, F = np.meshgrid(
            np.linspace(-b.tau5_max, b.tau5_max, n), np.linspace(-b.f6_max, b.f6_max, n)
        )
        tau5, f6 = T.ravel(), F.ravel()
    _, H = _as_halfplanes(inequalities)
    tau5, f6 = np.asarray(tau5, dtype=float), np.asarray(f6, dtype=float)
    predicted = np.all(np.outer(tau5, H[:, 0]) + np.outer(f6, H[:, 1]) + H[:, 2] <= 0, axis=1)
    exp = liftoff_experiment(sc, tau5, f6, **experiment)
    dist = region_distance(inequalities, tau5, f6, (b.tau5_max, b.f6_max))
    agree = predicted == exp.separated
    dis = tuple(
        {
            "tau5": float(tau5[i]),
            "f6": float(f6[i]),
            "predicted": bool(predicted[i]),
            "observed": bool(exp.separated[i]),
            "distance": float(dist[i]),
            "normal_force0": float(exp.normal_force0[i]),
            "rise": float(exp.rise[i]),
        }
        for i in np.flatnonzero(~agree)
    )
    far = [d for d in dis if abs(d["distance"]) > band]
    checks = (
        Check("lift-off disagreement fraction", float(1 - agree.mean()), 1.0, None),
        Check(
            f"lift-off disagreements beyond {band:g} of the boundary",
            float(len(far)),
            1.0,
            None,
            relative=False,
        ),
    )
    notes = (
        f"lift-off: {len(tau5)} points, {int(predicted.sum())} predicted / "
        f"{int(exp.separated.sum())} "
        f"observed separating, agreement {agree.mean():.3f}",
    )
    report = Report(
        "lift-off (MuJoCo contact)",
        checks,
        notes,
        {
            "tau5": tau5,
            "f6": f6,
            "predicted": predicted,
            "observed": exp.separated,
            "distance": dist,
        },
    )
    return LiftoffComparison(predicted, exp.separated, dist, float(agree.mean()), dis, exp, report)
