"""Movement stage 2: the under-actuated crutch swing, eqs. (23)–(29).

The legs are frozen at the stage-1 final pose (A22), leaving q = (θ4, θ5, d6) with θ4 passive.
Along the geometric path q(s) (eqs. 11–12, s = nominal time, A18) eq. (25) reads

    a(s)·s̈ + b(s)·ṡ² + c(s) = (τ4, τ5, f6),  c = ID(q, 0, 0), a = ID(q, 0, q′) − c,
    b = ID(q, q′, q″) − c                                            (toppra's coefficients)

and its θ4 row (τ4 = 0) is eq. (27): A·s̈ + B·ṡ² + C = 0 with A, B, C = a₀, b₀, c₀ (A17).
With w = ṡ², eq. (27) is the linear ODE dw/ds = −2(B·w + C)/A, so w(s) = α(s)·w0 + β(s) and
τ5, f6 are affine in w0 = ṡ0²: the feasible ṡ0 interval is exact (``method="exact"``). The
paper's shooting search on eq. (28) is kept as ``method="shooting"``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import cumulative_simpson, odeint, solve_ivp
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from . import dynamics, kinematics
from .model import ChainModel, reduced_model
from .params import Sampling, Scenario
from .planning import Stage2Plan, plan_stage2
from .stage1 import Motion, check_crutch_travel, crutch_ik


@dataclass(frozen=True)
class Path:
    """q(s), q′(s), q″(s) of the reduced model, (K, 3) each, on the grid ``s`` (K,)."""

    s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


@dataclass(frozen=True)
class Stage2Setup:
    """The reduced model and the geometric path; ``q_legs`` is the frozen stage-1 final pose."""

    model: ChainModel
    plan: Stage2Plan
    q_full_final: np.ndarray

    def path(self, s: np.ndarray, sc: Scenario) -> Path:
        """Eqs. (11)–(12) through the crutch inverse kinematics: q(s) and its s-derivatives."""
        s = np.asarray(s, dtype=float)
        th4 = self.plan.th4(s)
        z = np.zeros_like(s)
        q_up = tuple(np.stack([th4[i], z, z], axis=1) for i in range(3))
        xc, zc = self.plan.xc(s), self.plan.zc(s)
        tip = tuple(np.stack([xc[i], zc[i]], axis=1) for i in range(3))
        th5, d6 = crutch_ik(self.model, q_up, tip, sc, self.model.index("shoulder"), 0)
        q, dq, ddq = (np.stack([th4[i], th5[i], d6[i]], axis=1) for i in range(3))
        check_crutch_travel(sc, s, d6[0], "crutch tip (stage 2)")
        return Path(s, q, dq, ddq)


def stage2_setup(sc: Scenario, q_full_final: np.ndarray, full: ChainModel) -> Stage2Setup:
    """Reduced model rooted at the lower-back joint of the frozen final stage-1 pose (A22)."""
    q_full_final = np.asarray(q_full_final, dtype=float)
    base = kinematics.positions(full, q_full_final, np.array([full.index("lowback")]))[0, 0]
    pelvis = float(kinematics.link_angles(full, q_full_final)[0, 2])
    return Stage2Setup(reduced_model(sc, base, pelvis), plan_stage2(sc), q_full_final)


@dataclass(frozen=True)
class Coefficients:
    """Eq. (25)/(27) coefficients on a path grid: ``a``, ``b``, ``c`` (K, 3); A, B, C = row θ4."""

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray

    @property
    def A(self) -> np.ndarray:
        return self.a[:, 0]

    @property
    def B(self) -> np.ndarray:
        return self.b[:, 0]

    @property
    def C(self) -> np.ndarray:
        return self.c[:, 0]


def coefficients(model: ChainModel, path: Path) -> Coefficients:
    """a = ID(q, 0, q′) − c, b = ID(q, q′, q″) − c, c = ID(q, 0, 0) (eqs. 25, 27; A17), sharing
    sin/cos of the directions; ID needs no Jacobians (``dynamics.inverse_dynamics``)."""
    q, zero = path.q, np.zeros_like(path.q)
    trig = kinematics.direction_trig(model, q)
    c = dynamics.inverse_dynamics(model, q, zero, zero, trig=trig)
    a = dynamics.inverse_dynamics(model, q, zero, path.dq, trig=trig) - c
    b = dynamics.inverse_dynamics(model, q, path.dq, path.ddq, trig=trig) - c
    return Coefficients(path.s, a, b, c)


@dataclass(frozen=True)
class Limit:
    """What sets one end of the ṡ0 interval: ``constraint`` (e.g. ``"tau5 <= bound"``,
    ``"w > 0"``), at path parameter ``s`` [s] and time fraction ``where`` of the path [0, 1]."""

    constraint: str
    s: float
    where: float

    def to_dict(self) -> dict:
        return {"constraint": self.constraint, "s": self.s, "where": self.where}


@dataclass(frozen=True)
class Interval:
    """Feasible ṡ0 interval [lo, hi] (1/s) or empty (``lo``/``hi`` None) with the reason."""

    feasible: bool
    reason: str
    lo: float | None = None
    hi: float | None = None
    lo_limit: Limit | None = None
    hi_limit: Limit | None = None
    singular_s: float | None = None


def _singularity(co: Coefficients) -> float | None:
    """First s where A(s) vanishes or changes sign (eq. 28 divides by A), or None."""
    A = co.A
    scale = np.abs(A).max()
    if not np.isfinite(scale) or scale == 0:
        return float(co.s[0])
    bad = np.abs(A) <= 1e-9 * scale
    flips = np.flatnonzero(np.sign(A[1:]) != np.sign(A[:-1]))
    candidates = []
    if bad.any():
        candidates.append(float(co.s[int(np.argmax(bad))]))
    if flips.size:
        i = flips[0]
        candidates.append(float(co.s[i] - A[i] * (co.s[i + 1] - co.s[i]) / (A[i + 1] - A[i])))
    return min(candidates) if candidates else None


def _singular_reason(co: Coefficients, sing: float) -> str:
    frac = (sing - co.s[0]) / (co.s[-1] - co.s[0])
    why = (
        "q′(s0) = 0 at the start, as with clamped splines (A4)"
        if frac == 0.0
        else "the passive joint's inertial coupling to the path, A = bᵀM(q)q′, changes sign"
    )
    return (
        f"time scaling is singular at s = {sing:.4f} s ({100 * frac:.0f} % of the path): "
        f"A(s) = 0 and eq. (28) cannot be solved for the path acceleration; {why}"
    )


@dataclass(frozen=True)
class Affine:
    """w(s) = α(s)·w0 + β(s) and the torques τ5, f6 = P·w0 + Q on the grid (exact method)."""

    alpha: np.ndarray
    beta: np.ndarray
    P: np.ndarray  # (K, 2) for τ5, f6
    Q: np.ndarray


def affine_solution(co: Coefficients) -> Affine:
    """Integrate dα/ds = −2Bα/A, dβ/ds = −2(Bβ + C)/A exactly (quadrature on the grid)."""
    A, B, C = co.A, co.B, co.C
    log_alpha = cumulative_simpson(-2 * B / A, x=co.s, initial=0.0)
    alpha = np.exp(log_alpha)
    beta = alpha * cumulative_simpson(-2 * C / (A * alpha), x=co.s, initial=0.0)
    k = co.b[:, 1:] - co.a[:, 1:] * (B / A)[:, None]  # τ_j = k_j·w + m_j, from s̈ = −(Bw + C)/A
    m = co.c[:, 1:] - co.a[:, 1:] * (C / A)[:, None]
    return Affine(alpha, beta, k * alpha[:, None], k * beta[:, None] + m)


def exact_interval(co: Coefficients, bounds: tuple[float, float]) -> tuple[Interval, Affine | None]:
    """The exact feasible ṡ0 interval under |τ5| ≤ bound, |f6| ≤ bound, w > 0 on [s0, s_f)."""
    sing = _singularity(co)
    if sing is not None:
        return Interval(False, _singular_reason(co, sing), singular_s=sing), None
    aff = affine_solution(co)
    s = co.s
    span = s[-1] - s[0]
    lows: list[tuple[float, str, int]] = [(0.0, "sdot0 > 0", 0)]
    highs: list[tuple[float, str, int]] = []
    # w > 0 on [s0, s_f): α > 0, so w0 > −β/α (the end point s_f may reach w = 0: lands at rest).
    wl = -aff.beta[1:] / aff.alpha[1:]
    i = int(np.argmax(wl))
    lows.append((float(wl[i]), "w > 0", i + 1))
    names = ("tau5", "f6")
    for j, bound in enumerate(bounds):
        P, Q = aff.P[:, j], aff.Q[:, j]
        for sign in (1.0, -1.0):  # sign·(P w0 + Q) ≤ bound
            p, r = sign * P, bound - sign * Q
            label = (
                f"{names[j]} <= {names[j]}_max" if sign > 0 else f"{names[j]} >= -{names[j]}_max"
            )
            pos, neg, zer = p > 0, p < 0, p == 0
            if np.any(zer & (r < 0)):
                k = int(np.argmax(zer & (r < 0)))
                highs.append((-math.inf, label, k))
            if pos.any():
                ub = np.where(pos, r / np.where(pos, p, 1.0), np.inf)
                k = int(np.argmin(ub))
                highs.append((float(ub[k]), label, k))
            if neg.any():
                lb = np.where(neg, r / np.where(neg, p, 1.0), -np.inf)
                k = int(np.argmax(lb))
                lows.append((float(lb[k]), label, k))
    lo = max(lows, key=lambda x: x[0])
    hi = min(highs, key=lambda x: x[0]) if highs else (math.inf, "none", len(s) - 1)

    def limit(x: tuple[float, str, int]) -> Limit:
        return Limit(x[1], float(s[x[2]]), float((s[x[2]] - s[0]) / span))

    if not (lo[0] < hi[0]) or not math.isfinite(hi[0]):
        if not math.isfinite(hi[0]) and hi[0] > 0:
            reason = "no upper bound on sdot0"
        elif hi[0] < 0:
            reason = (
                f"no feasible sdot0: {hi[1]} is violated at s = {s[hi[2]]:.4f} s "
                f"({100 * (s[hi[2]] - s[0]) / span:.0f} % of the path) for every "
                "sdot0 > 0 (the actuator bound is too small for this crutch swing)"
            )
        else:
            reason = (
                f"no feasible sdot0: {lo[1]} at s = {s[lo[2]]:.4f} s needs sdot0 >= "
                f"{math.sqrt(max(lo[0], 0.0)):.4g} 1/s but {hi[1]} at s = {s[hi[2]]:.4f} s "
                f"needs sdot0 <= {math.sqrt(hi[0]):.4g} 1/s"
            )
        return Interval(False, reason, lo_limit=limit(lo), hi_limit=limit(hi)), aff
    return Interval(
        True, "feasible", math.sqrt(max(lo[0], 0.0)), math.sqrt(hi[0]), limit(lo), limit(hi)
    ), aff


def shooting_feasible(
    sdot0: float,
    splines: tuple[CubicSpline, ...],
    s_span: tuple[float, float],
    bounds: tuple[float, float],
) -> bool:
    """Eq. (28) integrated from (s0, ṡ0) to the event s = s_f; feasible if it gets there with
    ṡ ≥ 0 and |τ5|, |f6| within the bounds along the way (torques from eq. 25)."""
    a, b, c = splines
    s0, sf = s_span

    def rhs(_t, x):
        A, B, C = a(x[0])[0], b(x[0])[0], c(x[0])[0]
        return [x[1], -(B * x[1] ** 2 + C) / A]

    def reach(_t, x):
        return x[0] - sf

    def stop(_t, x):
        return x[1]

    reach.terminal, stop.terminal, stop.direction = True, True, -1
    T = 50.0 * (sf - s0) / max(sdot0, 1e-3)
    sol = solve_ivp(
        rhs, (0.0, T), [s0, sdot0], events=(reach, stop), rtol=1e-10, atol=1e-12, dense_output=True
    )
    if sol.t_events[0].size == 0:
        return False
    tf = sol.t_events[0][0]
    tt = np.linspace(0.0, tf, 2001)
    sv, sd = sol.sol(tt)
    sv = np.clip(sv, s0, sf)
    A, B, C = a(sv), b(sv), c(sv)
    sdd = -(B[:, 0] * sd**2 + C[:, 0]) / A[:, 0]
    tau = A[:, 1:] * sdd[:, None] + B[:, 1:] * (sd**2)[:, None] + C[:, 1:]
    return bool(
        np.all(np.abs(tau[:, 0]) <= bounds[0] * (1 + 1e-9))
        and np.all(np.abs(tau[:, 1]) <= bounds[1] * (1 + 1e-9))
    )


def shooting_interval(
    co: Coefficients,
    bounds: tuple[float, float],
    sdot_max: float = 20.0,
    scan: int = 200,
    tol: float = 1e-7,
) -> Interval:
    """The paper's method: scan ṡ0 ∈ (0, sdot_max], then bisect both ends of the feasible set."""
    sing = _singularity(co)
    if sing is not None:
        return Interval(False, _singular_reason(co, sing), singular_s=sing)
    splines = (CubicSpline(co.s, co.a), CubicSpline(co.s, co.b), CubicSpline(co.s, co.c))
    span = (float(co.s[0]), float(co.s[-1]))
    grid = np.linspace(sdot_max / scan, sdot_max, scan)
    ok = [shooting_feasible(v, splines, span, bounds) for v in grid]
    if not any(ok):
        return Interval(False, f"no feasible sdot0 found on (0, {sdot_max}] by shooting")
    first = ok.index(True)
    last = len(ok) - 1 - ok[::-1].index(True)

    def bisect(bad: float, good: float) -> float:
        while abs(good - bad) > tol:
            mid = 0.5 * (bad + good)
            if shooting_feasible(mid, splines, span, bounds):
                good = mid
            else:
                bad = mid
        return good

    lo = bisect(0.0 if first == 0 else grid[first - 1], grid[first])
    hi = grid[last] if last == len(grid) - 1 else bisect(grid[last + 1], grid[last])
    return Interval(True, "feasible (shooting)", lo, hi)


def choose_sdot0(interval: Interval, choice: str | float) -> tuple[float | None, str]:
    """ṡ0 from ``lowest`` / ``mid`` / ``highest`` / a number inside the interval (A18)."""
    if not interval.feasible:
        return None, interval.reason
    lo, hi = interval.lo, interval.hi
    assert lo is not None and hi is not None
    if choice == "lowest":
        open_end = (
            interval.lo_limit is not None
            and interval.lo_limit.constraint == "w > 0"
            and interval.lo_limit.where < 1.0
        )
        # w = 0 inside the path would stall the crutch: stay a hair above an open lower end.
        return (lo + 1e-6 * (hi - lo) if open_end or lo == 0 else lo), "lowest feasible"
    if choice == "mid":
        return 0.5 * (lo + hi), "middle of the interval"
    if choice == "highest":
        return hi, "highest feasible"
    v = float(choice)
    if not lo <= v <= hi:
        return (
            None,
            f"requested sdot0 = {v:.4g} 1/s is outside the feasible [{lo:.4g}, {hi:.4g}]",
        )
    return v, "user value"


@dataclass(frozen=True)
class Stage2Result:
    """Stage-2 outcome. ``feasible``/``reason``; on success the time law ``t``, ``s``, ``sdot``,
    ``sddot`` (K,), the motion ``q``, ``qd``, ``qdd`` (K, 3), efforts ``tau4`` (residual, ≈ 0),
    ``tau5`` [N·m], ``f6`` [N], ``tip_desired`` (K, 2) the tip on the time-scaled path,
    ``tip_nominal`` (K, 2) the path at s = t, ``tip_simulated`` (K, 2) and ``theta4_simulated``
    (K,) from the open-loop forward simulation (eq. 29), and the phase plane on the path grid."""

    feasible: bool
    reason: str
    interval: Interval
    sdot0: float | None = None
    duration: float | None = None
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdot: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sddot: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    qdd: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    tau4: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tau5: np.ndarray = field(default_factory=lambda: np.zeros(0))
    f6: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tip_desired: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tip_nominal: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tip_simulated: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    theta4_simulated: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tip_error_max: float | None = None
    theta4_error_max: float | None = None
    grid_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_chosen: np.ndarray = field(default_factory=lambda: np.zeros(0))
    P0: np.ndarray | None = None
    Q0: np.ndarray | None = None


def time_law(co: Coefficients, aff: Affine, w0: float, rate_hz: float) -> tuple[np.ndarray, ...]:
    """s(t), ṡ(t) from the exact w(s): t(s) = ∫ ds/√w (exact for w linear between grid points),
    resampled at ``rate_hz`` with a cubic Hermite interpolant (ds/dt = √w). The duration is an
    outcome, not an input, so the sample count is clipped to the allowed range, never refused."""
    w = np.maximum(aff.alpha * w0 + aff.beta, 0.0)
    r = np.sqrt(w)
    t_grid = np.concatenate([[0.0], np.cumsum(2 * np.diff(co.s) / (r[1:] + r[:-1]))])
    n = int(round(float(t_grid[-1]) * rate_hz)) + 1
    n = min(max(n, Sampling.MIN_SAMPLES), Sampling.MAX_SAMPLES)
    t = np.linspace(0.0, t_grid[-1], n)
    s = np.clip(CubicHermiteSpline(t_grid, co.s, r)(t), co.s[0], co.s[-1])
    wp = -2 * (co.B * w + co.C) / co.A  # dw/ds, eq. (27)
    w_s = np.maximum(CubicHermiteSpline(co.s, w, wp)(s), 0.0)
    return t, s, np.sqrt(w_s), float(t_grid[-1])


class _OneSample:
    """M, B, G (eqs. 15–18) and q̈ (eq. 29) of the reduced model (A22) at one sample in plain
    Python floats, closed form: the integrator's hot path (eq. 29), where numpy's per-call
    overhead on 3 × 3 arrays dominates.

    The model has two directions, the trunk φt = θ4 + φ0t and the crutch φc = θ4 + θ5 + φ0c,
    and d6 lengthens the crutch only: ℓ_jc = L_jc + D_j·d6. With the mass moments
    H_kl = Σ M_j ℓ_jk ℓ_jl, q_k = Σ M_j ℓ_jk D_j, r = Σ M_j D_j², μ_k = Σ M_j ℓ_jk, ν = Σ M_j D_j,
    the direction inertias I_k (eq. 17) and, for δ = φc − φt, n_t·n_c = cos δ, n_t·e_c = sin δ,
    n_c·e_c = 0, the sums of ``dynamics.terms`` (eqs. 15–18) close to

        M = [[H_tt + I_t + 2H_tc cos δ + H_cc + I_c,  H_tc cos δ + H_cc + I_c,  q_t sin δ],
             [·,  H_cc + I_c,  0],  [·,  ·,  r]],
        B = (β_t + β_c,  β_c,  −θ̇4² q_t cos δ − φ̇c² q_c),
        β_t = φ̇c (2ḋ6 q_t cos δ − φ̇c H_tc sin δ),  β_c = θ̇4² H_tc sin δ + 2φ̇c ḋ6 q_c,
        G = g (−μ_t sin φt − μ_c sin φc,  −μ_c sin φc,  ν cos φc),

    with, from ℓ_jc affine in d6, H_tc = H⁰_tc + q_t d6, H_cc = H⁰_cc + (2q⁰_c + r d6) d6,
    q_c = q⁰_c + r d6 and μ_c = μ⁰_c + ν d6 (⁰: at d6 = 0). ``tests/engine/test_stage2.py``
    checks it against ``dynamics.terms``.
    """

    def __init__(self, model: ChainModel) -> None:
        if model.A.tolist() != [[1, 0, 0], [1, 1, 0]] or model.D[:, 0].any():
            raise ValueError("not the reduced stage-2 model (directions trunk, crutch; A22)")
        m, (Lt, Lc), Dc = model.mass, model.L.T, model.D[:, 1]
        It, Ic = dynamics.direction_inertia(model).tolist()
        self.Jt, self.Jc = float(m @ Lt**2) + It, float(m @ Lc**2) + Ic  # H_kk + I_k at d6 = 0
        self.Htc, self.qt, self.qc, self.r = (
            float(m @ x) for x in (Lt * Lc, Lt * Dc, Lc * Dc, Dc**2)
        )
        self.gmt, self.gmc, self.gnu = (model.gravity * float(m @ x) for x in (Lt, Lc, Dc))
        self.phi0 = model.phi0.tolist()

    def terms(self, q: list[float], qd: list[float]) -> tuple[list, list, list]:
        th4, th5, d = q
        wt, w5, v = qd
        wc = wt + w5
        st, ct = math.sin(th4 + self.phi0[0]), math.cos(th4 + self.phi0[0])
        sc, cc = math.sin(th4 + th5 + self.phi0[1]), math.cos(th4 + th5 + self.phi0[1])
        cd, sd = cc * ct + sc * st, sc * ct - cc * st  # cos δ, sin δ
        qt, r = self.qt, self.r
        qc = self.qc + r * d
        Htc = self.Htc + qt * d
        Jc = self.Jc + (2 * self.qc + r * d) * d
        W = Htc * cd
        m02 = qt * sd
        M = [[self.Jt + 2 * W + Jc, W + Jc, m02], [W + Jc, Jc, 0.0], [m02, 0.0, r]]
        bc = wt * wt * Htc * sd + 2 * wc * v * qc
        B = [wc * (2 * v * qt * cd - wc * Htc * sd) + bc, bc, -wt * wt * qt * cd - wc * wc * qc]
        gc = -(self.gmc + self.gnu * d) * sc
        return M, B, [gc - self.gmt * st, gc, self.gnu * cc]

    def accel(self, q: list[float], qd: list[float], u: list[float]) -> list[float]:
        """Eq. (29): q̈ = M⁻¹(u − B − G) through the adjugate of the symmetric 3 × 3 M."""
        ((a, b, c), (_, d, e), (_, _, f)), (B0, B1, B2), (G0, G1, G2) = self.terms(q, qd)
        r0, r1, r2 = u[0] - B0 - G0, u[1] - B1 - G1, u[2] - B2 - G2
        A11, A12, A13 = d * f - e * e, c * e - b * f, b * e - c * d
        A22, A23, A33 = a * f - c * c, b * c - a * e, a * d - b * b
        det = a * A11 + b * A12 + c * A13
        return [
            (A11 * r0 + A12 * r1 + A13 * r2) / det,
            (A12 * r0 + A22 * r1 + A23 * r2) / det,
            (A13 * r0 + A23 * r1 + A33 * r2) / det,
        ]


def simulate(
    model: ChainModel,
    t: np.ndarray,
    tau: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    rtol: float = 1e-6,
) -> Motion:
    """Eq. (29): open-loop forward dynamics under τ(t) (K, 3) (cubic interpolation in t).

    LSODA (``odeint``: its stepping and output interpolation are compiled) at rtol 1e-6,
    atol 1e-9: for the defaults ~380 right-hand-side evaluations (each the closed form of
    ``_OneSample``) in ~1.5 ms, the tip within 2 µm of the converged solution over M4 5–8.5 kg.
    scipy's RK45 (``solve_ivp``, stepping in Python) took 5 ms for 5 µm at rtol 1e-5. If LSODA
    fails (a diverging motion), RK45 gives the motion up to where it stops and NaN after it."""
    spline = CubicSpline(t, tau)
    knots = spline.x.tolist()
    pieces = spline.c.transpose(1, 2, 0).tolist()  # [interval][joint]: cubic coefficients
    last = len(knots) - 2
    n = model.ndof
    one = _OneSample(model)

    def rhs(x, tt):
        i = min(max(bisect.bisect_left(knots, tt) - 1, 0), last)
        h = tt - knots[i]
        u = [((c0 * h + c1) * h + c2) * h + c3 for c0, c1, c2, c3 in pieces[i]]
        xs = x.tolist()
        return xs[n:] + one.accel(xs[:n], xs[n:], u)

    x0 = np.concatenate([q0, qd0])
    x, info = odeint(rhs, x0, t, rtol=rtol, atol=rtol * 1e-3, full_output=True)
    if info["message"] != "Integration successful.":
        sol = solve_ivp(
            lambda tt, xx: rhs(xx, tt), (t[0], t[-1]), x0, t_eval=t, rtol=rtol, atol=rtol * 1e-3
        )
        x = np.full((t.size, 2 * n), np.nan)
        x[: sol.y.shape[1]] = sol.y.T
    q, qd = np.nan_to_num(x[:, :n]), np.nan_to_num(x[:, n:])
    return Motion(t, x[:, :n], x[:, n:], dynamics.forward_dynamics(model, q, qd, spline(t)))


def stage2_analysis(sc: Scenario, setup: Stage2Setup) -> Stage2Result:
    """Exact (or shooting) ṡ0 interval, the chosen time law, eq. (25) efforts and eq. (29)."""
    model = setup.model
    grid = np.linspace(setup.plan.s0, setup.plan.sf, sc.sampling.stage2_grid)
    path = setup.path(grid, sc)
    co = coefficients(model, path)
    bounds = (sc.bounds.tau5_max, sc.bounds.f6_max)
    interval, aff = exact_interval(co, bounds)
    if sc.options.method == "shooting" and interval.singular_s is None:
        interval = shooting_interval(co, bounds)
    sdot0, why = choose_sdot0(interval, sc.options.sdot0)
    if sdot0 is None or aff is None:
        return Stage2Result(False, why, interval, grid_s=grid)
    w0 = sdot0**2
    t, s, sdot, duration = time_law(co, aff, w0, sc.sampling.rate_hz)
    p = setup.path(s, sc)
    pc = coefficients(model, p)
    w = sdot**2
    sddot = -(pc.B * w + pc.C) / pc.A  # eq. (27)
    qd = p.dq * sdot[:, None]
    qdd = p.dq * sddot[:, None] + p.ddq * w[:, None]
    tau = pc.a * sddot[:, None] + pc.b * w[:, None] + pc.c  # eq. (25)
    tip_idx = np.array([model.index("tip")])
    tip_desired = kinematics.positions(model, p.q, tip_idx)[:, 0]
    nominal = np.clip(t, setup.plan.s0, setup.plan.sf)
    tip_nominal = np.stack([setup.plan.xc(nominal)[0], setup.plan.zc(nominal)[0]], axis=1)
    tau_in = tau.copy()
    tau_in[:, 0] = 0.0  # the passive lower-back joint
    sim = simulate(model, t, tau_in, p.q[0], qd[0])
    tip_sim = kinematics.positions(model, np.nan_to_num(sim.q), tip_idx)[:, 0]
    err = np.hypot(*(tip_sim - tip_desired).T)
    lo_w = -aff.beta / aff.alpha
    lo_w[0] = 0.0
    w_upper = np.full_like(grid, np.inf)
    w_lower = np.maximum(lo_w, 0.0)
    for j, bound in enumerate(bounds):
        P, Q = aff.P[:, j], aff.Q[:, j]
        with np.errstate(divide="ignore", invalid="ignore"):
            ends = np.stack([(bound - Q) / P, (-bound - Q) / P])
        up = np.where(P > 0, ends[0], np.where(P < 0, ends[1], np.inf))
        dn = np.where(P > 0, ends[1], np.where(P < 0, ends[0], -np.inf))
        w_upper = np.minimum(w_upper, aff.alpha * up + aff.beta)
        w_lower = np.maximum(w_lower, aff.alpha * dn + aff.beta)
    return Stage2Result(
        True,
        "feasible",
        interval,
        sdot0,
        duration,
        t,
        s,
        sdot,
        sddot,
        p.q,
        qd,
        qdd,
        tau[:, 0],
        tau[:, 1],
        tau[:, 2],
        tip_desired,
        tip_nominal,
        tip_sim,
        sim.q[:, 0],
        float(np.nanmax(err)) if np.isfinite(err).all() else float("inf"),
        float(np.abs(sim.q[:, 0] - p.q[:, 0]).max()),
        grid,
        w_lower,
        w_upper,
        np.maximum(aff.alpha * w0 + aff.beta, 0.0),
        aff.P[0],
        aff.Q[0],
    )
