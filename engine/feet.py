"""The feet during the crutch swing (stage 2 with the whole body, MODEL.md N15–N17).

The legs and the pelvis are held at the stage-1 final pose ``q_legs`` and the crutch tip is in
the air, so the ground's wrench on the feet is whole-body momentum balance about the rear
(stance) ankle O:

    F = Σ_j m_j (p̈_j − g⃗),   M_O = Σ_j [(p_j − O) × m_j (p̈_j − g⃗)]_y + Σ_j I_j φ̈_j,

(planar, (r × f)_y = r_z f_x − r_x f_z). Along the path p̈_j = u_j s̈ + v_j w with
u_j = J_j q′ and v_j = J_j q″ + J̇_j(q′) q′ (w = ṡ²), and s̈ = −(B w + C)/A (eq. 27), so every
term is affine in w0 = ṡ0² (``engine.stage2.affine_solution``).

Passive ankles (N16, default): no moment crosses an ankle, so the "arch" above the ankles
(shanks, thighs, pelvis, trunk, crutch) rests on two pins, the rear ankle O and the front
ankle A_f: R_r + R_f = F_arch and (A_f − O) × R_f = M_arch. One internal force is free: the
thrust H = R_fx. Each foot passes its pin force plus its own weight to the ground; the centre of
pressure follows from the foot's own moment balance about its ankle. Conditions per foot:
Fz ≥ 0, |Fx| ≤ μ_foot Fz and the pressure centre on the sole (heel l_ab behind, toe l_af ahead
of the ankle). They are linear in (w0, H); H is eliminated exactly (Fourier–Motzkin: every pair
of a lower and an upper bound on H), leaving linear inequalities in w0 per path sample.

Locked ankles: the body is one rigid piece on two flat feet with heel and toe points; its
contact wrench cone (Caron, Pham & Nakamura 2015, "Stability of surface contacts for humanoid
robots: closed-form formulae of the contact wrench cone") is the cone of the 8 edges (±μ, 1) at
the 4 points, whose faces are found by enumerating pairs of edges (``cwc_faces``); the total
wrench must lie in it, again linear in w0.

The report splits the total between the feet — passive ankles: the two-pin rule with the thrust
chosen for equal friction ratios at both feet (closed form, ``split``); locked ankles: a
non-negative combination of the cone's generators (``cone_split``, N-J7) — and gives the leg
joint torques that hold the legs under that split (``leg_torques``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from . import dynamics, kinematics
from .model import ChainModel, memo
from .params import Scenario

#: The leg joints (eq. 1 indices) whose torques hold the legs in stage 2, and their names.
LEG_JOINTS = (0, 1, 2, 6, 7, 8)
#: The coordinates that move in stage 2 (θ4, θ5, d6: the reduced model's, A22).
REDUCED_JOINTS = (3, 4, 5)
LEG_JOINT_NAMES = ("theta1l", "theta2l", "theta3l", "theta3r", "theta2r", "theta1r")
#: The knee and hip joints (actuated in stage 2; ``bounds.leg_torque_max`` applies to them).
HELD_JOINTS = ("theta2l", "theta3l", "theta3r", "theta2r")


@dataclass(frozen=True)
class FeetGeometry:
    """The frozen legs' contact geometry: the rear ankle O ``rear`` and the front ankle A_f
    ``front`` (2,) [m], the front foot's centre of mass ``p_ff`` (2,) and mass ``m_f`` [kg], the
    rear foot's weight ``W_r`` [N] (options.include_foot_weight), ``arch`` the massive
    full-model points above the ankles, the sole ``l_ab``/``l_af`` [m], ``mu``
    (friction.mu_foot) and ``g``; ``ankle_moments`` the range [lo, hi] [N·m] of the couple each
    ankle (rear θ1l, front θ1r) passes to the arch (its joint torque; ``ankle_moments``,
    N-J10): (0, 0) passive, a point for a spring, ±torque_max for a motor."""

    rear: np.ndarray
    front: np.ndarray
    p_ff: np.ndarray
    m_f: float
    W_r: float
    arch: np.ndarray
    l_ab: float
    l_af: float
    mu: float
    g: float
    q_legs: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(9))
    held_mass: float = 0.0
    held_mx: float = 0.0
    ankle_moments: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))

    @property
    def delta(self) -> np.ndarray:
        """A_f − O (2,) [m]."""
        return self.front - self.rear


def geometry(sc: Scenario, full: ChainModel, q_legs: np.ndarray) -> FeetGeometry:
    """The contact geometry of the full model at the frozen pose ``q_legs`` (9,)."""
    q_legs = np.asarray(q_legs, dtype=float)
    idx = [full.index(n) for n in ("ankle_r", "foot_r_com")]
    A_f, p_ff = kinematics.positions(full, q_legs, np.array(idx))[0]
    foot = full.index("foot_r_com")
    arch = np.array([j for j in full.massive if j != foot])
    # a point is held still when none of its directions turns with θ4, θ5 or d6 (and no d6 term)
    moving_dirs = kinematics.held_directions(full, REDUCED_JOINTS)[1]
    uses = (full.L[:, moving_dirs] != 0).any(axis=1) | (full.D != 0).any(axis=1)
    held = np.array([j for j in arch if not uses[j]])
    x_held = kinematics.positions(full, q_legs, held)[0, :, 0] - full.base[0]
    b = sc.body
    W_r = (b.M0 + b.motor_masses[0]) * full.gravity if sc.options.include_foot_weight else 0.0
    return FeetGeometry(
        rear=full.base.copy(),
        front=A_f,
        p_ff=p_ff,
        m_f=float(full.mass[foot]),
        W_r=W_r,
        arch=arch,
        l_ab=b.l_ab,
        l_af=b.l_af,
        mu=sc.friction.mu_foot,
        g=full.gravity,
        q_legs=q_legs,
        held_mass=float(full.mass[held].sum()),
        held_mx=float(full.mass[held] @ x_held),
        ankle_moments=ankle_moments(sc, q_legs),
    )


def ankle_moments(sc: Scenario, q_legs: np.ndarray) -> tuple[tuple[float, float], ...]:
    """The range [lo, hi] [N·m] of each stage-2 ankle's torque (rear θ1l, front θ1r: the couple
    on the arch) at the frozen pose ``q_legs`` (N-J10): passive (0, 0); a spring
    −k(θ − θ_rest) (θ_rest = ``rest_angle``, or θ itself: the legs are frozen, null = the pose
    at the start of stage 2, so 0), and where θ ≥ ``stop_angle`` (dorsiflexion: θ1 grows as the
    shank tilts forward over its foot) the stopper adds any torque against it, (−inf, τ];
    actuated ±``torque_max``; locked ankles are the contact wrench cone instead (unused)."""
    j = sc.joints.ankles
    kind = sc.stage2_ankles
    if kind == "actuated":
        assert j.torque_max is not None
        return ((-j.torque_max, j.torque_max),) * 2
    if kind != "spring":
        return ((0.0, 0.0), (0.0, 0.0))
    out = []
    for theta in (float(q_legs[0]), float(q_legs[8])):
        rest = theta if j.rest_angle is None else j.rest_angle
        tau = -j.stiffness * (theta - rest)
        stopped = j.stop_angle is not None and theta >= j.stop_angle
        out.append((-np.inf, tau) if stopped else (tau, tau))
    return tuple(out)


@dataclass(frozen=True)
class Wrench:
    """A planar wrench (Fx, Fz [N], My about O [N·m]) along path samples as ``u``·s̈ + ``v``·w +
    ``g``: each (K, 3)."""

    u: np.ndarray
    v: np.ndarray
    g: np.ndarray

    def at(self, sddot: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The wrench (K, 3) for path accelerations s̈ and w = ṡ² (K,)."""
        return self.u * sddot[:, None] + self.v * w[:, None] + self.g


@njit(cache=True)
def _full_path(
    q_legs: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``full_path``'s copies. Compiled (numba): one pass instead of six array operations."""
    n = q.shape[0]
    qf, dqf, ddqf = np.empty((n, 9)), np.zeros((n, 9)), np.zeros((n, 9))
    for k in range(n):
        for j in range(9):
            qf[k, j] = q_legs[j]
        for j in range(3):
            qf[k, 3 + j], dqf[k, 3 + j], ddqf[k, 3 + j] = q[k, j], dq[k, j], ddq[k, j]
    return qf, dqf, ddqf


def full_path(q_legs: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray):
    """Full 9-coordinate q, q′, q″ (K, 9) of the frozen legs and a reduced path (K, 3) each
    (``_full_path``)."""
    return list(_full_path(*(np.asarray(x, dtype=float) for x in (q_legs, q, dq, ddq))))


def _turning(red: ChainModel) -> tuple[np.ndarray, np.ndarray, np.floating]:
    """The rotational inertias of the bodies that have one (R,), the rows of their directions
    (R, n) (φ̈ = A_dir q̈) and the moving mass Σ m_j."""
    rot = np.flatnonzero(red.inertia > 0)
    return red.inertia[rot], red.A[red.body_dir[rot]], red.mass.sum()


def _arch(red: ChainModel, geo: FeetGeometry, q: np.ndarray, trig: kinematics.Trig | None):
    """``arch_wrench``'s terms along q (K, 3): ``terms(qd, qdd)`` the moving masses' Fx, Fz
    and moment terms (the mass moments' and the turning bodies', (K,) each), the weights'
    moment arm Σ m_j p_j,x − b_x·m along q ``px @ mu`` (K,), the base's (b − O) and the moving
    mass m."""
    gram, mu = dynamics.mass_moments(red)
    trig = kinematics.direction_trig(red, q) if trig is None else trig
    px, pz = kinematics.direction_terms(red, q, trig, "p")
    inertia, dirs, m = memo(red, "arch_inertia", lambda: _turning(red))
    gpz, gpx = pz @ gram, px @ gram

    def terms(qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, ...]:
        ax, az = kinematics.direction_terms(red, q, trig, "a", qd, qdd)
        M = np.einsum("nk,nk->n", gpz, ax) - np.einsum("nk,nk->n", gpx, az)
        return ax @ mu, az @ mu, M, (qdd @ dirs.T) @ inertia

    return terms, px @ mu, red.base - geo.rear, m


@njit(cache=True)
def _wrench(
    Fx: np.ndarray,
    Fz: np.ndarray,
    M: np.ndarray,
    turn: np.ndarray,
    arm: np.ndarray,
    c: np.ndarray,
    weigh: bool,
) -> np.ndarray:
    """The arch's wrench (K, 3) about O from its terms (``_arch``): (Fx, Fz, M + b_z·Fx −
    b_x·Fz + the turning bodies'), with ``weigh`` plus the weights' (0, W, −g·(arm + b_x·m +
    held m·x)), ``c`` = (b_x, b_z, W, g, b_x·m, held m·x). Compiled (numba): one pass instead
    of ~10 array operations, in their arithmetic."""
    bx, bz, W, g, bxm, held = c
    out = np.empty((Fx.size, 3))
    for k in range(Fx.size):
        x, z, mo = Fx[k], Fz[k], M[k] + bz * Fx[k] - bx * Fz[k] + turn[k]
        if weigh:
            x, z, mo = x + 0.0, z + W, mo + -g * (arm[k] + bxm + held)
        out[k, 0], out[k, 1], out[k, 2] = x, z, mo
    return out


def _weights(geo: FeetGeometry, b: np.ndarray, m: float) -> np.ndarray:
    """``_wrench``'s numbers: the base's (b_x, b_z), the weight W = (m + held)·g, g, b_x·m
    and the held masses' m·x."""
    return np.array([b[0], b[1], (m + geo.held_mass) * geo.g, geo.g, b[0] * m, geo.held_mx])


def arch_wrench(
    red: ChainModel,
    geo: FeetGeometry,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    *,
    trig: kinematics.Trig | None = None,
) -> Wrench:
    """Momentum balance of the arch (every moving or held mass above the ankles) about O along
    the reduced path q, q′, q″ (K, 3): the wrench its two ankle pins must supply.

    The held masses only weigh (``geo.held_mass``, ``geo.held_mx``). The moving ones are the
    reduced model's (A22): p_j = b + P·LD_j and p̈_j = X·LD_j in its direction terms P, X
    (``kinematics``; b its base, the lower back), so the sums collapse onto its mass-weighted
    lengths μ = Σ m_j LD_j and Gram matrix Γ = Σ m_j LD_jᵀ LD_j (``dynamics.mass_moments``):
    Σ m_j p̈_j = X·μ and Σ m_j (p_j − O) × p̈_j = (b − O) × X·μ + Σ_kl Γ_kl (P_z,k X_x,l −
    P_x,k X_z,l). ``trig``: ``kinematics.direction_trig(red, q)`` if already formed (the
    path's coefficients share it, ``stage2.Coefficients.trig``)."""
    terms, arm, b, m = _arch(red, geo, q, trig)
    c = _weights(geo, b, m)
    zero = np.zeros_like(q)
    u, v = (_wrench(*terms(x, y), arm, c, False) for x, y in ((zero, dq), (dq, ddq)))
    grav = np.zeros((q.shape[0], 3))
    grav[:, 1] = (m + geo.held_mass) * geo.g
    grav[:, 2] = -geo.g * (arm + b[0] * m + geo.held_mx)
    return Wrench(u, v, grav)


def arch_load(
    red: ChainModel,
    geo: FeetGeometry,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    *,
    trig: kinematics.Trig | None = None,
) -> np.ndarray:
    """``arch_wrench`` of one motion q, q̇, q̈ (K, 3) along the path: its u·s̈ + v·ṡ² + g
    (K, 3) in one pass (X is linear in q̈ and in q̇ q̇ᵀ); ``trig`` as there."""
    terms, arm, b, m = _arch(red, geo, q, trig)
    return _wrench(*terms(qd, qdd), arm, _weights(geo, b, m), True)


def feet_total(geo: FeetGeometry, arch: np.ndarray) -> np.ndarray:
    """The ground's total wrench on both feet (K, 3) (Fx, Fz, My about O) from the arch's
    (K, 3): plus the feet's own weights (the front foot's centre of mass off the ankle)."""
    out = arch.copy()
    out[:, 1] += geo.m_f * geo.g + geo.W_r
    out[:, 2] -= (geo.p_ff[0] - geo.rear[0]) * geo.m_f * geo.g
    return out


# ----------------------------------------------------------------------------- constraints


@dataclass(frozen=True)
class Lin:
    """p·w0 + h·H + r·m_r + f·m_f + q per path sample: ``p``, ``q`` (K,), ``h``, ``r``, ``f``
    numbers (the thrust H and the ankle moments m_r, m_f where they are free, N-J10)."""

    p: np.ndarray
    h: float
    q: np.ndarray
    r: float = 0.0
    f: float = 0.0

    def __add__(self, o: Lin) -> Lin:
        return Lin(self.p + o.p, self.h + o.h, self.q + o.q, self.r + o.r, self.f + o.f)

    def __sub__(self, o: Lin) -> Lin:
        return Lin(self.p - o.p, self.h - o.h, self.q - o.q, self.r - o.r, self.f - o.f)

    def __mul__(self, k: float) -> Lin:
        return Lin(self.p * k, self.h * k, self.q * k, self.r * k, self.f * k)

    __rmul__ = __mul__

    def value(self, w0: float, H: float | np.ndarray) -> np.ndarray:
        return self.p * w0 + self.h * H + self.q


@dataclass(frozen=True)
class FeetConstraint:
    """``value ≥ 0`` in w0 (and the thrust H for passive ankles): ``label``, reason ``code``."""

    label: str
    code: str
    value: Lin


#: Pairs eliminated by Fourier–Motzkin take the more specific code of their two members.
_PRIORITY = (
    "feet_lift_rear",
    "feet_lift_front",
    "feet_cop_rear",
    "feet_cop_front",
    "feet_tip_back",
    "feet_tip_forward",
    "feet_slip",
    "ankle_torque_bound",
)


def _ankle_moment(geo: FeetGeometry, foot: int, z: np.ndarray) -> tuple[Lin | None, list]:
    """The couple m the ``foot`` (0 rear, 1 front) passes to the arch through its ankle (the
    ankle joint's torque τ1l / τ1r, N-J10) as a ``Lin``: None for a passive ankle (0), a
    constant for a fixed one (a spring), else a free variable with its bounds as conditions."""
    lo, hi = geo.ankle_moments[foot]
    if lo == hi:
        return (None if lo == 0 else Lin(z, 0.0, z + lo)), []
    m = Lin(z, 0.0, z, 1.0, 0.0) if foot == 0 else Lin(z, 0.0, z, 0.0, 1.0)
    name = ("rear", "front")[foot]
    bounds = []
    if np.isfinite(lo):
        bounds.append(
            FeetConstraint(
                f"{name} ankle torque >= {lo:g}", "ankle_torque_bound", m - Lin(z, 0.0, z + lo)
            )
        )
    if np.isfinite(hi):
        bounds.append(
            FeetConstraint(
                f"{name} ankle torque <= {hi:g}", "ankle_torque_bound", Lin(z, 0.0, z + hi) - m
            )
        )
    return m, bounds


def passive_constraints(geo: FeetGeometry, P: np.ndarray, Q: np.ndarray) -> list[FeetConstraint]:
    """The pin-ankle conditions in (w0, H) — and the ankle moments where they are free — for
    the arch wrench ``P·w0 + Q`` (K, 3). Each ankle passes the couple ``geo.ankle_moments``
    allows (N-J10; passive: none): the arch's moment balance about O becomes
    (A_f − O) × R_f + m_r + m_f = M_arch and each foot's pressure centre moves by −m/Fz. The
    rear pressure-centre pair is left out when friction implies it (μ·L0 ≤ min(l_ab, l_af)
    with no rear ankle moment: the rear foot's weight acts under its ankle)."""
    z = np.zeros(P.shape[0])
    Fx, Fz, Ma = (Lin(P[:, i], 0.0, Q[:, i]) for i in range(3))
    H = Lin(z, 1.0, z)
    dx, dz = geo.delta
    Rfz = (dz * H - Ma) * (1.0 / dx)  # (A_f − O) × R_f = M_arch, R_fx = H
    (m_r, b_r), (m_f, b_f) = _ankle_moment(geo, 0, z), _ankle_moment(geo, 1, z)
    for m in (m_r, m_f):
        if m is not None:  # (A_f − O) × R_f + m_r + m_f = M_arch
            Rfz = Rfz + m * (1.0 / dx)
    one = Lin(z, 0.0, z + 1.0)
    Fz_f = Rfz + geo.m_f * geo.g * one
    Fz_r = Fz - Rfz + geo.W_r * one
    Fx_f, Fx_r = H, Fx - H
    L0, hf = geo.rear[1], geo.front[1]
    tf = (geo.p_ff[0] - geo.front[0]) * geo.m_f * geo.g * one  # front foot weight's moment
    mu, lab, laf = geo.mu, geo.l_ab, geo.l_af
    # a foot's couple on the arch m is −m on the foot: c_x·Fz gains −m (rear about O, front
    # about A_f)
    toe_r, heel_r = laf * Fz_r + L0 * Fx_r, lab * Fz_r - L0 * Fx_r
    toe_f, heel_f = laf * Fz_f - tf + hf * Fx_f, lab * Fz_f + tf - hf * Fx_f
    if m_r is not None:
        toe_r, heel_r = toe_r + m_r, heel_r - m_r
    if m_f is not None:
        toe_f, heel_f = toe_f + m_f, heel_f - m_f
    rear_cop = [
        FeetConstraint("rear CoP <= toe", "feet_cop_rear", toe_r),
        FeetConstraint("rear CoP >= heel", "feet_cop_rear", heel_r),
    ]
    if mu * L0 <= min(lab, laf) and m_r is None:  # |Fx| ≤ μFz keeps −L0·Fx/Fz on the sole
        rear_cop = []
    return [
        FeetConstraint("rear Fz >= 0", "feet_lift_rear", Fz_r),
        FeetConstraint("front Fz >= 0", "feet_lift_front", Fz_f),
        FeetConstraint("rear Fx <= mu Fz", "feet_slip", mu * Fz_r - Fx_r),
        FeetConstraint("rear -Fx <= mu Fz", "feet_slip", mu * Fz_r + Fx_r),
        FeetConstraint("front Fx <= mu Fz", "feet_slip", mu * Fz_f - Fx_f),
        FeetConstraint("front -Fx <= mu Fz", "feet_slip", mu * Fz_f + Fx_f),
        # rear CoP x = −L0·Fx/Fz (the force passes through the ankle) on [−l_ab, l_af]
        *rear_cop,
        # front: (x_c − A_fx)·Fz = (p_ffx − A_fx)·m_f·g − h_f·Fx (− m_f) on [−l_ab, l_af]
        FeetConstraint("front CoP <= toe", "feet_cop_front", toe_f),
        FeetConstraint("front CoP >= heel", "feet_cop_front", heel_f),
        *b_r,
        *b_f,
    ]


@njit(cache=True)
def _combine(
    A: np.ndarray, B: np.ndarray, ia: np.ndarray, ib: np.ndarray, ka: np.ndarray, kb: np.ndarray
) -> np.ndarray:
    """Row i of ``_eliminate``'s combinations A[ia_i]·ka_i + B[ib_i]·kb_i (A, B (R, K)), as the
    array version's products and sum. Compiled (numba): one pass instead of two stacks of every
    pair's rows and three array operations."""
    out = np.empty((ia.size, A.shape[1]))
    for i in range(ia.size):
        for n in range(A.shape[1]):
            out[i, n] = A[ia[i], n] * ka[i] + B[ib[i], n] * kb[i]
    return out


def _eliminate(
    cons: list[tuple[FeetConstraint, frozenset]], var: str, done: int
) -> list[tuple[FeetConstraint, frozenset]]:
    """Fourier–Motzkin on one variable (``var``: "h" the thrust, "r"/"f" a free ankle moment):
    the constraints free of it and, for every pair of a lower bound (coefficient > 0) and an
    upper bound (< 0) on it, g_i/a_i + g_j/|a_j| ≥ 0 — exactly the rest for which some value
    satisfies all of them (its own bounds are among the constraints). Each constraint carries
    the original ones it combines; after ``done`` eliminations one combining more than
    done + 1 of them is implied by the others and dropped (Chernikov's rule), as is one whose
    set contains another's."""
    free = [c for c in cons if getattr(c[0].value, var) == 0]
    lower = [c for c in cons if getattr(c[0].value, var) > 0]
    upper = [c for c in cons if getattr(c[0].value, var) < 0]
    out = list(free)
    pairs = [
        (a, b, sa | sb, i, j)
        for i, (a, sa) in enumerate(lower)
        for j, (b, sb) in enumerate(upper)
        if len(sa | sb) <= done + 1
    ]
    if pairs:  # a.value/a_var + b.value/|b_var|, the arrays of every pair at once
        ka = [1 / getattr(a.value, var) for a, *_ in pairs]
        kb = [1 / -getattr(b.value, var) for _, b, *_ in pairs]
        ia, ib = (np.array([p[k] for p in pairs]) for k in (3, 4))
        P, Q = (
            _combine(
                *(np.stack([getattr(c[0].value, x) for c in side]) for side in (lower, upper)),
                ia,
                ib,
                np.array(ka),
                np.array(kb),
            )
            for x in "pq"
        )
        for i, ((a, b, src, _, _), fa, fb) in enumerate(zip(pairs, ka, kb, strict=True)):
            code = min(a.code, b.code, key=_PRIORITY.index)
            va, vb = a.value, b.value
            kw = {
                "h": va.h * fa + vb.h * fb,
                "r": va.r * fa + vb.r * fb,
                "f": va.f * fa + vb.f * fb,
            }
            kw[var] = 0.0  # eliminated
            out.append(
                (FeetConstraint(f"{a.label} & {b.label}", code, Lin(P[i], q=Q[i], **kw)), src)
            )
    keep = []
    for c in out:  # drop a combination whose sources contain another's (implied by it)
        if not any(o[1] < c[1] for o in out):
            keep.append(c)
    return keep


def eliminate_thrust(cons: list[FeetConstraint]) -> list[FeetConstraint]:
    """Fourier–Motzkin on the free ankle moments (none for passive ankles, N-J10), then on the
    thrust H: exactly the w0 for which some thrust (and moments within their bounds) satisfy
    all of them (H is unbounded)."""
    work = [(c, frozenset([i])) for i, c in enumerate(cons)]
    done = 0
    for var in ("r", "f"):
        if any(getattr(c.value, var) != 0 for c in cons):
            done += 1
            work = _eliminate(work, var, done)
    work = _eliminate(work, "h", done + 1)
    return [dataclasses.replace(c, value=Lin(c.value.p, 0.0, c.value.q)) for c, _ in work]


def contact_points(geo: FeetGeometry) -> np.ndarray:
    """Heel and toe of the rear and the front foot on the ground (4, 2) [m] (locked ankles)."""
    xs = (
        geo.rear[0] - geo.l_ab,
        geo.rear[0] + geo.l_af,
        geo.front[0] - geo.l_ab,
        geo.front[0] + geo.l_af,
    )
    return np.array([[x, 0.0] for x in xs])


def cwc_generators(points: np.ndarray, mu: float, origin: np.ndarray) -> np.ndarray:
    """The edges of the friction cones at ``points`` (P, 2) as wrenches (Fx, Fz, My about
    ``origin``): (2P, 3), ordered (point 0: +μ, −μ; point 1: …)."""
    out = []
    for p in points:
        r = p - origin
        for s in (1.0, -1.0):
            f = np.array([s * mu, 1.0])
            out.append([f[0], f[1], r[1] * f[0] - r[0] * f[1]])
    return np.array(out)


def cwc_faces(gens: np.ndarray, tol: float = 1e-12) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Faces n·w ≥ 0 of the cone spanned by the generators (G, 3), by enumeration: the plane
    through two generators is a face when every generator lies on one side of it (Caron et al.
    2015 give the closed form for one rectangular foot; this enumeration is the same cone for
    any planar set of points). Returns unit normals (F, 3) and the spanning pair of each."""
    normals: list[np.ndarray] = []
    pairs: list[tuple[int, int]] = []
    scale = np.abs(gens).max()
    for i in range(len(gens)):
        for j in range(i + 1, len(gens)):
            n = np.cross(gens[i], gens[j])
            norm = np.linalg.norm(n)
            if norm <= 1e-12 * scale**2:
                continue
            n = n / norm
            side = gens @ n
            if np.all(side >= -tol * scale):
                pass
            elif np.all(side <= tol * scale):
                n = -n
            else:
                continue
            if not any(np.allclose(n, m, atol=1e-12) for m in normals):
                normals.append(n)
                pairs.append((i, j))
    return np.array(normals), pairs


def locked_constraints(geo: FeetGeometry, P: np.ndarray, Q: np.ndarray) -> list[FeetConstraint]:
    """Locked ankles: the total wrench (from the arch's ``P·w0 + Q``) inside the feet's CWC."""
    pts = contact_points(geo)
    gens = cwc_generators(pts, geo.mu, geo.rear)
    normals, pairs = cwc_faces(gens)
    tot_q = feet_total(geo, Q)
    names = ("rear heel", "rear toe", "front heel", "front toe")
    out = []
    for n, (i, j) in zip(normals, pairs, strict=True):
        a, b = i // 2, j // 2
        if a == b:  # both edges at one point: the pressure centre at that extreme point
            code = "feet_tip_back" if a == 0 else "feet_tip_forward"
            label = f"CoP within {names[a]}"
        else:
            code, label = "feet_slip", "total |Fx| <= mu Fz"
        out.append(FeetConstraint(label, code, Lin(P @ n, 0.0, tot_q @ n)))
    return out


# ----------------------------------------------------------------------------- report


@dataclass(frozen=True)
class FeetSplit:
    """The ground's forces on each foot (K,) [N], the rear centre of pressure ``rear_cop_x``
    (K,) [m] (world x) and the front contact point ``front_cop_x``; ``total`` (K, 3)."""

    total: np.ndarray
    rear_fx: np.ndarray
    rear_fz: np.ndarray
    rear_cop_x: np.ndarray
    front_fx: np.ndarray
    front_fz: np.ndarray
    front_cop_x: np.ndarray


def _two_pin(
    geo: FeetGeometry,
    arch: np.ndarray,
    H: np.ndarray,
    m_r: np.ndarray | float = 0.0,
    m_f: np.ndarray | float = 0.0,
) -> FeetSplit:
    """Both feet's forces for the thrust ``H`` and the ankle couples ``m_r``, ``m_f`` on the
    arch (K,) (``passive_constraints``' balance, N16, N-J10)."""
    tot = feet_total(geo, arch)
    Fx, Fz, M = arch.T
    dx, dz = geo.delta
    mg = geo.m_f * geo.g
    Rfz = (dz * H - M + m_r + m_f) / dx
    rear_fz, front_fz = Fz - Rfz + geo.W_r, Rfz + mg
    rear_fx, front_fx = Fx - H, H
    with np.errstate(divide="ignore", invalid="ignore"):
        rear_cop = geo.rear[0] - (geo.rear[1] * rear_fx + m_r) / rear_fz
        front_cop = (
            geo.front[0]
            + ((geo.p_ff[0] - geo.front[0]) * mg - geo.front[1] * front_fx - m_f) / front_fz
        )
    return FeetSplit(tot, rear_fx, rear_fz, rear_cop, front_fx, front_fz, front_cop)


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _split(arch: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, ...]:
    """``split``'s arithmetic per sample of the arch wrench (K, 3), with its numbers ``c``:
    the feet's weights added to the total (``feet_total``: Fz, My), Δx, Δz, m_f·g, W_r, the
    fixed couples (lo_r, lo_f) taken off M for the thrust and (m_r, m_f) passed to the two-pin
    balance (``_two_pin``), the rear and front ankle (x, z) and (p_ffx − A_fx)·m_f·g. Returns
    the ``FeetSplit`` arrays. Compiled (numba): one pass instead of ~60 array operations, in
    their arithmetic (every branch of the closed form's selection as ``np.where``'s)."""
    add_z, sub_m, dx, dz, mg, W_r, lo_r, lo_f, m_r, m_f, r_x, r_z, f_x, f_z, f_m = c
    K = arch.shape[0]
    tot = np.empty((K, 3))
    rear_fx, rear_fz, rear_cop = np.empty(K), np.empty(K), np.empty(K)
    front_fx, front_fz, front_cop = np.empty(K), np.empty(K), np.empty(K)
    for k in range(K):
        Fx, Fz, M0 = arch[k, 0], arch[k, 1], arch[k, 2]
        tot[k, 0], tot[k, 1], tot[k, 2] = Fx, Fz + add_z, M0 - sub_m
        M = M0 - lo_r - lo_f
        ok = tot[k, 1] > 0
        rho = Fx / tot[k, 1] if ok else 0.0
        H = rho * ((dz * rho * mg - M) / (dx - dz * rho) + mg)
        R_eq = (dz * H - M) / dx
        if not (ok and Fz - R_eq + W_r > 0 and R_eq + mg > 0):
            if (dz * (0.0 * Fx) - M) / dx + mg <= 0:  # the front pulls at H = 0
                H = 0.0
            elif Fz - (dz * Fx - M) / dx + W_r <= 0:  # the rear pulls at H = Fx
                H = Fx
            else:
                H = 0.5 * Fx
        R = (dz * H - M0 + m_r + m_f) / dx
        rear_fz[k], front_fz[k] = Fz - R + W_r, R + mg
        rear_fx[k], front_fx[k] = Fx - H, H
        rear_cop[k] = r_x - (r_z * rear_fx[k] + m_r) / rear_fz[k]
        front_cop[k] = f_x + (f_m - f_z * H - m_f) / front_fz[k]
    return tot, rear_fx, rear_fz, rear_cop, front_fx, front_fz, front_cop


def split(geo: FeetGeometry, arch: np.ndarray) -> FeetSplit:
    """Both feet's forces under the passive two-pin rule, the thrust H = Fx_f chosen in closed
    form (MODEL.md N17): equal friction ratios Fx_i/Fz_i = ρ = Fx/Fz (total) where that leaves
    both feet pushing — with Fx_f = ρ Fz_f and Fz_f = R_fz + m_f g the moment balance gives
    R_fz = (Δz ρ m_f g − M)/(Δx − Δz ρ) — else the foot that pulls gets no horizontal force
    (H = 0 if the front pulls at H = 0, H = Fx if the rear pulls at H = Fx), else H = Fx/2.
    Fixed ankle couples (a spring's, N-J10) enter as M − m_r − m_f and in the pressure
    centres (``_two_pin``'s balance; ``_split``)."""
    (lo_r, hi_r), (lo_f, hi_f) = geo.ankle_moments
    assert lo_r == hi_r and lo_f == hi_f, "free ankle moments: moment_split"
    couples = (0.0, 0.0) if lo_r == 0 and lo_f == 0 else (lo_r, lo_f)  # as ``_two_pin`` gets
    dx, dz = geo.delta
    mg = geo.m_f * geo.g
    c = np.array(
        [
            geo.m_f * geo.g + geo.W_r,  # ``feet_total``'s
            (geo.p_ff[0] - geo.rear[0]) * geo.m_f * geo.g,
            dx,
            dz,
            mg,
            geo.W_r,
            lo_r,
            lo_f,
            *couples,
            *geo.rear,
            *geo.front,
            (geo.p_ff[0] - geo.front[0]) * mg,
        ],
        dtype=float,
    )
    return FeetSplit(*_split(np.ascontiguousarray(arch, dtype=float), c))


def moment_split(geo: FeetGeometry, arch: np.ndarray) -> FeetSplit:
    """Both feet's forces where an ankle's couple is free within its range (a motor, or a
    spring on its stopper, N-J10): per sample the thrust and the couples within their bounds
    that maximise the smallest margin of the feet's conditions (``passive_constraints`` at that
    sample's wrench; N and N·m alike), one block LP for all samples."""
    from scipy import sparse
    from scipy.optimize import linprog

    K = arch.shape[0]
    cons = passive_constraints(geo, np.zeros_like(arch), arch)
    cons = [c for c in cons if c.code != "ankle_torque_bound"]  # held as the LP's bounds
    coef = np.array([[c.value.h, c.value.r, c.value.f] for c in cons])  # (R, 3)
    const = np.stack([c.value.q for c in cons], axis=1)  # (K, R): coef·(H, m_r, m_f) + q ≥ t
    block = np.hstack([-coef, np.ones((len(cons), 1))])
    A = sparse.kron(sparse.identity(K, format="csr"), block, format="csr")
    cost = np.tile([0.0, 0.0, 0.0, -1.0], K)
    cap = 1e6  # keeps t bounded where every condition holds with room
    (lo_r, hi_r), (lo_f, hi_f) = (
        tuple(None if not np.isfinite(v) else float(v) for v in m) for m in geo.ankle_moments
    )
    bounds = [(None, None), (lo_r, hi_r), (lo_f, hi_f), (None, cap)] * K
    res = linprog(cost, A_ub=A, b_ub=const.ravel(), bounds=bounds, method="highs")
    if res.status != 0:  # t is free below, so only a solver failure lands here
        raise ValueError(f"feet split LP failed: {res.message}")
    x = res.x.reshape(K, 4)
    return _two_pin(geo, arch, x[:, 0], x[:, 1], x[:, 2])


def cone_split(geo: FeetGeometry, arch: np.ndarray) -> FeetSplit:
    """Both feet's forces under locked ankles (a brace, N-J7): the total wrench written as a
    non-negative combination of the contact wrench cone's generators (``cwc_generators`` at the
    four heel and toe points), by non-negative least squares per sample — exact, so every foot
    pushes within its friction cone with its pressure centre on the sole, wherever the total
    lies in the cone (the feasible verdict); outside it, the closest such split."""
    from scipy.optimize import nnls

    tot = feet_total(geo, arch)
    pts = contact_points(geo)
    gens = cwc_generators(pts, geo.mu, geo.rear)  # (8, 3): point p's two edges at 2p, 2p + 1
    lam = np.array([nnls(gens.T, w)[0] for w in tot])  # (K, 8)
    fx, fz = lam * gens[:, 0], lam  # each edge's force (±μ, 1)·λ
    xs = np.repeat(pts[:, 0], 2)
    out = []
    for sl in (slice(0, 4), slice(4, 8)):  # rear heel + toe, front heel + toe
        f_z = fz[:, sl].sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            cop = (fz[:, sl] * xs[sl]).sum(axis=1) / f_z
        out.append((fx[:, sl].sum(axis=1), f_z, cop))
    (rfx, rfz, rcop), (ffx, ffz, fcop) = out
    return FeetSplit(tot, rfx, rfz, rcop, ffx, ffz, fcop)


#: ``Scenario.stage2_ankles`` → how the feet report splits the total between the feet and
#: the rule's name (``stage2.feet.split_rule``).
SPLIT_RULES = {
    "passive": ("passive_two_pin", split),
    "locked": ("cone_nnls", cone_split),
    "spring": ("spring_two_pin", split),  # its fixed couples; on a stopper: "actuated"
    "actuated": ("ankle_lp", moment_split),
}


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _ratios(
    rear_fx: np.ndarray, rear_fz: np.ndarray, front_fx: np.ndarray, front_fz: np.ndarray
) -> np.ndarray:
    """``friction_ratios``' arithmetic per sample: |Fx|/Fz of each foot (inf where Fz ≤ 0), the
    larger (``np.maximum``'s: a NaN wins, the later value on a tie). Compiled (numba): one
    pass instead of ~10 array operations."""
    out = np.empty(rear_fx.size)
    for k in range(rear_fx.size):
        r = abs(rear_fx[k]) / rear_fz[k] if rear_fz[k] > 0 else np.inf
        f = abs(front_fx[k]) / front_fz[k] if front_fz[k] > 0 else np.inf
        out[k] = r if r > f or np.isnan(r) else f
    return out


def friction_ratios(sp: FeetSplit) -> np.ndarray:
    """max(|Fx|/Fz) over the two feet per sample (K,), inf where a foot does not push
    (``_ratios``)."""
    parts = (sp.rear_fx, sp.rear_fz, sp.front_fx, sp.front_fz)
    return _ratios(*(np.ascontiguousarray(x, dtype=float) for x in parts))


def leg_torques(
    full: ChainModel,
    geo: FeetGeometry,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    sp: FeetSplit,
) -> np.ndarray:
    """Generalised forces (K, 9) of the full model (eq. 1 order) that hold the frozen legs
    while the reduced joints follow q, q̇, q̈ (K, 3), the front foot pushed by the ground at its
    pressure centre: τ = M q̈ + B + G − J_Afᵀ F_f − a_footᵀ [(c_f − A_f) × F_f]_y. The rear
    ground force is the reaction at the model's fixed root. With the passive rule the ankle
    torques (θ1l, θ1r) vanish and (τ4, τ5, f6) are the stage-2 efforts (tested)."""
    qf, qdf, qddf = full_path(geo.q_legs, q, qd, qdd)
    trig = kinematics.held_trig(full, qf, REDUCED_JOINTS)  # the legs' directions: fixed
    h = dynamics.inverse_dynamics(full, qf, qdf, qddf, trig=trig)
    ankle, foot_dir = memo(full, "front_foot", lambda: _front_foot(full))
    J = kinematics.jacobians(full, qf, ankle, trig=trig)[:, 0]  # (K, 2, 9)
    parts = (sp.front_fx, sp.front_fz, sp.front_cop_x)
    return _holding(h, J, *(np.asarray(x, dtype=float) for x in parts), *geo.front, foot_dir)


def _front_foot(full: ChainModel) -> tuple[np.ndarray, np.ndarray]:
    """The front ankle's point index (1,) and the front foot's direction row (n,)."""
    return np.array([full.index("ankle_r")]), full.A[full.body_dir[full.index("foot_r_com")]]


@njit(cache=True)
def _holding(
    h: np.ndarray,
    J: np.ndarray,
    fx: np.ndarray,
    fz: np.ndarray,
    cop: np.ndarray,
    ax: float,
    az: float,
    foot_dir: np.ndarray,
) -> np.ndarray:
    """``leg_torques``' τ = h − J_Afᵀ F_f − a_footᵀ (r × F_f)_y per sample (K, n) from the
    inverse dynamics h (K, n), the front ankle's Jacobian J (K, 2, n), the front force F_f =
    (fx, fz) at the pressure centre c = (cop, 0), r = c − A_f for the front ankle A_f = (ax,
    az), and the foot's direction row ``foot_dir`` (n,): Jᵀ F_f as ``np.einsum``'s sum from 0.0,
    (r × F_f)_y = r_z·F_x − r_x·F_z. Compiled (numba): one pass instead of the force's columns,
    the einsum, the couple and three array operations."""
    K, n = h.shape
    out = np.empty((K, n))
    for k in range(K):
        m = (0.0 - az) * fx[k] - (cop[k] - ax) * fz[k]
        for i in range(n):
            e = (0.0 + J[k, 0, i] * fx[k]) + J[k, 1, i] * fz[k]
            out[k, i] = (h[k, i] - e) - m * foot_dir[i]
    return out


@dataclass(frozen=True)
class FeetReport:
    """The feet along a stage-2 trajectory (K samples): the ``split`` (``FeetSplit``), the
    smallest foot normal force ``min_fz`` [N], the largest friction ratio ``max_friction_ratio``
    (inf if a foot pulls), the leg joint torques ``leg_tau`` (K, 6) (``LEG_JOINT_NAMES``) that
    hold the legs under the split, their peaks ``leg_peak`` [N·m] and ``bounds.leg_torque_max``."""

    split: FeetSplit
    min_fz: float
    max_friction_ratio: float
    leg_tau: np.ndarray
    leg_peak: dict[str, float]
    leg_torque_max: float | None
    split_rule: str = "passive_two_pin"

    @property
    def leg_torque_ok(self) -> bool | None:
        """The held (knee, hip) torques within ``leg_torque_max`` (None when unset)."""
        if self.leg_torque_max is None:
            return None
        return max(self.leg_peak[n] for n in HELD_JOINTS) <= self.leg_torque_max

    def to_dict(self, t: np.ndarray) -> dict:
        sp = self.split
        return {
            "t": t,
            "total_fx": sp.total[:, 0],
            "total_fz": sp.total[:, 1],
            "total_moment": sp.total[:, 2],
            "rear": {"fx": sp.rear_fx, "fz": sp.rear_fz, "cop_x": sp.rear_cop_x},
            "front": {"fx": sp.front_fx, "fz": sp.front_fz, "cop_x": sp.front_cop_x},
            "split_rule": self.split_rule,
            "min_fz_N": self.min_fz,
            "max_friction_ratio": self.max_friction_ratio,
            "leg_torques": {"names": list(LEG_JOINT_NAMES), "tau": self.leg_tau},
            "leg_torque_peak": self.leg_peak,
            "leg_torque_max": self.leg_torque_max,
            "leg_torque_ok": self.leg_torque_ok,
        }


def split_rule(
    geo: FeetGeometry, ankles: str
) -> tuple[str, Callable[[FeetGeometry, np.ndarray], FeetSplit]]:
    """The ``SPLIT_RULES`` entry of stage 2's ankles ``ankles`` (``Scenario.stage2_ankles``):
    a spring on its stopper splits like a motor."""
    (lo_r, hi_r), (lo_f, hi_f) = geo.ankle_moments
    free = lo_r != hi_r or lo_f != hi_f
    return SPLIT_RULES["actuated" if ankles == "spring" and free else ankles]


def holding_torques(
    full: ChainModel,
    geo: FeetGeometry,
    arch: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    ankles: str = "passive",
) -> np.ndarray:
    """``feet_report``'s leg torques ``leg_tau`` (K, 6) alone: the split under the ankles'
    rule (``split_rule``) and the torques that hold the legs under it, with nothing else of
    the report (the sizing's demand run reads only them, MODEL.md N-DR3)."""
    sp = split_rule(geo, ankles)[1](geo, arch)
    return leg_torques(full, geo, q, qd, qdd, sp)[:, list(LEG_JOINTS)]


def feet_report(
    full: ChainModel,
    geo: FeetGeometry,
    arch: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    leg_torque_max: float | None,
    *,
    legs: bool = True,
    ankles: str = "passive",
) -> FeetReport:
    """The report for the arch wrench ``arch`` (K, 3) along the motion q, q̇, q̈ (K, 3);
    ``legs=False`` (only without a ``leg_torque_max``: nothing is checked against them) leaves
    out the leg torques (``leg_tau`` (0, 6), ``leg_peak`` empty)."""
    if not legs and leg_torque_max is not None:
        raise ValueError("the leg torques are needed to check leg_torque_max")
    rule, splitter = split_rule(geo, ankles)
    sp = splitter(geo, arch)
    tau = np.zeros((0, len(LEG_JOINTS)))
    peak: dict[str, float] = {}
    if legs:
        tau = leg_torques(full, geo, q, qd, qdd, sp)[:, list(LEG_JOINTS)]
        peak = dict(zip(LEG_JOINT_NAMES, np.abs(tau).max(axis=0).tolist(), strict=True))
    return FeetReport(
        sp,
        float(min(sp.rear_fz.min(), sp.front_fz.min())),
        float(friction_ratios(sp).max()),
        tau,
        peak,
        leg_torque_max,
        rule,
    )
