"""Eq. (29): the open-loop forward simulation of the reduced model under the planned efforts."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate import odeint, solve_ivp
from scipy.interpolate import CubicSpline

from .. import dynamics
from ..model import ChainModel
from ..stage1 import Motion


@njit(cache=True)
def _flat(
    k: np.ndarray, th4: float, th5: float, d: float, wt: float, w5: float, v: float
) -> tuple[float, ...]:
    """M00, M01, M02, M11, M22 (M12 = 0), B, G at (q, q̇) = (θ4, θ5, d6, θ̇4, θ̇5, ḋ6), the
    model's constants ``k`` (``_OneSample.k``). Compiled (numba): the integrator's hot path."""
    Jt, Jc0, Htc0, qt, qc0, r, gmt, gmc, gnu, p0, p1, a0, a1, a2 = k
    wc = wt + w5
    x, y = th4 + p0, th4 + th5 + p1  # φt, φc
    st, ct, sc, cc = math.sin(x), math.cos(x), math.sin(y), math.cos(y)
    cd, sd = cc * ct + sc * st, sc * ct - cc * st  # cos δ, sin δ
    qc = qc0 + r * d
    Htc = Htc0 + qt * d
    Jc = Jc0 + (2 * qc0 + r * d) * d
    W = Htc * cd
    bc = wt * wt * Htc * sd + 2 * wc * v * qc
    gc = -(gmc + gnu * d) * sc
    return (
        Jt + 2 * W + Jc + a0,
        W + Jc,
        qt * sd,
        Jc + a1,
        r + a2,
        wc * (2 * v * qt * cd - wc * Htc * sd) + bc,
        bc,
        -wt * wt * qt * cd - wc * wc * qc,
        gc - gmt * st,
        gc,
        gnu * cc,
    )


@njit(cache=True)
def _qdd(
    k: np.ndarray,
    th4: float,
    th5: float,
    d6: float,
    wt: float,
    w5: float,
    v: float,
    u0: float,
    u1: float,
    u2: float,
) -> tuple[float, float, float]:
    """Eq. (29): q̈ = M⁻¹(u − B − G) through the adjugate of the symmetric 3 × 3 M."""
    a, b, c, d, f, B0, B1, B2, G0, G1, G2 = _flat(k, th4, th5, d6, wt, w5, v)
    r0, r1, r2 = u0 - B0 - G0, u1 - B1 - G1, u2 - B2 - G2
    A11, A12, A13 = d * f, -b * f, -c * d  # the adjugate with M12 = 0
    A22, A23, A33 = a * f - c * c, b * c, a * d - b * b
    det = a * A11 + b * A12 + c * A13
    return (
        (A11 * r0 + A12 * r1 + A13 * r2) / det,
        (A12 * r0 + A22 * r1 + A23 * r2) / det,
        (A13 * r0 + A23 * r1 + A33 * r2) / det,
    )


@njit(cache=True)
def _rhs(
    x: np.ndarray, t: float, knots: np.ndarray, pieces: np.ndarray, k: np.ndarray
) -> tuple[float, ...]:
    """``simulate_states``' right-hand side (q̇, q̈) (6 numbers) at the state ``x`` (6,) and time
    ``t``: the efforts from their cubic spline (``knots`` (K,), ``pieces`` (K − 1, 3, 4) the
    coefficients per interval and joint, highest power first), q̈ by eq. (29) (``_qdd``).
    Compiled (numba): LSODA calls it directly, ~450 times a run (a tuple: a new array would be
    boxed at each call)."""
    i = min(max(np.searchsorted(knots, t) - 1, 0), knots.size - 2)
    h = t - knots[i]
    c = pieces[i]
    u0 = ((c[0, 0] * h + c[0, 1]) * h + c[0, 2]) * h + c[0, 3]
    u1 = ((c[1, 0] * h + c[1, 1]) * h + c[1, 2]) * h + c[1, 3]
    u2 = ((c[2, 0] * h + c[2, 1]) * h + c[2, 2]) * h + c[2, 3]
    a0, a1, a2 = _qdd(k, x[0], x[1], x[2], x[3], x[4], x[5], u0, u1, u2)
    return x[3], x[4], x[5], a0, a1, a2


@njit(cache=True)
def _rk4(k: np.ndarray, h: np.ndarray, tau: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """``simulate_steps``'s loop: classical RK4 over the steps ``h`` (M,) with the efforts
    ``tau`` (M, 3, 3) at each step's start, middle and end; the states (M + 1, 6)."""
    out = np.empty((h.size + 1, 6))
    out[0] = x0
    q0, q1, q2, v0, v1, v2 = x0[0], x0[1], x0[2], x0[3], x0[4], x0[5]
    for n in range(h.size):
        hk, u = h[n], tau[n]
        g = 0.5 * hk
        a0, a1, a2 = _qdd(k, q0, q1, q2, v0, v1, v2, u[0, 0], u[0, 1], u[0, 2])
        w0, w1, w2 = v0 + g * a0, v1 + g * a1, v2 + g * a2  # k2's velocity
        b0, b1, b2 = _qdd(
            k, q0 + g * v0, q1 + g * v1, q2 + g * v2, w0, w1, w2, u[1, 0], u[1, 1], u[1, 2]
        )
        y0, y1, y2 = v0 + g * b0, v1 + g * b1, v2 + g * b2  # k3's velocity
        c0, c1, c2 = _qdd(
            k, q0 + g * w0, q1 + g * w1, q2 + g * w2, y0, y1, y2, u[1, 0], u[1, 1], u[1, 2]
        )
        z0, z1, z2 = v0 + hk * c0, v1 + hk * c1, v2 + hk * c2  # k4's velocity
        d0, d1, d2 = _qdd(
            k, q0 + hk * y0, q1 + hk * y1, q2 + hk * y2, z0, z1, z2, u[2, 0], u[2, 1], u[2, 2]
        )
        f = hk / 6.0
        q0 += f * (v0 + 2.0 * (w0 + y0) + z0)
        q1 += f * (v1 + 2.0 * (w1 + y1) + z1)
        q2 += f * (v2 + 2.0 * (w2 + y2) + z2)
        v0 += f * (a0 + 2.0 * (b0 + c0) + d0)
        v1 += f * (a1 + 2.0 * (b1 + c1) + d1)
        v2 += f * (a2 + 2.0 * (b2 + c2) + d2)
        out[n + 1, 0], out[n + 1, 1], out[n + 1, 2] = q0, q1, q2
        out[n + 1, 3], out[n + 1, 4], out[n + 1, 5] = v0, v1, v2
    return out


class _OneSample:
    """M, B, G (eqs. 15–18) and q̈ (eq. 29) of the reduced model (A22) at one sample, closed
    form and compiled (``_flat``, ``_qdd``): the integrator's hot path, where numpy's per-call
    overhead on 3 × 3 arrays dominates.

    The model has two directions, the trunk φt = θ4 + φ0t and the crutch φc = θ4 + θ5 + φ0c,
    and d6 lengthens the crutch only: ℓ_jc = L_jc + D_j·d6. With the mass moments
    H_kl = Σ M_j ℓ_jk ℓ_jl, q_k = Σ M_j ℓ_jk D_j, r = Σ M_j D_j², μ_k = Σ M_j ℓ_jk, ν = Σ M_j D_j,
    the direction inertias I_k (eq. 17) and, for δ = φc − φt, n_t·n_c = cos δ, n_t·e_c = sin δ,
    n_c·e_c = 0, the sums of ``dynamics.terms`` (eqs. 15–18) close to

        M = [[H_tt + I_t + 2H_tc cos δ + H_cc + I_c,  H_tc cos δ + H_cc + I_c,  q_t sin δ],
             [·,  H_cc + I_c,  0],  [·,  ·,  r]]  + diag(armature) (N-DR2),
        B = (β_t + β_c,  β_c,  −θ̇4² q_t cos δ − φ̇c² q_c),
        β_t = φ̇c (2ḋ6 q_t cos δ − φ̇c H_tc sin δ),  β_c = θ̇4² H_tc sin δ + 2φ̇c ḋ6 q_c,
        G = g (−μ_t sin φt − μ_c sin φc,  −μ_c sin φc,  ν cos φc),

    with, from ℓ_jc affine in d6, H_tc = H⁰_tc + q_t d6, H_cc = H⁰_cc + (2q⁰_c + r d6) d6,
    q_c = q⁰_c + r d6 and μ_c = μ⁰_c + ν d6 (⁰: at d6 = 0). ``k`` holds the constants
    (J_t = H_tt + I_t and J_c = H_cc + I_c at d6 = 0, H⁰_tc, q_t, q⁰_c, r, gμ_t, gμ⁰_c, gν,
    φ0t, φ0c, the armature). ``tests/engine/test_stage2.py`` checks it against
    ``dynamics.terms``.
    """

    def __init__(self, model: ChainModel) -> None:
        if model.A.tolist() != [[1, 0, 0], [1, 1, 0]] or model.D[:, 0].any():
            raise ValueError("not the reduced stage-2 model (directions trunk, crutch; A22)")
        m, (Lt, Lc), Dc = model.mass, model.L.T, model.D[:, 1]
        It, Ic = dynamics.direction_inertia(model).tolist()
        moments = [float(m @ x) for x in (Lt * Lc, Lt * Dc, Lc * Dc, Dc**2)]
        gravity = [model.gravity * float(m @ x) for x in (Lt, Lc, Dc)]
        arm = [0.0] * 3 if model.armature is None else model.armature.tolist()  # N-DR2
        self.k = np.array(
            [float(m @ Lt**2) + It, float(m @ Lc**2) + Ic, *moments, *gravity]
            + model.phi0.tolist()
            + arm
        )

    def terms(self, q: list[float], qd: list[float]) -> tuple[list, list, list]:
        """M (3 × 3), B, G (3,) as lists at (q, q̇)."""
        m00, m01, m02, m11, m22, B0, B1, B2, G0, G1, G2 = _flat(self.k, *q, *qd)
        M = [[m00, m01, m02], [m01, m11, 0.0], [m02, 0.0, m22]]
        return M, [B0, B1, B2], [G0, G1, G2]

    def accel(self, q: list[float], qd: list[float], u: list[float]) -> list[float]:
        """Eq. (29) (``_qdd``) with q, q̇, u as lists."""
        return list(_qdd(self.k, *q, *qd, *u))


def simulate(
    model: ChainModel,
    t: np.ndarray,
    tau: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    rtol: float = 1e-6,
) -> Motion:
    """Eq. (29): open-loop forward dynamics under τ(t) (K, 3) (cubic interpolation in t):
    ``simulate_states`` and q̈ = M⁻¹(τ − B − G) along them."""
    spline = CubicSpline(t, tau)
    x = simulate_states(model, t, spline, q0, qd0, rtol)
    n = model.ndof
    q, qd = np.nan_to_num(x[:, :n]), np.nan_to_num(x[:, n:])
    return Motion(t, x[:, :n], x[:, n:], dynamics.forward_dynamics(model, q, qd, spline(t)))


def simulate_states(
    model: ChainModel,
    t: np.ndarray,
    spline: CubicSpline,
    q0: np.ndarray,
    qd0: np.ndarray,
    rtol: float = 1e-6,
) -> np.ndarray:
    """Eq. (29)'s states (q, q̇) (K, 6) at the times ``t`` (K,) from (``q0``, ``qd0``) under the
    efforts ``spline`` (τ(t), a ``CubicSpline`` on the knots ``t``).

    LSODA (``odeint``: its stepping and output interpolation are compiled) at rtol 1e-6,
    atol 1e-9: for the defaults ~450 right-hand-side evaluations (``_rhs``, compiled, called by
    LSODA without a Python wrapper), the tip within 2 µm of the converged solution over M4
    5–8.5 kg. scipy's RK45 (``solve_ivp``, stepping in Python) took 5 ms for 5 µm at rtol 1e-5.
    If LSODA fails (a diverging motion), RK45 gives the motion up to where it stops and NaN
    after it."""
    args = (spline.x, np.ascontiguousarray(spline.c.transpose(1, 2, 0)), _OneSample(model).k)
    x0 = np.concatenate([q0, qd0])
    x, info = odeint(_rhs, x0, t, args=args, rtol=rtol, atol=rtol * 1e-3, full_output=True)
    if info["message"] != "Integration successful.":
        sol = solve_ivp(
            lambda tt, xx: _rhs(xx, tt, *args),
            (t[0], t[-1]),
            x0,
            t_eval=t,
            rtol=rtol,
            atol=rtol * 1e-3,
        )
        x = np.full((t.size, x0.size), np.nan)
        x[: sol.y.shape[1]] = sol.y.T
    return x


def simulate_steps(model: ChainModel, T: np.ndarray, tau: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Eq. (29) by classical Runge–Kutta on the nodes ``T`` (M + 1,) with the efforts known
    exactly at every stage time: ``tau`` (M, 3, 3) holds, for step n, τ at T_n, at T_n + h/2 and
    at T_{n+1} approached from inside the step (an input that jumps does so on a node, so every
    step sees a smooth input and keeps its fourth order). Returns the states (M + 1, 6) from
    ``x0`` = (q, q̇) (6,). For a law whose efforts jump (the time-optimal law's s̈, N-J5), where
    an adaptive integrator on an interpolated input restarts at every jump."""
    return _rk4(
        _OneSample(model).k,
        np.diff(T),
        np.ascontiguousarray(tau, dtype=float),
        np.asarray(x0, dtype=float),
    )
