"""Movement stage 1: the planned motion (inverse kinematics of eqs. 3–10) and the constrained
inverse dynamics of eqs. (13), (19)–(22), plus the stance-foot reaction (A21).

Shapes: N samples; q, qd, qdd (N, 9) in eq. (1) order; forces (N,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from . import dynamics, kinematics
from .errors import ReachabilityError
from .ik import polar, two_link
from .model import ChainModel, full_model
from .params import ACTUATOR_NAMES, JOINT_NAMES, AnkleJoint, LumbarJoint, Scenario
from .planning import Stage1Plan, plan_stage1
from .redundancy import Conditions, Resolution, actuated_split, resolve

#: Eq. (19): E maps the 7 actuator efforts τ = (τ2l, τ3l, τ5, f6, τ3r, τ2r, τ1r) to eq. (1) order.
ACTUATED = (1, 2, 4, 5, 6, 7, 8)
E = np.zeros((9, 7))
E[list(ACTUATED), range(7)] = 1.0
#: The passive joints θ1l, θ4: the rows of E that are zero.
PASSIVE = tuple(i for i in range(9) if i not in ACTUATED)
#: The swing ankle θ1r (eq. 1 index): stage 1's motor τ1r, beside a spring ankle's spring (N-J10).
SWING_ANKLE = JOINT_NAMES.index("theta1r")


@dataclass(frozen=True)
class Motion:
    """A joint-space trajectory: t (N,) [s]; q, qd, qdd (N, n) [rad, m and their rates]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


def _stack(*cols: Triple) -> Triple:
    """Columns (value, rate, acceleration) → the three (N, len(cols)) arrays, filled in place."""
    out = tuple(np.empty((len(cols[0][i]), len(cols))) for i in range(3))
    for j, c in enumerate(cols):
        for i in range(3):
            out[i][:, j] = c[i]
    return out  # type: ignore


def _minus(a: Triple, b: Triple) -> Triple:
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


def crutch_ik(
    model: ChainModel,
    q_upper: Triple,
    tip: Triple,
    sc: Scenario,
    shoulder_index: int,
    trunk_dir: int,
) -> tuple[Triple, Triple]:
    """θ5 and d6 (with derivatives) that put the crutch tip at ``tip`` given the shoulder motion
    of ``model`` under ``q_upper`` (q, qd, qdd with the θ5, d6 columns ignored)."""
    q, qd, qdd = q_upper
    S, Sd, Sdd = (
        x[:, 0] for x in kinematics.motion_of_points(model, q, qd, qdd, np.array([shoulder_index]))
    )
    (ell, elld, elldd), (phi, phid, phidd) = polar(tip[0] - S, tip[1] - Sd, tip[2] - Sdd)
    a = model.A[trunk_dir]
    trunk = (q @ a + model.phi0[trunk_dir], qd @ a, qdd @ a)
    L5 = sc.crutch.L5
    # θ5 in [0, 2π): the hanging crutch sits near π from the trunk, so the angle stays continuous
    # when the tip passes under the shoulder (arctan2 in ``polar`` jumps there by 2π).
    th5 = (np.mod(phi - trunk[0], 2 * np.pi), phid - trunk[1], phidd - trunk[2])
    d6 = (ell - L5, elld, elldd)
    return th5, d6


def stage1_motion(
    sc: Scenario, plan: Stage1Plan | None = None, model: ChainModel | None = None
) -> Motion:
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
    zeros = (zero, zero, zero)
    hip = _stack(*plan.hip(t))
    if sc.gait.hip_base == "ankle":
        th1l = plan.theta_sa(t)  # locked knee: the hip arc has radius L1 + L2 about the ankle
        th2l = zeros
    else:
        ankle = np.array([0.0, b.L0])
        th1l, th2l = two_link(
            hip[0] - ankle, hip[1], hip[2], b.L1, b.L2, t=t, target="hip (stance leg)"
        )
    thigh = _minus(th1l, th2l)
    if sc.gait.pelvis_rule == "absolute":
        th3l = thigh  # pelvis absolute angle θ1l − θ2l − θ3l = 0 (A7)
    else:
        th3l = tuple(-th1l[i] - th2l[i] for i in range(3))  # literal θ1l + θ2l + θ3l = 0
    pelvis = _minus(thigh, th3l)
    th4 = plan.th4(t)
    q_up = _stack(th1l, th2l, th3l, th4, zeros, zeros, zeros, zeros, zeros)
    tip_xz = np.broadcast_to(np.array(plan.tip, dtype=float), (n, 2))
    still = np.zeros((n, 2))
    th5, d6 = crutch_ik(model, q_up, (tip_xz, still, still), sc, model.index("shoulder"), 3)
    # Swing leg: ankle → hip vector, then the mirrored joint angles (A10).
    ankle = _stack(plan.xa(t), plan.za(t))
    psi_shank, th2r = two_link(*_minus(hip, ankle), b.L1, b.L2, t=t, target="swing ankle")
    th3r = _minus(_minus(psi_shank, th2r), pelvis)  # ψ_thigh − φ_pelvis
    th1r = _minus(psi_shank, plan.tha(t))
    q, qd, qdd = _stack(th1l, th2l, th3l, th4, th5, d6, th3r, th2r, th1r)
    check_crutch_travel(sc, t, q[:, 5], "crutch tip (stage 1)")
    return Motion(t, q, qd, qdd)


def check_crutch_travel(sc: Scenario, t: np.ndarray, d6: np.ndarray, target: str) -> None:
    """The telescopic rod can extend 0 ≤ d6 ≤ L6 out of the tube (N14); outside that travel the
    crutch cannot reach its tip target: a ``ReachabilityError`` at the worst sample."""
    excess = np.maximum(-d6, d6 - sc.crutch.L6)
    if np.any(excess > 0):
        k = int(np.argmax(excess))
        raise ReachabilityError(
            target,
            float(t[k]),
            float(excess[k]),
            f"the rod would need d6 = {d6[k]:.3f} m, its travel is 0..{sc.crutch.L6:.3f} m "
            f"(crutch.L6); out of travel from t = {float(t[int(np.argmax(excess > 0))]):.3f} s",
            "lengthen the crutch (crutch.L5, crutch.L6) or change the step (gait.d)",
        )


@dataclass(frozen=True)
class Stage1Result:
    """Eq. (21) at every sample.

    ``tau`` (N, 9) generalised forces in eq. (1) order (0 at the passive θ1l, θ4); ``actuators``
    (N, 7) the τ of eq. (19); ``crutch_force``/``foot_force`` (N, 2) ground-on-body forces
    (x = tangential, z = normal) [N]; ``cond`` (N,) cond(Ẽ); ``friction_crutch``/``friction_foot``
    (N,) |λ_t|/λ_n (inf where λ_n ≤ 0); ``mu_crutch``/``mu_foot`` the critical μ of eq. (22);
    ``contact_ok`` whether λ_n > 0 throughout at both contacts; ``tip_residual`` (N,) [m]
    distance of the crutch tip from its ground point; ``com`` (N, 2) [m]; ``redundancy`` the
    shared rule's solution when a lumbar motor leaves one force free (N-J11), else None (the
    unique solution of eq. 21); θ4's column of ``tau`` is then the motor's torque.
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
    redundancy: Resolution | None = None


def joint_spring(
    joint: LumbarJoint | AnkleJoint, q: np.ndarray, q_rest: float, qd: np.ndarray | None = None
) -> np.ndarray | None:
    """τ = −k(θ − θ_rest) − c·θ̇ of a spring ``joint`` (MODEL.md N-J2, N-J8, N-J10) at the
    angles ``q`` and rates ``qd`` (N,) (None: the stiffness alone); θ_rest = ``rest_angle``, or
    ``q_rest`` (θ at the start of stage 2); None when the joint is not a spring."""
    if joint.kind != "spring":
        return None
    rest = q_rest if joint.rest_angle is None else joint.rest_angle
    tau = -joint.stiffness * (q - rest)
    return tau if qd is None or not joint.damping else tau - joint.damping * qd


def has_stopper(sc: Scenario) -> bool:
    """Whether the ankles are springs with a dorsiflexion stopper (``joints.ankles``, N-J10)."""
    return sc.joints.ankles.kind == "spring" and sc.joints.ankles.stop_angle is not None


def stopper_excess(sc: Scenario, q: np.ndarray) -> tuple[float, int, str] | None:
    """How far the motion q (N, ≥ 9, eq. 1 order) bends an ankle past its stopper (MODEL.md
    N-J10: a spring ankle's ``stop_angle``; dorsiflexion grows θ1l and θ1r alike, as stage 2's
    ``feet.ankle_moments`` reads them): the largest θ − ``stop_angle`` [rad] of θ1l and θ1r over
    the samples (> 0: the stopper would have to yield, the motion cannot happen), its sample
    and joint; None without a stopper."""
    if not has_stopper(sc):
        return None
    ankles = (JOINT_NAMES.index("theta1l"), SWING_ANKLE)
    over = q[:, ankles] - sc.joints.ankles.stop_angle
    k, i = np.unravel_index(int(np.argmax(over)), over.shape)
    return float(over[k, i]), int(k), JOINT_NAMES[ankles[i]]


def lumbar_spring(
    sc: Scenario, q4: np.ndarray, q4_rest: float, qd4: np.ndarray | None = None
) -> np.ndarray | None:
    """``joint_spring`` of the lower-back joint θ4 (``joints.lumbar``): on stage 2's path grid
    without ``qd4`` (the damping enters eq. 27 as D·ṡ there, N-J8). Stage 1 and stage 2 share
    it."""
    return joint_spring(sc.joints.lumbar, q4, q4_rest, qd4)


@njit(cache=True, error_model="numpy")
def _friction_ratio(force: np.ndarray, out: np.ndarray) -> None:
    """``friction_ratio`` into ``out`` (N,). Compiled (numba): one pass instead of five array
    operations."""
    for n in range(out.size):
        ln = force[n, 1]
        out[n] = abs(force[n, 0]) / ln if ln > 0 else np.inf


def friction_ratio(force: np.ndarray) -> np.ndarray:
    """|λ_t|/λ_n of eq. (22), inf where the normal force does not push (λ_n ≤ 0); force (N, 2)."""
    out = np.empty(force.shape[0])
    _friction_ratio(np.asarray(force, dtype=float), out)
    return out


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _crutch_force(
    W: np.ndarray,
    h: np.ndarray,
    h0: np.ndarray,
    h3: np.ndarray,
    actuated: np.ndarray,
    lam: np.ndarray,
    act: np.ndarray,
) -> None:
    """Eq. (21) into ``lam`` (N, 2) and ``act`` (N, 7): the passive rows W_pᵀ Λ = (h0, h3) with
    W_pᵀ = [[a, b], [c, d]] by Cramer's rule, then τ = h_a − W_a,xᵀ Λx − W_a,zᵀ Λz; W (N, 2, 9),
    h (N, 9). Compiled (numba): the array version's arithmetic in its order, in one pass instead
    of ~12 array operations and their fancy-indexed copies."""
    p0, p1 = PASSIVE
    for n in range(h.shape[0]):
        a, c, b, d = W[n, 0, p0], W[n, 0, p1], W[n, 1, p0], W[n, 1, p1]
        det = a * d - b * c
        lx, lz = (h0[n] * d - b * h3[n]) / det, (a * h3[n] - c * h0[n]) / det
        lam[n, 0], lam[n, 1] = lx, lz
        for j in range(actuated.size):
            i = actuated[j]
            act[n, j] = h[n, i] - W[n, 0, i] * lx - W[n, 1, i] * lz


def stage1_analysis(
    sc: Scenario,
    motion: Motion | None = None,
    model: ChainModel | None = None,
    *,
    details: bool = True,
) -> Stage1Result:
    """Eqs. (19)–(22): [τ; Λ] = Ẽ⁻¹(M q̈ + B + G) with Ẽ = [E Wᵀ], W = ∂r_c/∂q (eq. 14).
    ``details=False`` leaves out what no verdict needs: ``cond``, ``com`` and ``tip_residual``
    are then empty.

    Eq. (21) is solved through the structure of Ẽ: the rows of E at the passive joints θ1l and
    θ4 are zero, so those two rows of eq. (20) alone fix the crutch force, W_pᵀ Λ = h_p
    (h = M q̈ + B + G, W_p the passive columns of W), and the other seven rows give the
    actuators, τ = h_a − W_aᵀ Λ. Ẽ is invertible exactly when the 2×2 W_pᵀ is.
    """
    model = model or full_model(sc)
    motion = motion or stage1_motion(sc, model=model)
    q, qd, qdd = motion.q, motion.qd, motion.qdd
    tip = np.array([model.index("tip")])
    trig = kinematics.direction_trig(model, q)  # sin φ, cos φ shared by the calls below
    # h = M q̈ + B + G (eq. 15) and Σ m p̈ (for the foot reaction, A21)
    h, momentum_rate = dynamics.inverse_dynamics_and_momentum(model, q, qd, qdd, trig=trig)
    W = kinematics.jacobians(model, q, tip, trig=trig)[:, 0]  # (N, 2, 9), eq. (14)
    h0, h3 = h[:, PASSIVE[0]], h[:, PASSIVE[1]]
    spring = lumbar_spring(sc, q[:, 3], float(q[-1, 3]), qd[:, 3])
    if spring is not None:  # N-J2: θ4's row balances the spring, h_p − τ_spring
        h3 = h3 - spring
    ankle = joint_spring(sc.joints.ankles, q[:, 0], float(q[-1, 0]), qd[:, 0])
    if ankle is not None:  # N-J10: so does the stance ankle's θ1l row
        h0 = h0 - ankle
    swing = joint_spring(
        sc.joints.ankles, q[:, SWING_ANKLE], float(q[-1, SWING_ANKLE]), qd[:, SWING_ANKLE]
    )
    if swing is not None:  # the swing ankle's spring beside its motor: τ1r is the motor's share
        h = h.copy()
        h[:, SWING_ANKLE] -= swing
    # A21: whole-body linear momentum, Σ m p̈ = F_foot + Λ + Σ m g⃗.
    weight = model.mass.sum() * model.gravity
    if sc.options.include_foot_weight:
        weight += (sc.body.M0 + sc.body.motor_masses[0]) * model.gravity
    redundancy, extra = None, extra_motor(sc)
    if extra is not None:  # one more motor than the equations fix (N-J11)
        hp = h.copy()
        hp[:, PASSIVE[0]], hp[:, PASSIVE[1]] = h0, h3
        support = momentum_rate + np.array([0.0, weight])
        redundancy = motor_redundancy(sc, hp, W, support, extra)
        lam = redundancy.x[:, 8:]
        tau = np.zeros_like(h)
        tau[:, list(motors(extra))] = redundancy.x[:, :8]
        act = tau[:, ACTUATED]
    else:
        # act column-ordered, as h[:, ACTUATED]'s arithmetic made it: the product reads it so
        lam, act = np.empty((q.shape[0], 2)), np.empty((q.shape[0], len(ACTUATED)), order="F")
        _crutch_force(W, h, h0, h3, np.array(ACTUATED), lam, act)
        tau = act @ E.T
        if spring is not None:
            tau[:, PASSIVE[1]] = spring  # the applied lumbar torque (stage1.tau's θ4 column)
    if ankle is not None:
        tau[:, PASSIVE[0]] = ankle  # the stance ankle spring's (θ1l column)
    if spring is not None and extra is not None:
        tau[:, PASSIVE[1]] = spring
    foot = momentum_rate - lam + np.array([0.0, weight])
    fc, ff = friction_ratio(lam), friction_ratio(foot)
    peak = {name: float(np.abs(act[:, i]).max()) for i, name in enumerate(ACTUATOR_NAMES)}
    smallest = min(sc.bounds.tau5_max, sc.bounds.f6_max)
    ratio = {k: v / smallest for k, v in peak.items()}
    ratio["tau5"] = peak["tau5"] / sc.bounds.tau5_max
    ratio["f6"] = peak["f6"] / sc.bounds.f6_max
    extra = {"cond": np.zeros(0), "tip_residual": np.zeros(0), "com": np.zeros((0, 2))}
    if details:
        tip_pos = kinematics.positions(model, q, tip, trig=trig)[:, 0]
        extra = {
            "cond": extended_condition(W),
            "tip_residual": np.hypot(*(tip_pos - np.array(sc_tip(sc))).T),
            "com": dynamics.centre_of_mass(model, q, trig=trig),
        }
    return Stage1Result(
        motion=motion,
        tau=tau,
        actuators=act,
        crutch_force=lam,
        foot_force=foot,
        friction_crutch=fc,
        friction_foot=ff,
        mu_crutch=float(fc.max()),
        mu_foot=float(ff.max()),
        lambda_n_min=float(lam[:, 1].min()),
        foot_normal_min=float(foot[:, 1].min()),
        contact_ok=bool(lam[:, 1].min() > 0 and foot[:, 1].min() > 0),
        peak=peak,
        peak_ratio=ratio,
        redundancy=redundancy,
        **extra,
    )


def extra_motor(sc: Scenario) -> int | None:
    """The coordinate (eq. 1 index) of stage 1's one motor beyond eq. (19)'s seven (N-J11):
    θ4 with a lumbar motor, else θ1l with motors at the ankles, else None. With both, θ1l
    keeps τ1l = 0 (one member of a two-parameter family the one-dimensional rule cannot
    resolve)."""
    if sc.joints.lumbar.kind == "actuated":
        return PASSIVE[1]
    if sc.joints.ankles.kind == "actuated":
        return PASSIVE[0]
    return None


def motors(extra: int) -> tuple[int, ...]:
    """Stage 1's eight motors (eq. 1 order) with the ``extra`` one."""
    return tuple(sorted((*ACTUATED, extra)))


def motor_redundancy(
    sc: Scenario, h: np.ndarray, W: np.ndarray, support: np.ndarray, extra: int
) -> Resolution:
    """Stage 1 with a lumbar or a stance-ankle motor (``extra``: θ4 or θ1l; MODEL.md N-J11):
    eq. (20) h = Sᵀτ + Wᵀλ with eight motors has one free internal force per sample; z = the
    crutch's normal force λ_n, and the shared rule (``engine.redundancy.resolve``, as stage 3)
    picks it: the smallest contact margin — λ_n ≥ 0, μ_crutch·λ_n ≥ |λ_t|, the stance foot's
    F_n ≥ 0 and μ_foot·F_n ≥ |F_t|, with F = ``support`` − λ (A21: Σ m p̈ − Σ m g⃗, (N, 2)) —
    maximised within the extra motor's ``torque_max``, |τ5| ≤ ``bounds.tau5_max``,
    |f6| ≤ ``bounds.f6_max``, then smoothed over ``options.redundancy_smoothing``. ``h``
    (N, 9) with the passive rows net of a spring's torque, ``W`` (N, 2, 9) the crutch tip's
    Jacobian. x = [τ at ``motors(extra)`` (8); λ_t, λ_n]."""
    N = h.shape[0]
    on = motors(extra)
    x0, n = actuated_split(h, W, on, 1)
    p = x0.shape[1]  # 10
    lt, ln = 8, 9

    def row(*pairs: tuple[int, float]) -> np.ndarray:
        out = np.zeros(p)
        for i, v in pairs:
            out[i] = v
        return out

    mc, mf = sc.friction.mu_crutch, sc.friction.mu_foot
    Ft, Fn = support[:, 0], support[:, 1]  # foot = support − λ
    zero = np.zeros(N)
    soft = [
        ("crutch_normal", row((ln, 1.0)), zero),
        ("crutch_friction", row((ln, mc), (lt, -1.0)), zero),
        ("crutch_friction", row((ln, mc), (lt, 1.0)), zero),
        ("foot_normal", row((ln, -1.0)), Fn),
        ("foot_friction", row((ln, -mf), (lt, 1.0)), mf * Fn - Ft),
        ("foot_friction", row((ln, -mf), (lt, -1.0)), mf * Fn + Ft),
    ]
    joint = sc.joints.lumbar if extra == PASSIVE[1] else sc.joints.ankles
    assert joint.torque_max is not None
    limits = {extra: joint.torque_max, 4: sc.bounds.tau5_max, 5: sc.bounds.f6_max}
    hard = [
        (JOINT_NAMES[j], row((on.index(j), -sign)), np.full(N, lim))
        for j, lim in limits.items()
        for sign in (1.0, -1.0)
    ]

    def pack(items: list[tuple[str, np.ndarray, np.ndarray]]) -> Conditions:
        G = np.stack([it[1] for it in items])[None]  # one set of rows for every sample
        g = np.stack([it[2] for it in items], axis=1)
        return Conditions(G, g, tuple(it[0] for it in items), np.zeros(N, dtype=int))

    width = int(round(sc.options.redundancy_smoothing * sc.sampling.rate_hz)) // 2 * 2 + 1
    return resolve(x0, n, pack(soft), pack(hard), width=width)


@njit(cache=True)
def _newton(
    lam: np.ndarray, c0: np.ndarray, c1: np.ndarray, c2: np.ndarray, c3: np.ndarray
) -> None:
    """``extended_condition``'s Newton iterations on the quartic λ⁴ − c3 λ³ + c2 λ² − c1 λ + c0
    from the bounds ``lam`` (2, N), in place: all samples step together until the largest step
    is below 1e-13 of the largest |λ| (at most 60 steps; a zero derivative steps 0). Compiled
    (numba): numpy made ~12 array operations a step."""
    N = lam.shape[1]
    for _ in range(60):
        step_max, lam_max, nan = 0.0, 0.0, False
        for r in range(2):
            for n in range(N):
                x = lam[r, n]
                p = (((x - c3[n]) * x + c2[n]) * x - c1[n]) * x + c0[n]
                dp = ((4 * x - 3 * c3[n]) * x + 2 * c2[n]) * x - c1[n]
                step = p / dp if dp != 0 else 0.0
                x -= step
                lam[r, n] = x
                nan = nan or np.isnan(step) or np.isnan(x)
                step_max, lam_max = max(step_max, abs(step)), max(lam_max, abs(x))
        if not nan and step_max <= 1e-13 * lam_max:
            break


def extended_condition(W: np.ndarray) -> np.ndarray:
    """cond₂(Ẽ) of eq. (20), Ẽ = [E Wᵀ], for tip Jacobians W (N, 2, 9): (N,), inf if singular.

    Without a 9×9 SVD: the eigenvalues λ = σ² of ẼᵀẼ = [[I₇, W_aᵀ], [W_a, W Wᵀ]] (W_a, W_p the
    actuated and passive columns of W) are 1 (five times, on the actuated directions that W_a
    does not reach) and the four roots of the 2×2 quadratic eigenproblem
    det(λ² I − λ S + K) = 0 with S = I + W Wᵀ, K = W_p W_pᵀ: a quartic with positive real
    roots. For a root λ with unit eigenvector v, λ(v·Sv − λ) = v·Kv ≥ 0, so every root lies in
    [λ_min(K)/λ_max(S), λ_max(S)]; Newton's method from these two bounds converges monotonically
    to the smallest and the largest root (a real-rooted polynomial is convex outside its roots).
    Accuracy ~ε·cond² relative (~1e-15 for cond(Ẽ) ≈ 14).
    """
    wx, wz = W[:, 0], W[:, 1]  # rows of W (N, 9)
    px, pz = wx[:, list(PASSIVE)], wz[:, list(PASSIVE)]  # rows of W_p (N, 2)

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.einsum("ni,ni->n", u, v)

    s11, s12, s22 = 1 + dot(wx, wx), dot(wx, wz), 1 + dot(wz, wz)  # S
    k11, k12, k22 = dot(px, px), dot(px, pz), dot(pz, pz)  # K
    # det([[λ² − s11 λ + k11, k12 − s12 λ], [k12 − s12 λ, λ² − s22 λ + k22]]) = Σ (−1)^j c_j λ^j
    c3 = s11 + s22
    c2 = k11 + k22 + s11 * s22 - s12**2
    c1 = s11 * k22 + s22 * k11 - 2 * s12 * k12
    c0 = (px[:, 0] * pz[:, 1] - px[:, 1] * pz[:, 0]) ** 2  # det(W_p)² = det K
    s_max = 0.5 * c3 + np.hypot(0.5 * (s11 - s22), s12)
    k_max = 0.5 * (k11 + k22) + np.hypot(0.5 * (k11 - k22), k12)
    singular = ~(c0 > 0)
    lo = np.divide(c0, k_max * s_max, out=np.zeros_like(c0), where=~singular)
    lam = np.stack([lo, s_max])  # λ_min(K) = det K / λ_max(K) for the lower bound
    _newton(lam, *(np.ascontiguousarray(c, dtype=float) for c in (c0, c1, c2, c3)))
    lo = np.where(singular, 0.0, np.minimum(lam[0], 1.0))
    with np.errstate(divide="ignore"):
        return np.sqrt(np.maximum(lam[1], 1.0) / lo)


def sc_tip(sc: Scenario) -> tuple[float, float]:
    """The stage-1 crutch ground point (d, 0) [m] (A8)."""
    return (sc.gait.d, 0.0)
