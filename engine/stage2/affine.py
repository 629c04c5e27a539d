"""Eq. (27) integrated: with w = ṡ², dw/ds = −2(B·w + C)/A is linear, so w(s) = α(s)·w0 + β(s)
(``affine_solution``), or the one solution through a saddle of A(s) = 0 (``saddle_solution``);
the time law t(s) = ∫ ds/√w of a chosen w0 (``time_law``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import cumulative_simpson

from .. import explain
from ..params import Sampling
from ..reasons import Reason, reason
from .path import Coefficients, search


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


def _singular_reason(co: Coefficients, sing: float) -> Reason:
    frac = (sing - co.s[0]) / (co.s[-1] - co.s[0])
    why = (
        "q′(s0) = 0 at the start, as with clamped splines (A4)"
        if frac == 0.0
        else "the passive joint's inertial coupling to the path, A = bᵀM(q)q′, changes sign"
    )
    return reason(
        "singular_time_scaling",
        f"time scaling is singular at s = {sing:.4f} s ({100 * frac:.0f} % of the path): "
        f"A(s) = 0 and eq. (28) cannot be solved for the path acceleration; {why}",
        explain.singular(frac),
    )


@dataclass(frozen=True)
class Affine:
    """w(s) = α(s)·w0 + β(s) and the torques τ5, f6 = P·w0 + Q on the grid (exact method);
    through a saddle of eq. (27) (``saddle_solution``) ``saddle`` = (s*, w0 of the one solution)
    and ``singular`` = (i, i + 1), the grid points around s*, where s̈ = −(Bw + C)/A is 0/0 and
    the constraints are not evaluated."""

    alpha: np.ndarray
    beta: np.ndarray
    P: np.ndarray  # (K, 2) for τ5, f6
    Q: np.ndarray
    singular: tuple[int, int] | None = None
    saddle: tuple[float, float] | None = None
    co: Coefficients | None = None

    def affine(
        self, co: Coefficients, x_u: np.ndarray, x_v: np.ndarray, x_0: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """A path quantity x = x_u·s̈ + x_v·w + x_0 (K, ...) as P·w0 + Q: with
        s̈ = −(Bw + C)/A (eq. 27), x = (x_v − x_u B/A)·w + x_0 − x_u C/A and w = αw0 + β."""
        shape = (-1,) + (1,) * (x_u.ndim - 1)
        k = x_v - x_u * (co.B / co.A).reshape(shape)
        m = x_0 - x_u * (co.C / co.A).reshape(shape)
        return k * self.alpha.reshape(shape), k * self.beta.reshape(shape) + m


def _integrate(co: Coefficients, sl: slice, w_start: float | None = None):
    """α, β on the grid slice ``sl`` from its first point (α = 1, β = 0), or w itself from
    ``w_start`` there (returned as α = 0, β = w)."""
    A, B, C, s = co.A[sl], co.B[sl], co.C[sl], co.s[sl]
    alpha = np.exp(cumulative_simpson(-2 * B / A, x=s, initial=0.0))
    beta = alpha * cumulative_simpson(-2 * C / (A * alpha), x=s, initial=0.0)
    if w_start is None:
        return alpha, beta
    return np.zeros_like(alpha), alpha * w_start + beta


def _torques(
    co: Coefficients,
    alpha: np.ndarray,
    beta: np.ndarray,
    singular: tuple[int, int] | None = None,
    saddle: tuple[float, float] | None = None,
) -> Affine:
    A, B, C = co.A, co.B, co.C
    k = co.b[:, 1:] - co.a[:, 1:] * (B / A)[:, None]  # τ_j = k_j·w + m_j, from s̈ = −(Bw + C)/A
    m = co.c[:, 1:] - co.a[:, 1:] * (C / A)[:, None]
    return Affine(alpha, beta, k * alpha[:, None], k * beta[:, None] + m, singular, saddle, co)


def affine_solution(co: Coefficients) -> Affine:
    """Integrate dα/ds = −2Bα/A, dβ/ds = −2(Bβ + C)/A exactly (quadrature on the grid)."""
    return _torques(co, *_integrate(co, slice(None)))


def saddle_solution(co: Coefficients, sing: float) -> Affine | None:
    """The one solution of eq. (27) through an inner singular point s* (A(s*) = 0), if s* is a
    saddle: near s*, A ≈ A′σ and w = w* + δ with w* = −C/B gives δ′ = −(2B/A′)δ/σ, so every
    solution but one leaves w* like |σ|^(−2B/A′) when 2B/A′ > 0 (e.g. B = dA/ds). The one that
    passes has w(s*) = w* > 0 and slope w′ = −(B′w* + C′)/(A′/2 + B) (differentiating eq. 27).
    Returns its Affine (α = 0 after s*: w there is fixed; ``saddle`` = (s*, w0)), or None for
    any other case."""
    s, A, B, C = co.s, co.A, co.B, co.C
    i = int(np.searchsorted(s, sing)) - 1  # s[i] < s* <= s[i + 1]
    if not 0 < i < len(s) - 2:
        return None
    flips = np.flatnonzero(np.sign(A[1:]) != np.sign(A[:-1]))
    if flips.size != 1 or np.any(A == 0):
        return None
    h = s[i + 1] - s[i]
    f = (sing - s[i]) / h
    dA = (A[i + 1] - A[i]) / h
    Bs, Cs = B[i] + f * (B[i + 1] - B[i]), C[i] + f * (C[i + 1] - C[i])
    dB, dC = (B[i + 1] - B[i]) / h, (C[i + 1] - C[i]) / h
    if Bs == 0 or 2 * Bs / dA <= 0:
        return None
    w_star = -Cs / Bs
    if w_star <= 0:
        return None
    slope = -(dB * w_star + dC) / (0.5 * dA + Bs)
    alpha_l, beta_l = _integrate(co, slice(0, i + 1))
    w0 = (w_star + slope * (s[i] - sing) - beta_l[-1]) / alpha_l[-1]
    alpha_r, beta_r = _integrate(co, slice(i + 1, None), w_star + slope * (s[i + 1] - sing))
    return _torques(
        co,
        np.concatenate([alpha_l, alpha_r]),
        np.concatenate([beta_l, beta_r]),
        (i, i + 1),
        (float(sing), float(w0)),
    )


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _hermite(
    x: np.ndarray,
    y: np.ndarray,
    dy: np.ndarray,
    at: np.ndarray,
    k: np.ndarray,
    post: int = 0,
    lo: float = 0.0,
    hi: float = 0.0,
) -> np.ndarray:
    """``hermite``'s arithmetic at each of ``at`` on the interval after x[k] (k clipped to
    0 … K − 2 here), then with ``post`` 1 clipped to [lo, hi] (``np.clip``'s: a NaN kept, a tie
    the value's) or 2 √max(·, 0) (``np.maximum``'s: a NaN kept, 0 on a tie). Compiled (numba):
    one pass instead of ~20 array operations, in their arithmetic."""
    out = np.empty(at.size)
    last = x.size - 2
    for i in range(at.size):
        j = min(max(k[i], 0), last)
        x0, y0, d0, x1, y1, d1 = x[j], y[j], dy[j], x[j + 1], y[j + 1], dy[j + 1]
        h = x1 - x0
        u = (at[i] - x0) / h
        v = 1.0 - u
        val = v * v * ((1.0 + 2.0 * u) * y0 + u * h * d0) + u * u * (
            (3.0 - 2.0 * u) * y1 - v * h * d1
        )
        if post == 1:
            val = lo if val < lo else (hi if val > hi else val)
        elif post == 2:
            val = np.sqrt(val if val > 0.0 or np.isnan(val) else 0.0)
        out[i] = val
    return out


def hermite(x: np.ndarray, y: np.ndarray, dy: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The cubic Hermite interpolant of y (K,) with slopes dy (K,) on the increasing x (K,) at
    ``at`` (N,) inside [x0, x_K] (``scipy.interpolate.CubicHermiteSpline``'s values to
    rounding), formed on the intervals that hold ``at`` only (``_hermite``)."""
    k = np.searchsorted(x, at, side="right") - 1
    return _hermite(*(np.ascontiguousarray(a, dtype=float) for a in (x, y, dy, at)), k)


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _grid_law(
    s: np.ndarray,
    alpha: np.ndarray,
    beta: np.ndarray,
    w0: float,
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``time_law``'s arithmetic on the grid s (K,): w = max(α w0 + β, 0) (``np.maximum``'s:
    a NaN kept, the later value on a tie), √w, t(s) from 0 (``np.cumsum``'s running sum) and
    dw/ds = −2(B·w + C)/A of eq. (27). Compiled (numba): one pass instead of ~12 array
    operations, in their arithmetic."""
    K = s.size
    w, r, t, wp = np.empty(K), np.empty(K), np.empty(K), np.empty(K)
    for k in range(K):
        x = alpha[k] * w0 + beta[k]
        w[k] = x if x > 0.0 or np.isnan(x) else 0.0
        r[k] = np.sqrt(w[k])
        wp[k] = -2 * (B[k] * w[k] + C[k]) / A[k]
    t[0] = 0.0
    for k in range(K - 1):
        dt = 2 * (s[k + 1] - s[k]) / (r[k + 1] + r[k])
        t[k + 1] = dt if k == 0 else t[k] + dt
    return w, r, t, wp


@njit(cache=True)
def _linspace(stop: float, n: int) -> np.ndarray:
    """``np.linspace(0.0, stop, n)`` (n ≥ 2) in its arithmetic: i·step + 0.0 with step =
    stop/(n − 1) (i/(n − 1)·stop where the step is 0), the last sample ``stop``."""
    out, div = np.empty(n), n - 1
    step = stop / div
    for i in range(n):
        out[i] = (i * step if step != 0 else (i / div) * stop) + 0.0
    out[n - 1] = stop
    return out


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _resample(
    t_grid: np.ndarray, s: np.ndarray, r: np.ndarray, w: np.ndarray, wp: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``time_law``'s samples from its grid law (``_grid_law``: √w ``r``, t(s) ``t_grid``, w and
    dw/ds ``wp`` on the grid s): n times from 0 to t(s_f) (``_linspace``), s(t) by the Hermite
    interpolant of t ↦ s with slopes √w clipped to the path, ṡ = √max(w, 0) by that of w with
    slopes dw/ds (``_hermite``, on the intervals ``search`` finds). Compiled (numba): one call
    instead of a linspace, two searches and two interpolations."""
    t = _linspace(t_grid[-1], n)
    at = _hermite(t_grid, s, r, t, search(t_grid, t, True) - 1, 1, s[0], s[-1])
    return t, at, _hermite(s, w, wp, at, search(s, at, True) - 1, 2)


def time_law(co: Coefficients, aff: Affine, w0: float, rate_hz: float) -> tuple[np.ndarray, ...]:
    """s(t), ṡ(t) from the exact w(s): t(s) = ∫ ds/√w (exact for w linear between grid points),
    resampled at ``rate_hz`` with a cubic Hermite interpolant (ds/dt = √w; ``_resample``). The
    duration is an outcome, not an input, so the sample count is clipped to the allowed range,
    never refused."""
    w, r, t_grid, wp = _grid_law(co.s, aff.alpha, aff.beta, float(w0), co.A, co.B, co.C)
    n = int(round(float(t_grid[-1]) * rate_hz)) + 1
    n = min(max(n, Sampling.MIN_SAMPLES), Sampling.MAX_SAMPLES)
    if co.damping is not None:  # a damped spring's D·ṡ (N-J8)
        with np.errstate(divide="ignore", invalid="ignore"):
            wp = wp - 2 * co.damping * r / co.A
    if aff.singular is not None:  # 0/0 beside a saddle: the chord's slope
        i, j = aff.singular
        wp[[i, j]] = (w[j] - w[i]) / (co.s[j] - co.s[i])
    t, s, sdot = _resample(t_grid, *(np.ascontiguousarray(x) for x in (co.s, r, w, wp)), n)
    return t, s, sdot, float(t_grid[-1])
