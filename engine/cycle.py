"""The whole gait cycle (MODEL.md N-S3): stage 3 from the stage-2 end to the next step's
stage-1 start, the closure of the step, the two impacts and the numbers a clinic reads.

Closure (N-S3.7): the stage-3 end, legs swapped l ↔ r (``stage3.MIRROR``) and shifted by the
advance, must equal the next stage-1 start: max |q error| and max |q̇ error| within
``options.closure_tolerance``.

Impacts (N-S3.8), Westervelt & Grizzle's plastic impact map at a fixed pose q: the contacts
that hold after the event (Jacobian J, the crutch tip and the front heel) stop instantly,

    M (q̇⁺ − q̇⁻) = Jᵀ Λ,   J q̇⁺ = 0,                                                 (impact)

so Λ = −(J M⁻¹ Jᵀ)⁻¹ J q̇⁻, q̇⁺ = q̇⁻ + M⁻¹ Jᵀ Λ; the energy lost is ½(q̇⁻ − q̇⁺)ᵀ M (q̇⁻ − q̇⁺)
≥ 0 (Carnot). The impulse must push (Λ_n ≥ 0) and stay in the friction cone at every contact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import clinical, dynamics, kinematics
from .model import ChainModel
from .params import Scenario
from .reasons import Reason, reason
from .sizing import Sizing, column_work
from .stage1 import Stage1Result
from .stage2 import Stage2Result, Stage2Setup
from .stage3 import ACTUATED3, ACTUATOR_NAMES3, MIRROR, Stage3Result, stage3_analysis


@dataclass(frozen=True)
class Impact:
    """One plastic impact (module docstring): ``event``, ``t`` [s, step clock], ``qd_before``
    and ``qd_after`` (n,), ``impulse`` (c, 2) per contact (``contacts``) ground-on-body
    (tangential, normal) [N·s], ``energy_lost`` [J], ``within_friction``, ``at_rest``
    (the plan lands at zero relative velocity: no impulse)."""

    event: str
    t: float
    contacts: tuple[str, ...]
    qd_before: np.ndarray
    qd_after: np.ndarray
    impulse: np.ndarray
    energy_lost: float
    within_friction: bool
    at_rest: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "event": self.event,
            "t": self.t,
            "contacts": list(self.contacts),
            "impulse": {c: self.impulse[i] for i, c in enumerate(self.contacts)},
            "energy_lost_J": self.energy_lost,
            "within_friction": self.within_friction,
            "zero_relative_velocity": self.at_rest,
            "qd_before": self.qd_before,
            "qd_after": self.qd_after,
        }


def impact_map(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, J: np.ndarray, M: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """q̇⁺ (n,) and Λ (c,) of the plastic impact (module docstring) at q (n,) with the
    post-impact constraint Jacobian J (c, n); ``M`` (n, n) the mass matrix at q if known."""
    M = dynamics.mass_matrix(model, q)[0] if M is None else M
    MJ = np.linalg.solve(M, J.T)  # M⁻¹ Jᵀ
    lam = -np.linalg.solve(J @ MJ, J @ qd)
    return qd + MJ @ lam, lam


def impact(
    sc: Scenario, model: ChainModel, event: str, t: float, q: np.ndarray, qd: np.ndarray
) -> Impact:
    """The impact ``event`` at pose q (9,) with q̇⁻ = qd (9,) of the full model. The landing
    contact (heel strike: the front heel; crutch touchdown: the crutch tip) holds afterwards;
    the other one, already down, holds too unless its impulse would pull, in which case it is
    released (its post-impact velocity must then leave the ground): the two-contact
    complementarity problem solved by enumeration."""
    names = ("crutch_tip", "front_heel")
    if not np.any(qd):  # at rest (the crutch landing at the lowest ṡ0): Λ = 0, nothing lost
        return Impact(event, t, names, qd, qd.copy(), np.zeros((2, 2)), 0.0, True, True)
    pts = np.array([model.index("tip"), model.index("heel_r")])
    Jall = kinematics.jacobians(model, q, pts)[0]  # (2, 2, 9)
    landing = 1 if event == "heel_strike" else 0
    M = dynamics.mass_matrix(model, q)[0]
    scale = 1e-9 * max(1.0, float(np.abs(M @ qd).max()))
    for kept in ((0, 1), (landing,)):
        J = Jall[list(kept)].reshape(-1, 9)
        qd_after, lam = impact_map(model, q, qd, J, M)
        imp = np.zeros((2, 2))
        imp[list(kept)] = lam.reshape(-1, 2)
        free = [c for c in (0, 1) if c not in kept]
        if all(imp[c, 1] >= -scale for c in kept) and all(
            (Jall[c] @ qd_after)[1] >= -scale for c in free
        ):
            break
    dq = qd - qd_after
    mus = (sc.friction.mu_crutch, sc.friction.mu_foot)
    ok = all(imp[c, 1] >= -scale and abs(imp[c, 0]) <= mus[c] * imp[c, 1] + scale for c in (0, 1))
    rel = Jall[landing] @ qd
    return Impact(
        event=event,
        t=t,
        contacts=names,
        qd_before=qd,
        qd_after=qd_after,
        impulse=imp,
        energy_lost=float(0.5 * dq @ M @ dq),
        within_friction=bool(ok),
        at_rest=bool(np.abs(rel).max() <= 1e-9),
    )


def mirrored(q: np.ndarray) -> np.ndarray:
    """A stage-3 pose (…, ≥ 9) in the next step's eq. (1) order (legs swapped, l ↔ r)."""
    return q[..., :9][..., MIRROR]


@dataclass(frozen=True)
class Closure:
    """The step's closure (N-S3.7): ``q_error`` and ``qd_error`` (9,) (mirrored stage-3 end
    minus the next stage-1 start), their maxima, ``tolerance``, ``ok`` and, when not,
    ``decided_by`` (the parameter that decides it) and a ``detail`` sentence."""

    q_error: np.ndarray
    qd_error: np.ndarray
    tolerance: float
    decided_by: str | None
    detail: str

    @property
    def q_error_max(self) -> float:
        return float(np.abs(self.q_error).max())

    @property
    def qd_error_max(self) -> float:
        return float(np.abs(self.qd_error).max())

    @property
    def ok(self) -> bool:
        return self.q_error_max <= self.tolerance and self.qd_error_max <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        return {
            "q_error_max": self.q_error_max,
            "qd_error_max": self.qd_error_max,
            "q_error": self.q_error,
            "qd_error": self.qd_error,
            "tolerance": self.tolerance,
            "ok": self.ok,
            "decided_by": self.decided_by,
            "detail": self.detail,
        }


def closure(sc: Scenario, s3: Stage3Result, q1: np.ndarray, qd1: np.ndarray) -> Closure:
    """Mirrored stage-3 end vs the next stage-1 start q1, qd1 (9,)."""
    tol = sc.options.closure_tolerance
    dq = mirrored(s3.motion.q[-1]) - q1
    dqd = mirrored(s3.motion.qd[-1]) - qd1
    g = sc.gait
    decided_by, detail = None, "the stage-3 end mirrored is the next stage-1 start"
    if np.abs(dq).max() > tol:
        decided_by = "gait.toe_off"
        detail = (
            f"the rear foot ends stage 3 at gait.toe_off = {g.toe_off_angle:.4g} rad but the "
            f"next stage 1 starts its swing foot at gait.q_b = {g.q_b:.4g} rad"
        )
    elif np.abs(dqd).max() > tol:
        decided_by = "gait.spline_ends"
        k = int(np.argmax(np.abs(dqd)))
        detail = (
            f"stage 3 ends at rest (every contact change at a complete stop, N-S3.2) but the "
            f"next stage 1 starts with {sc.gait.spline_ends} knots: q̇[{k}] = {qd1[k]:.4g} "
            "(its swing foot leaves the ground moving); gait.spline_ends = 'clamped' starts "
            "it at rest"
        )
    return Closure(dq, dqd, tol, decided_by, detail)


@dataclass(frozen=True)
class Energy:
    """Energy drawn per step over the three stages (N-S3.10): ``stage_J`` (3,) [J] per stage,
    E = W⁺/η per actuator (η of its drive, 1 when none is rated: the mechanical positive work),
    over ``step_length`` [m] with ``weight`` (total mass · g) [N]; ``drives`` whether any drive
    is chosen (the contract's ``energy_per_m_J`` is null without)."""

    stage_J: tuple[float, float, float]
    step_length: float
    weight: float
    drives: bool

    @property
    def per_step_J(self) -> float:
        return float(sum(self.stage_J))

    @property
    def per_m_J(self) -> float:
        return self.per_step_J / self.step_length

    def to_dict(self) -> dict[str, Any]:
        per_m = self.per_m_J
        return {
            "stage_J": list(self.stage_J),
            "per_step_J": self.per_step_J,
            "per_m_J": per_m,
            "Wh_per_km": per_m / 3.6,  # J/m · 1000 m/km / 3600 J/Wh
            "cost_of_transport": per_m / self.weight,
            "basis": "drives" if self.drives else "mechanical",
        }


#: ``ACTUATED3`` as an array: the stage-3 actuators' columns of q̇ (``cycle_energy``).
_ACTUATED3 = np.array(ACTUATED3)


def cycle_energy(sc: Scenario, s3: Stage3Result, sizing: Sizing, step_length: float) -> Energy:
    """Stage 1 the sizing's W⁺ of stage 1 (``ActuatorSizing.stage_work``), stage 2 the rest of
    the sizing's step (its series meet stage 1 at one shared instant, no time between), stage 3
    from its actuators' τ·q̇ (``ACTUATED3``); W⁺ exact for P linear between samples
    (``sizing.column_work``), each actuator's divided by its drive's η."""
    chosen = {n: a.drive for n, a in sizing.actuators.items() if a.drive is not None}  # resolved

    def eta(names: tuple[str, ...]) -> np.ndarray:
        d = [chosen.get(n) for n in names]
        return np.array([x.efficiency if x is not None and x.efficiency else 1.0 for x in d])

    w1 = np.array([a.stage_work[0] for a in sizing.actuators.values()])
    e1 = float(w1 @ (1 / eta(tuple(sizing.actuators))))
    m = s3.motion
    e3 = float(column_work(m.t, s3.actuators, m.qd, _ACTUATED3) @ (1 / eta(ACTUATOR_NAMES3)))
    weight = sc.total_mass * sc.options.gravity
    return Energy((e1, sizing.per_step_J - e1, e3), step_length, weight, bool(chosen))


@dataclass(frozen=True)
class Cycle:
    """The cycle's numbers (issue contract ``cycle``) and verdict; ``energy`` once the step
    is sized (``cycle_energy``)."""

    stage_times: tuple[float, float, float]
    step_length: float
    planned_speed: float
    closure: Closure
    impacts: tuple[Impact, ...]
    crutch_peak_load_bw: float
    foot_peak_load_bw: float
    energy: Energy | None = None

    @property
    def step_time(self) -> float:
        return float(sum(self.stage_times))

    @property
    def speed(self) -> float:
        return self.step_length / self.step_time

    @property
    def energy_per_m_J(self) -> float | None:
        """J per metre with drives chosen (the issue contract), else None."""
        e = self.energy
        return e.per_m_J if e is not None and e.drives else None

    def to_dict(self) -> dict[str, Any]:
        v = self.speed
        return {
            "step_time_s": self.step_time,
            "stride_time_s": 2 * self.step_time,
            "stage_times_s": list(self.stage_times),
            "speed_mps": v,
            "planned_speed_mps": self.planned_speed,
            "cadence_per_min": 60.0 / self.step_time,
            "step_length_m": self.step_length,
            "time_10m_s": 10.0 / v,
            "distance_6min_m": 360.0 * v,
            "closure": self.closure.to_dict(),
            "impacts": [i.to_dict() for i in self.impacts],
            "crutch_peak_load_bw": self.crutch_peak_load_bw,
            "foot_peak_load_bw": self.foot_peak_load_bw,
            "energy_per_m_J": self.energy_per_m_J,
            "energy": self.energy.to_dict() if self.energy is not None else None,
            "clinical": clinical.place(v, self.crutch_peak_load_bw),
        }


def analyze_cycle(
    sc: Scenario, full: ChainModel, s1: Stage1Result, setup: Stage2Setup, s2: Stage2Result
) -> tuple[Stage3Result, Cycle]:
    """Stage 3 from the stage-2 end (the path's end pose, so it does not depend on the time
    law) to this step's own stage-1 start mirrored, then the cycle. Raises
    ``ReachabilityError`` when the stage-3 plan is out of reach."""
    m = s1.motion
    q_start = setup.q_full_final.copy()
    q_start[3:6] = setup.path(np.array([setup.plan.sf]), sc).q[0]
    T1 = float(m.t[-1] - m.t[0])
    T2 = float(s2.duration) if s2.duration is not None else sc.gait.T_crutch
    s3 = stage3_analysis(sc, q_start, m.q[0], full)
    heel = impact(sc, full, "heel_strike", float(m.t[-1]), m.q[-1], m.qd[-1])
    qd_touch = np.zeros(9)
    if s2.has_trajectory:
        qd_touch[3:6] = s2.qd[-1]
    touch = impact(sc, full, "crutch_touchdown", float(m.t[-1]) + T2, q_start, qd_touch)
    weight = sc.total_mass * sc.options.gravity
    crutch = max(s1.crutch_force[:, 1].max(), s3.crutch_force[:, 1].max())
    feet = [s1.foot_force[:, 1].max(), s3.front_force[:, 1].max(), s3.rear_force[:, 1].max()]
    if s2.feet is not None and s2.executable:  # not the demands of a plan that cannot run
        feet += [s2.feet.split.rear_fz.max(), s2.feet.split.front_fz.max()]
    front = kinematics.positions(full, q_start, np.array([full.index("heel_r")]))[0, 0]
    cy = Cycle(
        stage_times=(T1, T2, sc.gait.T3),
        step_length=float(front[0] + sc.body.l_ab - full.base[0]),
        planned_speed=sc.gait.v,
        closure=closure(sc, s3, m.q[0], m.qd[0]),
        impacts=(heel, touch),
        crutch_peak_load_bw=float(crutch / weight),
        foot_peak_load_bw=float(max(feet) / weight),
    )
    return s3, cy


def cycle_verdict(
    step: list[Reason | None],
    s2: Reason | None,
    s3: Stage3Result | None,
    cy: Cycle | None,
    unreachable: Reason | None = None,
    drives: Reason | None = None,
    stopper: Reason | None = None,
) -> Reason:
    """The first failing condition in the order the step happens: stage 1 (``step``), heel
    strike, stage 2 with its lift-off (``s2``), crutch touchdown, stage 3 (``unreachable``
    when its plan is out of reach; ``stopper``: an ankle past its stopper, N-J10), the
    closure, then the chosen drives (``drives``: the sizing's first failing rating,
    ``drive_*``, N-S3.9); ``feasible`` when every one holds."""
    order: list[Reason | None] = list(step)
    if cy is None or s3 is None:
        order += [s2, unreachable, drives]
        return next((r for r in order if r is not None), reason("feasible", "whole cycle"))
    heel, touch = cy.impacts
    cl = cy.closure
    for imp, after in ((heel, s2), (touch, None)):
        if not imp.within_friction:
            order.append(
                reason(
                    "impact_slip",
                    f"{imp.event}: impulse (t, n) {np.round(imp.impulse, 4).tolist()} N·s at "
                    f"{', '.join(imp.contacts)} outside the friction cone or pulling",
                )
            )
        order.append(after)
    order.append(None if s3.feasible else s3.reason)
    order.append(stopper)
    if not cl.ok:
        order.append(
            reason(
                "cycle_not_closed",
                f"closure error q {cl.q_error_max:.3g}, q̇ {cl.qd_error_max:.3g} > "
                f"options.closure_tolerance = {cl.tolerance:.3g}; decided by "
                f"{cl.decided_by}: {cl.detail}",
            )
        )
    order.append(drives)
    return next((r for r in order if r is not None), reason("feasible", "the whole cycle holds"))
