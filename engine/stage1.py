"""Movement stage 1: the planned motion (inverse kinematics of eqs. 3–10) and the constrained
inverse dynamics of eqs. (13), (19)–(22), plus the stance-foot reaction (A21).

Shapes: N samples; q, qd, qdd (N, 9) in eq. (1) order; forces (N,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics
from .ik import polar, two_link
from .model import ChainModel, full_model
from .params import Scenario
from .planning import Stage1Plan, plan_stage1

#: Eq. (19): E maps the 7 actuator efforts τ = (τ2l, τ3l, τ5, f6, τ3r, τ2r, τ1r) to eq. (1) order.
ACTUATED = (1, 2, 4, 5, 6, 7, 8)
ACTUATOR_NAMES = ("tau2l", "tau3l", "tau5", "f6", "tau3r", "tau2r", "tau1r")
E = np.zeros((9, 7))
E[list(ACTUATED), range(7)] = 1.0


@dataclass(frozen=True)
class Motion:
    """A joint-space trajectory: t (N,) [s]; q, qd, qdd (N, n) [rad, m and their rates]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def _stack(*cols: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(np.stack([c[i] for c in cols], axis=1) for i in range(3))  # type: ignore[return-value]


def crutch_ik(model: ChainModel, q_upper: tuple[np.ndarray, np.ndarray, np.ndarray],
              tip: tuple[np.ndarray, np.ndarray, np.ndarray], sc: Scenario, shoulder_index: int,
              trunk_dir: int) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """θ5 and d6 (with derivatives) that put the crutch tip at ``tip`` given the shoulder motion
    of ``model`` under ``q_upper`` (q, qd, qdd with the θ5, d6 columns ignored)."""
    q, qd, qdd = q_upper
    idx = np.array([shoulder_index])
    S = kinematics.positions(model, q, idx)[:, 0]
    J = kinematics.jacobians(model, q, idx)[:, 0]
    Sd = np.einsum("nci,ni->nc", J, qd)
    Sdd = np.einsum("nci,ni->nc", J, qdd) + kinematics.bias_accelerations(model, q, qd, idx)[:, 0]
    (ell, elld, elldd), (phi, phid, phidd) = polar(tip[0] - S, tip[1] - Sd, tip[2] - Sdd)
    a = model.A[trunk_dir]
    trunk = (q @ a + model.phi0[trunk_dir], qd @ a, qdd @ a)
    L5 = sc.crutch.L5
    # θ5 in [0, 2π): the hanging crutch sits near π from the trunk, so the angle stays continuous
    # when the tip passes under the shoulder (arctan2 in ``polar`` jumps there by 2π).
    th5 = (np.mod(phi - trunk[0], 2 * np.pi), phid - trunk[1], phidd - trunk[2])
    d6 = (ell - L5, elld, elldd)
    return th5, d6


def stage1_motion(sc: Scenario, plan: Stage1Plan | None = None, model: ChainModel | None = None) -> Motion:
    """Inverse kinematics of the stage-1 plan → q(t), q̇(t), q̈(t) at ``sampling.rate_hz``.

    Order of the solution: stance leg from the hip arc (eq. 10; locked knee when the arc is
    about the ankle, A6), pelvis angle (A7), θ4 (eq. 8), crutch θ5/d6 from the fixed tip (A8),
    swing leg from the ankle target (eq. 7) and the foot angle θ_a (eq. 4).
    """
    plan = plan or plan_stage1(sc)
    model = model or full_model(sc)
    b = sc.body
    n = sc.sampling.count(plan.tf - plan.t0, "stage 1")
    t = np.linspace(plan.t0, plan.tf, n)
    zero = np.zeros(n)
    hx, hz = plan.hip(t)
    hip = _stack(hx, hz)
    if sc.gait.hip_base == "ankle":
        th1l = plan.theta_sa(t)  # locked knee: the hip arc has radius L1 + L2 about the ankle
        th2l = (zero, zero, zero)
    else:
        ankle = np.array([0.0, b.L0])
        th1l, th2l = two_link(hip[0] - ankle, hip[1], hip[2], b.L1, b.L2, t=t, target="hip (stance leg)")
    thigh = tuple(th1l[i] - th2l[i] for i in range(3))
    if sc.gait.pelvis_rule == "absolute":
        th3l = thigh  # pelvis absolute angle θ1l − θ2l − θ3l = 0 (A7)
    else:
        th3l = tuple(-th1l[i] - th2l[i] for i in range(3))  # literal θ1l + θ2l + θ3l = 0
    pelvis = tuple(thigh[i] - th3l[i] for i in range(3))
    th4 = plan.th4(t)
    cols = [th1l, th2l, th3l, th4, (zero, zero, zero), (zero, zero, zero)]
    q_up = tuple(np.stack([c[i] for c in cols] + [zero] * 3, axis=1) for i in range(3))
    tip = tuple(np.broadcast_to(np.array(v, dtype=float), (n, 2)) for v in (plan.tip, (0, 0), (0, 0)))
    th5, d6 = crutch_ik(model, q_up, tip, sc, model.index("shoulder"), 3)
    # Swing leg: ankle → hip vector, then the mirrored joint angles (A10).
    ankle = _stack(plan.xa(t), plan.za(t))
    psi_shank, th2r = two_link(tuple(hip[i] - ankle[i] for i in range(3))[0],
                               hip[1] - ankle[1], hip[2] - ankle[2], b.L1, b.L2, t=t, target="swing ankle")
    psi_thigh = tuple(psi_shank[i] - th2r[i] for i in range(3))
    th3r = tuple(psi_thigh[i] - pelvis[i] for i in range(3))
    foot = plan.tha(t)
    th1r = tuple(psi_shank[i] - foot[i] for i in range(3))
    q, qd, qdd = _stack(th1l, th2l, th3l, th4, th5, d6, th3r, th2r, th1r)
    if np.any(q[:, 5] < -sc.crutch.L5) or np.any(q[:, 5] + sc.crutch.L5 < 0):
        raise ValueError("crutch length became negative")
    return Motion(t, q, qd, qdd)


@dataclass(frozen=True)
class Stage1Result:
    """Eq. (21) at every sample.

    ``tau`` (N, 9) generalised forces in eq. (1) order (0 at the passive θ1l, θ4); ``actuators``
    (N, 7) the τ of eq. (19); ``crutch_force``/``foot_force`` (N, 2) ground-on-body forces
    (x = tangential, z = normal) [N]; ``cond`` (N,) cond(Ẽ); ``friction_crutch``/``friction_foot``
    (N,) |λ_t|/λ_n (inf where λ_n ≤ 0); ``mu_crutch``/``mu_foot`` the critical μ of eq. (22);
    ``contact_ok`` whether λ_n > 0 throughout at both contacts; ``tip_residual`` (N,) [m]
    distance of the crutch tip from its ground point; ``com`` (N, 2) [m].
    """

    motion: Motion
    tau: np.ndarray
    actuators: np.ndarray
    crutch_force: np.ndarray
    foot_force: np.ndarray
    cond: np.ndarray
    friction_crutch: np.ndarray
    friction_foot: np.ndarray
    mu_crutch: float
    mu_foot: float
    lambda_n_min: float
    foot_normal_min: float
    contact_ok: bool
    peak: dict[str, float]
    peak_ratio: dict[str, float]
    tip_residual: np.ndarray
    com: np.ndarray


def friction_ratio(force: np.ndarray) -> np.ndarray:
    """|λ_t|/λ_n of eq. (22), inf where the normal force does not push (λ_n ≤ 0)."""
    lt, ln = np.abs(force[:, 0]), force[:, 1]
    return np.where(ln > 0, lt / np.where(ln > 0, ln, 1.0), np.inf)


def stage1_analysis(sc: Scenario, motion: Motion | None = None, model: ChainModel | None = None) -> Stage1Result:
    """Eqs. (19)–(22): [τ; Λ] = Ẽ⁻¹(M q̈ + B + G) with Ẽ = [E Wᵀ], W = ∂r_c/∂q (eq. 14)."""
    model = model or full_model(sc)
    motion = motion or stage1_motion(sc, model=model)
    q, qd, qdd = motion.q, motion.qd, motion.qdd
    n = q.shape[0]
    idx = model.massive
    m = model.mass[idx]
    J = kinematics.jacobians(model, q, idx)
    bias = kinematics.bias_accelerations(model, q, qd, idx)
    M = np.einsum("p,npci,npcj->nij", m, J, J) + model.rotational_inertia  # Eq. (15)
    rhs = np.einsum("nij,nj->ni", M, qdd) + np.einsum("p,npci,npc->ni", m, J, bias) \
        + model.gravity * np.einsum("p,npi->ni", m, J[:, :, 1, :])  # M q̈ + B + G
    tip = np.array([model.index("tip")])
    W = kinematics.jacobians(model, q, tip)[:, 0]  # (N, 2, 9)
    Et = np.concatenate([np.broadcast_to(E, (n, 9, 7)), W.transpose(0, 2, 1)], axis=2)  # Eq. (20)
    sol = np.linalg.solve(Et, rhs[..., None])[..., 0]  # Eq. (21)
    act, lam = sol[:, :7], sol[:, 7:]
    tau = act @ E.T
    # A21: whole-body linear momentum, Σ m p̈ = F_foot + Λ + Σ m g⃗.
    acc = np.einsum("npci,ni->npc", J, qdd) + bias
    momentum_rate = np.einsum("p,npc->nc", m, acc)
    weight = m.sum() * model.gravity
    if sc.options.include_foot_weight:
        weight += (sc.body.M0 + sc.body.motor_masses[0]) * model.gravity
    foot = momentum_rate - lam + np.array([0.0, weight])
    fc, ff = friction_ratio(lam), friction_ratio(foot)
    peak = {name: float(np.abs(act[:, i]).max()) for i, name in enumerate(ACTUATOR_NAMES)}
    smallest = min(sc.bounds.tau5_max, sc.bounds.f6_max)
    ratio = {k: v / smallest for k, v in peak.items()}
    ratio["tau5"] = peak["tau5"] / sc.bounds.tau5_max
    ratio["f6"] = peak["f6"] / sc.bounds.f6_max
    tip_pos = kinematics.positions(model, q, tip)[:, 0]
    com = np.einsum("p,npc->nc", m, kinematics.positions(model, q, idx)) / m.sum()
    return Stage1Result(
        motion=motion, tau=tau, actuators=act, crutch_force=lam, foot_force=foot,
        cond=np.linalg.cond(Et), friction_crutch=fc, friction_foot=ff,
        mu_crutch=float(fc.max()), mu_foot=float(ff.max()),
        lambda_n_min=float(lam[:, 1].min()), foot_normal_min=float(foot[:, 1].min()),
        contact_ok=bool(lam[:, 1].min() > 0 and foot[:, 1].min() > 0),
        peak=peak, peak_ratio=ratio,
        tip_residual=np.hypot(*(tip_pos - np.array(sc_tip(sc))).T), com=com,
    )


def sc_tip(sc: Scenario) -> tuple[float, float]:
    """The stage-1 crutch ground point (d, 0) [m] (A8)."""
    return (sc.gait.d, 0.0)
