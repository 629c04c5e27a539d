"""Movement stage 3 (fig. 5): the front foot rotates about its heel to flat, then the rear foot
about its toe to the toe-off angle of the next step; the crutch tip stays down, both ankles are
passive, six joints are actuated (mobility table, eq. 2). The paper plans and analyses only
stages 1 and 2; every choice below is a MODEL.md N-S3 entry.

Model (N-S3.5): the chain of ``engine.model.full_model`` re-rooted at the rear toe, with one
more coordinate φ_r (``phi_rear``), the rear foot's angle to the ground (heel up > 0, the sign
of eq. (4)'s θ_a): q = (θ1l … θ1r, φ_r) (N, 10). Every absolute direction turns with the rear
foot, φ_k = A_k q[:9] + φ0_k + φ_r, and the rear ankle sits at toe + l_af·e(φ_r − π/2) +
L0·e(φ_r), so with φ_r = 0 every point is where ``full_model`` puts it. The rear foot is a body
here (its mass and ankle motor move in the second sub-phase).

Constrained inverse dynamics (eqs. 19–21 extended): M q̈ + B + G = Sᵀτ + Jᵀλ with the six
actuators S (θ2l θ3l θ5 d6 θ3r θ2r) and five multipliers λ: the crutch tip (2, eq. 14), the
front heel (2) and one moment — in sub-phase 1 the rear foot's flatness φ_r = 0 (its
multiplier is the ground's moment on the rear foot about its toe, F_z·(toe − CoP)), in
sub-phase 2 the front foot's flatness (the moment about its heel, −F_z·(CoP − heel)). The
rear toe's force follows from whole-body momentum balance (A21). Eleven unknowns in ten
equations: one free internal force, resolved by ``engine.redundancy`` (N-S3.6). Springs at
the lumbar joint (N-J12) and at the ankles (N-S3.12) are known torques: their rows balance
h − τ_spring and they are ``tau``'s columns; motors there stay idle (τ = 0).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import dynamics, kinematics
from .ik import two_link
from .model import ChainModel, full_model
from .params import Body, Scenario
from .planning import RestToRestCubic, plan_stage1
from .reasons import Reason, reason
from .redundancy import Conditions, Resolution, actuated_split, resolve
from .stage1 import (
    Motion,
    check_crutch_travel,
    crutch_ik,
    friction_ratio,
    joint_spring,
    lumbar_spring,
)

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]

#: The ten coordinates of stage 3: eq. (1) and the rear foot's angle to the ground.
JOINT_NAMES3 = (
    "theta1l",
    "theta2l",
    "theta3l",
    "theta4",
    "theta5",
    "d6",
    "theta3r",
    "theta2r",
    "theta1r",
    "phi_rear",
)
#: The six actuated joints (mobility table: both ankles and θ4 passive) and their efforts.
ACTUATED3 = (1, 2, 4, 5, 6, 7)
ACTUATOR_NAMES3 = ("tau2l", "tau3l", "tau5", "f6", "tau3r", "tau2r")
PHI = 9
SUBPHASES = ("front_heel_rotation", "rear_toe_rotation")
#: l ↔ r: the next step's stance leg is this step's front leg (eq. 1 order).
MIRROR = np.array([8, 7, 6, 3, 4, 5, 2, 1, 0])
#: Multiplier columns of the unknowns x = [τ (6); λ_crutch (2); λ_heel (2); λ_moment (1)].
TAU, CRUTCH, HEEL, MOMENT = slice(0, 6), slice(6, 8), slice(8, 10), 10


def stage3_model(sc: Scenario, full: ChainModel | None = None) -> ChainModel:
    """The full chain re-rooted at the rear toe (l_af, 0) with φ_r as a tenth coordinate
    (module docstring); the rear foot (M0, centre ``com_fractions[0]``·L0 below the ankle) and
    its ankle motor become moving masses."""
    full = full or full_model(sc)
    b = sc.body
    K, P = full.A.shape[0], full.L.shape[0]
    A = np.zeros((K + 2, 10))
    A[:K, :9] = full.A
    A[:, PHI] = 1.0
    phi0 = np.r_[full.phi0, 0.0, -np.pi / 2]  # foot_l (sole → ankle), foot_l_back (toe → heel)
    L = np.zeros((P + 3, K + 2))
    L[:P, :K] = full.L
    L[:P, K], L[:P, K + 1] = b.L0, b.l_af  # every point hangs below the rear ankle
    foot_com = np.zeros(K + 2)
    foot_com[K], foot_com[K + 1] = (1 - b.com_fractions[0]) * b.L0, b.l_af
    L[P + 1, K + 1] = b.l_af + b.l_ab  # heel_l; toe_l is the base (all zero)
    L[P + 2] = foot_com
    D = np.zeros_like(L)
    D[:P, :K] = full.D
    mass = np.r_[full.mass, 0.0, 0.0, b.M0]
    mass[full.index("ankle_l")] += b.motor_masses[0]
    return dataclasses.replace(
        full,
        joint_names=JOINT_NAMES3,
        point_names=full.point_names + ("toe_l", "heel_l", "foot_l_com"),
        base=np.array([b.l_af, 0.0]),
        A=A,
        phi0=phi0,
        L=L,
        D=D,
        mass=mass,
        inertia=np.r_[full.inertia, 0.0, 0.0, b.M0 * b.L0**2 / 12],
        body_dir=np.r_[full.body_dir, -1, -1, K],
        armature=None if full.armature is None else np.r_[full.armature, 0.0],  # φ_r has none
    )


@njit(cache=True)
def _arm(length: float, s: float, c: float, w: float, a: float) -> tuple:
    """r = ℓ·e(φ) (x, z) with its rates ṙ = ℓ φ̇ n(φ), r̈ = ℓ(φ̈ n − φ̇² e), n = (cos, −sin),
    from sin/cos ``s``, ``c`` and φ̇ ``w``, φ̈ ``a`` of one sample (φ̇² as φ̇·φ̇)."""
    lw, w2 = length * w, w * w
    return (
        length * s,
        length * c,
        lw * c,
        lw * -s,
        length * (a * c - w2 * s),
        length * (a * -s - w2 * c),
    )


@njit(cache=True)
def _sum_less(a: float, b: float) -> float:
    """``_add(a, _neg(b))`` of the array version: Python's ``sum`` from 0, then + (−b). A NaN b
    gives −b (numpy adds the negated NaN; LLVM would fold the negation into a subtraction,
    which keeps b's sign)."""
    x = 0.0 + a
    if np.isnan(b) and not np.isnan(x):
        return -b
    return x - b


@njit(cache=True)
def _arm_angles(
    sh: np.ndarray,
    kn: np.ndarray,
    psi: np.ndarray,
    shift: float,
    thigh: np.ndarray,
    foot: np.ndarray,
) -> None:
    """The angles of a sub-phase's second arms (N,) into ``thigh`` = sh − kn and ``foot`` =
    ψ + ``shift``, as the array version's ``_add(sh, _neg(kn))`` and ``_add(ψ, _const(shift))``
    (each a ``sum`` from 0). Compiled (numba): one pass instead of five array operations."""
    for i in range(sh.size):
        thigh[i] = _sum_less(sh[i], kn[i])
        foot[i] = (0.0 + psi[i]) + shift


@njit(cache=True)
def _gap_terms(
    bases: np.ndarray,
    lengths: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    sh: tuple[np.ndarray, np.ndarray],
    kn: tuple[np.ndarray, np.ndarray],
    psi: tuple[np.ndarray, np.ndarray],
    p: np.ndarray,
    pd: np.ndarray,
    pdd: np.ndarray,
) -> None:
    """The hip − ankle vector of a sub-phase and its rates (N, 2) into ``p``, ``pd``, ``pdd``:
    the hip = ``bases[0]`` + ℓ0 e(sh) + ℓ1 e(sh − kn), the ankle = ``bases[1]`` + ℓ2 e(ψ + shift)
    + ℓ3 e(ψ) (``lengths`` (4,); sin/cos of the four angles ``s``, ``c`` (4, N); the rates φ̇,
    φ̈ of sh, kn and ψ), as the array version's ``_add(_fixed(base), _arm(…), _arm(…))`` each
    (a ``sum`` from 0; the fixed point's rates 0.0) and ``_add(hip, _neg(ankle))``. Compiled
    (numba): one pass instead of ~60 array operations."""
    pts = np.empty((2, 6))  # per sample: (x, z, ẋ, ż, ẍ, z̈) of the hip and the ankle
    for i in range(p.shape[0]):
        tw, ta = _sum_less(sh[0][i], kn[0][i]), _sum_less(sh[1][i], kn[1][i])
        rates = (
            (sh[0][i], sh[1][i]),
            (tw, ta),
            ((0.0 + psi[0][i]) + 0.0, (0.0 + psi[1][i]) + 0.0),
            (psi[0][i], psi[1][i]),
        )
        for e in range(2):
            for m in range(6):
                pts[e, m] = (0.0 + bases[e, m]) if m < 2 else 0.0
            for k in range(2 * e, 2 * e + 2):
                r = _arm(lengths[k], s[k, i], c[k, i], rates[k][0], rates[k][1])
                for m in range(6):
                    pts[e, m] = pts[e, m] + r[m]
        for m in range(2):
            p[i, m] = _sum_less(pts[0, m], pts[1, m])
            pd[i, m] = _sum_less(pts[0, 2 + m], pts[1, 2 + m])
            pdd[i, m] = _sum_less(pts[0, 4 + m], pts[1, 4 + m])


def _leg_gap(
    base: np.ndarray,
    planned: tuple[Triple, Triple],
    foot_base: np.ndarray,
    foot_arms: tuple[float, float],
    psi: Triple,
    shift: float,
    b: Body,
) -> Triple:
    """hip − ankle (each (N, 2), with rates) of a sub-phase: the planned leg's ankle at
    ``base`` (2,) with its shank angle and knee ``planned``, the other ankle ℓ_a e(ψ + shift) +
    L0 e(ψ) from ``foot_base`` (``foot_arms`` = (ℓ_a, L0)) (``_gap_terms``; sin and cos by
    numpy)."""
    sh, kn = planned
    n = sh[0].size
    thigh, foot = np.empty(n), np.empty(n)
    _arm_angles(sh[0], kn[0], psi[0], shift, thigh, foot)
    angles = (sh[0], thigh, foot, psi[0])
    s = np.stack([np.sin(x) for x in angles])
    c = np.stack([np.cos(x) for x in angles])
    out = tuple(np.empty((n, 2)) for _ in range(3))
    _gap_terms(
        np.array([base, foot_base], dtype=float),
        np.array([b.L1, b.L2, *foot_arms], dtype=float),
        s,
        c,
        sh[1:],
        kn[1:],
        psi[1:],
        *out,
    )
    return out  # type: ignore[return-value]


@njit(cache=True)
def _columns_into(
    row: int,
    left: tuple[np.ndarray, np.ndarray],
    right: tuple[np.ndarray, np.ndarray],
    psi: np.ndarray,
    pelvis: np.ndarray,
    th4: np.ndarray,
    rear: bool,
    out: np.ndarray,
) -> None:
    """One sub-phase's q (or q̇, q̈) columns (``JOINT_NAMES3``) into ``out`` (N, 10) from
    ``row`` on: shank angle and knee of each leg ``left``, ``right``, the foot angle ``psi``,
    the pelvis' absolute angle and θ4 (each (n,)); ``rear``: ψ is φ_r (sub-phase 2: θ1l =
    shank − φ_r, φ_r itself), else the front foot's (θ1r = shank − ψ, φ_r = 0). As the array
    version's ``_add(x, _neg(y))`` (a ``sum`` from 0) and ``_const(0.0)``; θ5, d6 0.0 (the
    crutch's inverse kinematics fills them). Compiled (numba): one pass instead of ~40 array
    operations and the stack."""
    for i in range(psi.size):
        r = row + i
        thigh_l, thigh_r = _sum_less(left[0][i], left[1][i]), _sum_less(right[0][i], right[1][i])
        out[r, 0] = _sum_less(left[0][i], psi[i]) if rear else left[0][i]
        out[r, 1] = left[1][i]
        out[r, 2] = _sum_less(thigh_l, pelvis[i])
        out[r, 3] = th4[i]
        out[r, 4] = out[r, 5] = 0.0
        out[r, 6] = _sum_less(thigh_r, pelvis[i])
        out[r, 7] = right[1][i]
        out[r, 8] = right[0][i] if rear else _sum_less(right[0][i], psi[i])
        out[r, 9] = psi[i] if rear else 0.0


@dataclass(frozen=True)
class Stage3Plan:
    """The stage-3 plan (N-S3.2–N-S3.4) on its own clock τ ∈ [0, T3], switch at ``ts``.

    Third-order rest-to-rest polynomials (the paper's θ4 primitive, eqs. 8 and 11) per
    sub-phase: sub-phase 1 moves the rear leg's joints (shank angle, knee) from the stage-2
    pose to the switch pose and turns the front foot about its heel to flat; sub-phase 2 moves
    the front leg's joints from the switch pose to the next step's stance pose and turns the
    rear foot about its toe to ``toe_off``. Over all of T3 the pelvis' absolute angle and θ4 go
    from the stage-2 end to the next stage-1 start. The other leg and the crutch follow by
    inverse kinematics. At the switch the hip is over the two flat feet, ``hip_mid`` (2,).
    """

    T3: float
    ts: float
    heel: np.ndarray
    rear_ankle: np.ndarray
    front_ankle: np.ndarray
    tip: np.ndarray
    rear0: tuple[float, float]
    rear_mid: tuple[float, float]
    front_mid: tuple[float, float]
    front_end: tuple[float, float]
    front_foot0: float
    toe_off: float
    pelvis: RestToRestCubic
    th4: RestToRestCubic
    hip_mid: np.ndarray


#: Rows of ``full_model``'s directions used by the plan: the shank of the stance (rear) leg, the
#: pelvis, the front foot (``engine.model.FULL_DIRECTIONS``).
SHANK_L, PELVIS, FOOT_R = 0, 2, 7


def plan_stage3(
    sc: Scenario, q_start: np.ndarray, q_next: np.ndarray, full: ChainModel
) -> Stage3Plan:
    """The plan from the stage-2 end pose ``q_start`` (9,) to the next step's stage-1 start
    ``q_next`` (9,, in the next step's own frame: its stance leg is this step's front leg),
    both in eq. (1) order. Raises ``ReachabilityError`` when the switch pose is out of reach."""
    g, b = sc.gait, sc.body
    reach = b.L1 + b.L2
    heel, tip, hip0 = kinematics.positions(
        full, q_start, np.array([full.index(n) for n in ("heel_r", "tip", "hip")])
    )[0]
    rear_ankle = full.base.copy()
    front_ankle = heel + np.array([b.l_ab, b.L0])  # the front foot flat about its heel
    start, nxt = full.A @ q_start + full.phi0, full.A @ q_next + full.phi0
    # The next stance pose (its shank angle and knee) is the front leg's at the end.
    front_end = (float(nxt[SHANK_L]), float(q_next[1]))
    sh, kn = front_end
    hip_end = front_ankle + b.L1 * _e(sh) + b.L2 * _e(sh - kn)
    # At the switch: midway, stage3_hip_dip below the straight-leg height over both feet.
    x_mid = 0.5 * (hip0[0] + hip_end[0])
    far = max(abs(x_mid - rear_ankle[0]), abs(front_ankle[0] - x_mid))
    z_mid = rear_ankle[1] + np.sqrt(max(reach**2 - far**2, 0.0)) - g.stage3_hip_dip
    hip_mid = np.array([x_mid, z_mid])
    T3 = g.T3
    return Stage3Plan(
        T3=T3,
        ts=g.stage3_split * T3,
        heel=heel,
        rear_ankle=rear_ankle,
        front_ankle=front_ankle,
        tip=tip,
        rear0=(float(start[SHANK_L]), float(q_start[1])),
        rear_mid=_static_leg(hip_mid - rear_ankle, b, "hip over the rear foot (stage-3 switch)"),
        front_mid=_static_leg(hip_mid - front_ankle, b, "hip over the front foot (stage-3 switch)"),
        front_end=front_end,
        front_foot0=float(start[FOOT_R]),
        toe_off=g.toe_off_angle,
        pelvis=RestToRestCubic(0.0, T3, float(start[PELVIS]), float(nxt[PELVIS])),
        th4=RestToRestCubic(0.0, T3, float(q_start[3]), float(q_next[3])),
        hip_mid=hip_mid,
    )


def _e(phi: float) -> np.ndarray:
    """e(φ) = (sin φ, cos φ) (2,)."""
    return np.array([np.sin(phi), np.cos(phi)])


def _static_leg(p: np.ndarray, b: Body, target: str) -> tuple[float, float]:
    """(shank angle, knee) of a leg at rest reaching ``p`` = hip − ankle (2,), knee forward."""
    zero = np.zeros((1, 2))
    (sh, _, _), (kn, _, _) = two_link(p[None], zero, zero, b.L1, b.L2, t=np.zeros(1), target=target)
    return float(sh[0]), float(kn[0])


def _cubics(t: np.ndarray, t0: float, t1: float, *ends: tuple[float, float]) -> list[Triple]:
    """Rest-to-rest cubics (eqs. 8, 11) on [t0, t1] between each (y0, y1) of ``ends``."""
    return [RestToRestCubic(t0, t1, y0, y1)(t) for y0, y1 in ends]


def stage3_motion(sc: Scenario, plan: Stage3Plan, model: ChainModel) -> tuple[Motion, np.ndarray]:
    """q, q̇, q̈ (N, 10) on the stage-3 clock and the sub-phase index per sample (N,) (0 up to
    and including the switch, then 1), by inverse kinematics of the plan."""
    n = sc.sampling.count(plan.T3, "stage 3")
    t = np.linspace(0.0, plan.T3, n)
    phase = (t > plan.ts).astype(int)
    q, qd, qdd = (np.empty((n, 10)) for _ in range(3))
    first = int(np.count_nonzero(phase == 0))  # t increases: sub-phase 0 is a prefix
    _subphase1(sc, plan, t[:first], (q, qd, qdd))
    _subphase2(sc, plan, t[first:], (q, qd, qdd), first)
    # The crutch: θ5 and d6 that keep the tip where stage 2 put it (eq. 14).
    tip = np.broadcast_to(plan.tip, (n, 2))
    still = np.zeros((n, 2))
    th5, d6 = crutch_ik(model, (q, qd, qdd), (tip, still, still), sc, model.index("shoulder"), 3)
    for i, col in ((4, th5), (5, d6)):
        q[:, i], qd[:, i], qdd[:, i] = col
    check_crutch_travel(sc, t, q[:, 5], "crutch tip (stage 3)")
    return Motion(t, q, qd, qdd), phase


def _subphase1(sc: Scenario, plan: Stage3Plan, t: np.ndarray, out: Triple) -> None:
    """Rear foot flat (φ_r = 0): rear leg joints planned, front foot about its heel; the rows
    of ``out`` (q, q̇, q̈ (N, 10)) from 0 on (``_columns_into``)."""
    b = sc.body
    (r0, k0), (r1, k1) = plan.rear0, plan.rear_mid
    shank_l, knee_l, foot = _cubics(t, 0.0, plan.ts, (r0, r1), (k0, k1), (plan.front_foot0, 0.0))
    pelvis, th4 = plan.pelvis(t), plan.th4(t)
    # Hip from the rear ankle; front ankle = heel + l_ab·e(ψ + π/2) + L0·e(ψ) (the front sole
    # turning about its heel).
    gap = _leg_gap(
        plan.rear_ankle, (shank_l, knee_l), plan.heel, (b.l_ab, b.L0), foot, np.pi / 2, b
    )
    shank_r, knee_r = two_link(*gap, b.L1, b.L2, t=t, target="front ankle (stage 3)")
    for i in range(3):
        left, right = (shank_l[i], knee_l[i]), (shank_r[i], knee_r[i])
        _columns_into(0, left, right, foot[i], pelvis[i], th4[i], False, out[i])


def _subphase2(sc: Scenario, plan: Stage3Plan, t: np.ndarray, out: Triple, row: int) -> None:
    """Front foot flat: front leg joints planned, rear foot about its toe (φ_r from 0); the
    rows of ``out`` from ``row`` on."""
    b = sc.body
    (s0, k0), (s1, k1) = plan.front_mid, plan.front_end
    shank_r, knee_r, phi = _cubics(t, plan.ts, plan.T3, (s0, s1), (k0, k1), (0.0, plan.toe_off))
    pelvis, th4 = plan.pelvis(t), plan.th4(t)
    # Hip from the front ankle; rear ankle = toe + l_af·e(φ − π/2) + L0·e(φ).
    toe = np.array([b.l_af, 0.0])
    gap = _leg_gap(plan.front_ankle, (shank_r, knee_r), toe, (b.l_af, b.L0), phi, -np.pi / 2, b)
    shank_l, knee_l = two_link(*gap, b.L1, b.L2, t=t, target="rear ankle (stage 3)")
    for i in range(3):
        left, right = (shank_l[i], knee_l[i]), (shank_r[i], knee_r[i])
        _columns_into(row, left, right, phi[i], pelvis[i], th4[i], True, out[i])


@dataclass(frozen=True)
class Stage3Result:
    """Stage 3's inverse dynamics and verdict.

    ``motion`` (q (N, 10) in ``JOINT_NAMES3`` order, t on the stage-3 clock); ``phase`` (N,)
    0/1 (``SUBPHASES``); ``tau`` (N, 10) generalised forces (0 at θ1l, θ4, θ1r, φ_r);
    ``actuators`` (N, 6) in ``ACTUATOR_NAMES3`` order; ``crutch_force``, ``front_force``,
    ``rear_force`` (N, 2) ground-on-body (tangential x, normal z) [N]; ``rear_cop_x`` (N,) the
    rear foot's pressure centre while flat (NaN while it pivots) and ``front_cop_x`` the front
    foot's while flat [m, world x]; ``mu_*`` the critical μ of eq. (22) per contact;
    ``resolution`` the redundancy rule's solution (``engine.redundancy``); ``feasible`` and
    ``reason`` the verdict; ``h`` (N, 10) M q̈ + B + G."""

    motion: Motion
    phase: np.ndarray
    tau: np.ndarray
    actuators: np.ndarray
    crutch_force: np.ndarray
    front_force: np.ndarray
    rear_force: np.ndarray
    moment: np.ndarray
    rear_cop_x: np.ndarray
    front_cop_x: np.ndarray
    mu_crutch: float
    mu_front: float
    mu_rear: float
    contact_ok: bool
    within_bounds: bool
    peak: dict[str, float]
    feasible: bool
    reason: Reason
    resolution: Resolution
    h: np.ndarray
    smoothing_samples: int
    conditions: tuple[str, ...]


def _rows(
    model: ChainModel, q: np.ndarray, phase: np.ndarray, trig: kinematics.Trig | None = None
) -> np.ndarray:
    """The constraint Jacobian J (N, 5, 10): crutch tip (2), front heel (2) and the flat foot's
    angle (1): φ_r in sub-phase 1, the front foot's direction in sub-phase 2 (``trig``: the
    directions' sines and cosines at q, if known)."""
    pts = np.array([model.index("tip"), model.index("heel_r")])
    J = kinematics.jacobians(model, q, pts, trig=trig).reshape(q.shape[0], 4, -1)
    out = np.empty((q.shape[0], 5, J.shape[2]))
    _with_flat_row(J, phase, np.eye(10)[PHI], model.A[7], out)  # foot_r direction row
    return out


@njit(cache=True)
def _with_flat_row(
    J: np.ndarray, phase: np.ndarray, rear: np.ndarray, front: np.ndarray, out: np.ndarray
) -> None:
    """``out`` (N, r + 1, n) = J (N, r, n) with the flat foot's row below: ``rear`` (n,) in
    sub-phase 0, ``front`` in 1 (the array version's ``np.where`` and ``np.concatenate``, copies
    both). Compiled (numba): one pass instead of a mask, a choice and a concatenation."""
    N, r, n = J.shape
    for i in range(N):
        for k in range(r):
            for j in range(n):
                out[i, k, j] = J[i, k, j]
        row = rear if phase[i] == 0 else front
        for j in range(n):
            out[i, r, j] = row[j]


def _row(*terms: tuple[int, float]) -> np.ndarray:
    """A row over the unknowns x = [τ (6); λ_c (2); λ_h (2); λ_m] from (index, coefficient)."""
    v = np.zeros(11)
    for k, c in terms:
        v[k] += c
    return v


@functools.lru_cache(maxsize=64)
def _condition_rows(
    mu_crutch: float, mu_foot: float, sole: float, bounded: tuple[int, ...]
) -> tuple[tuple[str, ...], np.ndarray, tuple[str, ...], np.ndarray]:
    """The names and rows G (2, m, 11) (one set per sub-phase) of ``_conditions``' soft and hard
    conditions: they depend on the friction coefficients, the sole's length and the bounded
    actuators (indices into τ) alone, so they are formed once for them (read-only; μ and the
    sole are validated positive and finite, so equal keys are the same numbers)."""
    soft: list[tuple[str, np.ndarray]] = []
    for name, (ix, iz), mu in (("crutch", (6, 7), mu_crutch), ("front", (8, 9), mu_foot)):
        soft.append((f"{name}_normal", _row((iz, 1.0))))
        for s in (1.0, -1.0):
            soft.append((f"{name}_friction", _row((iz, mu), (ix, -s))))
    rx, rz = -_row((6, 1.0), (8, 1.0)), -_row((7, 1.0), (9, 1.0))
    soft.append(("rear_normal", rz))
    for s in (1.0, -1.0):
        soft.append(("rear_friction", mu_foot * rz - s * rx))
    m = _row((10, 1.0))
    # The flat foot's pressure centre: the rear's in sub-phase 0, the front's in 1 (rows per
    # sub-phase, ``Conditions.segment``).
    soft.append(("cop_on_sole", np.stack([m, -m]) / sole))
    soft.append(("cop_on_sole", np.stack([sole * rz - m, sole * _row((9, 1.0)) + m]) / sole))
    hard = [(ACTUATOR_NAMES3[i], _row((i, -s))) for i in bounded for s in (1.0, -1.0)]

    def pack(items: list[tuple[str, np.ndarray]]) -> tuple[tuple[str, ...], np.ndarray]:
        G = np.stack([np.broadcast_to(Gi, (2, 11)) for _, Gi in items], axis=1)
        G.flags.writeable = False
        return tuple(nm for nm, _ in items), G

    return *pack(soft), *pack(hard)


def _conditions(sc: Scenario, phase: np.ndarray, r0: np.ndarray) -> tuple[Conditions, Conditions]:
    """Soft (contacts, in N) and hard (actuator bounds) conditions G x + g ≥ 0 on the unknowns;
    the rear force is r0 − λ_c − λ_h (momentum balance, r0 (N, 2)). Per contact: normal ≥ 0
    and μ·normal ∓ tangential ≥ 0 (eq. 22); the flat foot's pressure centre on its sole,
    0 ≤ s·F_z ≤ ℓ·F_z with s·F_z = λ_m (rear, sub-phase 1) or −λ_m (front, sub-phase 2),
    divided by the sole length ℓ. A row is (11,) or, per sub-phase, (2, 11)
    (``_condition_rows``); g (N, m) per sample."""
    N = phase.size
    fr, b = sc.friction, sc.body
    limits = {2: sc.bounds.tau5_max, 3: sc.bounds.f6_max}
    if sc.bounds.leg_torque_max is not None:
        limits.update(dict.fromkeys((0, 1, 4, 5), sc.bounds.leg_torque_max))
    soft_names, soft_G, hard_names, hard_G = _condition_rows(
        fr.mu_crutch, fr.mu_foot, b.l_af + b.l_ab, tuple(limits)
    )
    zero = np.zeros(N)
    rear = [r0[:, 1], *(fr.mu_foot * r0[:, 1] - s * r0[:, 0] for s in (1.0, -1.0))]
    soft_g = np.stack([zero] * 6 + rear + [zero, np.where(phase == 0, r0[:, 1], 0.0)], axis=1)
    hard_g = np.stack([np.full(N, lim) for lim in limits.values() for _ in (1.0, -1.0)], axis=1)
    return (
        Conditions(soft_G, soft_g, soft_names, phase),
        Conditions(hard_G, hard_g, hard_names, phase),
    )


def stage3_analysis(
    sc: Scenario, q_start: np.ndarray, q_next: np.ndarray, full: ChainModel | None = None
) -> Stage3Result:
    """Plan (``plan_stage3``), inverse kinematics and the constrained inverse dynamics of the
    module docstring, from the stage-2 end pose ``q_start`` (9,) to the next step's stage-1
    start ``q_next`` (9,, in its own frame; ``plan_stage3``)."""
    full = full or full_model(sc)
    model = stage3_model(sc, full)
    plan = plan_stage3(sc, q_start, q_next, full)
    motion, phase = stage3_motion(sc, plan, model)
    q, qd, qdd = motion.q, motion.qd, motion.qdd
    N = q.shape[0]
    trig = kinematics.direction_trig(model, q)  # shared by the dynamics and the constraints
    h, mom = dynamics.inverse_dynamics_and_momentum(model, q, qd, qdd, trig=trig)
    # Springs (as in stage 1): the lumbar one (N-J2) in θ4's row, the ankles' (N-J10, N-S3.12;
    # rest_angle null: each at rest where stage 2 holds it, the stage-3 start) in θ1l's and
    # θ1r's; each row balances h_p − τ_spring.
    lumbar = sc.joints.lumbar  # stage 1's plan only for a lumbar spring's default rest angle
    default_rest = lumbar.kind == "spring" and lumbar.rest_angle is None
    rest4 = plan_stage1(sc).th4.y1 if default_rest else 0.0
    springs = {
        3: lumbar_spring(sc, q[:, 3], rest4),
        **{i: joint_spring(sc.joints.ankles, q[:, i], float(q[0, i]), qd[:, i]) for i in (0, 8)},
    }
    springs = {i: torque for i, torque in springs.items() if torque is not None}
    if springs:
        h = h.copy()
        for i, torque in springs.items():
            h[:, i] -= torque
    # Eq. (20) with Ẽ = [Sᵀ Jᵀ]: the passive rows fix λ given the free moment, then τ.
    x0, n = actuated_split(h, _rows(model, q, phase, trig), ACTUATED3, MOMENT - 6)
    weight = model.mass.sum() * model.gravity
    r0 = mom + np.array([0.0, weight])  # A21: rear = Σ m p̈ − Σ m g⃗ − λ_c − λ_h
    soft, hard = _conditions(sc, phase, r0)
    width = int(round(sc.options.redundancy_smoothing * sc.sampling.rate_hz)) // 2 * 2 + 1
    res = resolve(x0, n, soft, hard, width=width, segments=phase)
    x = res.x
    act = x[:, TAU]
    tau = np.zeros((N, 10))
    tau[:, list(ACTUATED3)] = act
    for i, torque in springs.items():
        tau[:, i] = torque  # the springs' applied torques
    lc, lh, lm = x[:, CRUTCH], x[:, HEEL], x[:, MOMENT]
    rear = r0 - lc - lh
    pts = kinematics.positions(
        model, q[:1], np.array([model.index("toe_l"), model.index("heel_r")])
    )[0]
    one = phase == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        rear_cop = np.where(one, pts[0, 0] - lm / rear[:, 1], np.nan)
        front_cop = np.where(one, np.nan, pts[1, 0] - lm / lh[:, 1])
    fc, ff, frr = friction_ratio(lc), friction_ratio(lh), friction_ratio(rear)
    peaks = np.abs(act).max(axis=0)  # the columns' at once: of |τ| ≥ +0, no zero sign to pick
    peak = {nm: float(peaks[i]) for i, nm in enumerate(ACTUATOR_NAMES3)}
    contact_ok = bool(lc[:, 1].min() > 0 and lh[:, 1].min() > 0 and rear[:, 1].min() > 0)
    within = bool(res.hard_min.min() >= -1e-9 * max(sc.bounds.tau5_max, sc.bounds.f6_max))
    verdict = _verdict(sc, res, soft, hard, motion.t, phase)
    return Stage3Result(
        motion=motion,
        phase=phase,
        tau=tau,
        actuators=act,
        crutch_force=lc,
        front_force=lh,
        rear_force=rear,
        moment=lm,
        rear_cop_x=rear_cop,
        front_cop_x=front_cop,
        mu_crutch=float(fc.max()),
        mu_front=float(ff.max()),
        mu_rear=float(frr.max()),
        contact_ok=contact_ok,
        within_bounds=within,
        peak=peak,
        feasible=verdict.code == "feasible",
        reason=verdict,
        resolution=res,
        h=h,
        smoothing_samples=width,
        conditions=soft.names,
    )


#: A failing stage-3 margin's name (``_conditions``) → its reason code.
MARGIN_CODES = {
    "crutch_normal": "crutch_contact_lost_stage3",
    "front_normal": "front_contact_lost_stage3",
    "rear_normal": "rear_contact_lost_stage3",
    "crutch_friction": "crutch_slip_stage3",
    "front_friction": "front_slip_stage3",
    "rear_friction": "rear_slip_stage3",
}


def _verdict(
    sc: Scenario,
    res: Resolution,
    soft: Conditions,
    hard: Conditions,
    t: np.ndarray,
    phase: np.ndarray,
) -> Reason:
    """The first failing condition in time (then in the order of ``_conditions``): an
    actuator bound where no admissible internal force exists, else the margin the best
    internal force leaves negative; ``feasible`` when every sample has a feasible one."""
    if res.feasible.all():
        return reason(
            "feasible", "every stage-3 sample has an internal force meeting every condition"
        )
    k = int(np.argmax(~res.feasible))
    if not res.admissible[k]:
        a, b = hard.along(res.x0[k : k + 1], res.n[k : k + 1], slice(k, k + 1))
        j = int(np.argmin(a[0] + b[0] * res.z[k]))
        return reason(
            "actuator_bound_stage3",
            f"{hard.names[j]} exceeds its bound by {-(a[0, j] + b[0, j] * res.z[k]):.4g} at "
            f"t = {t[k]:.3f} s of stage 3 for every internal force",
        )
    name = soft.names[int(res.binding[k])]
    code = MARGIN_CODES.get(name, ("rear_cop_stage3", "front_cop_stage3")[int(phase[k])])
    return reason(
        code,
        f"{name} margin {res.margin[k]:.4g} N at t = {t[k]:.3f} s of stage 3 with the best "
        f"internal force (friction.mu_crutch = {sc.friction.mu_crutch:.4g}, "
        f"friction.mu_foot = {sc.friction.mu_foot:.4g})",
    )
