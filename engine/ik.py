"""Closed-form inverse kinematics with analytic derivatives (chain rule, no finite differences).

Each function maps a task-space trajectory (value, first, second time derivative, each (N, …))
to joint-space trajectories of the same kind. Polar form of a vector p = ℓ·e(β),
e(β) = (sin β, cos β) is the building block: the crutch (ℓ = L5 + d6) and the two-link legs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .errors import ReachabilityError

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _polar_rates(
    p: np.ndarray, pd: np.ndarray, pdd: np.ndarray, ell: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``polar``'s rates ℓ̇, ℓ̈, β̇, β̈ (N,) from p, ṗ, p̈ (N, 2) and ℓ = |p|, per sample in the
    array version's arithmetic (squares as products). Compiled (numba): ~30 array operations."""
    N = p.shape[0]
    elld, elldd, betad, betadd = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    for n in range(N):
        x, z, xd, zd, xdd, zdd, r = (
            p[n, 0],
            p[n, 1],
            pd[n, 0],
            pd[n, 1],
            pdd[n, 0],
            pdd[n, 1],
            ell[n],
        )
        ld = (x * xd + z * zd) / r
        elld[n] = ld
        elldd[n] = (xd * xd + zd * zd + x * xdd + z * zdd) / r - ld * ld / r
        bd = (z * xd - x * zd) / (r * r)
        betad[n] = bd
        betadd[n] = (z * xdd - x * zdd) / (r * r) - 2 * bd * ld / r
    return elld, elldd, betad, betadd


def polar(p: np.ndarray, pd: np.ndarray, pdd: np.ndarray) -> tuple[Triple, Triple]:
    """p (N, 2) = ℓ e(β): returns (ℓ, ℓ̇, ℓ̈) and (β, β̇, β̈) (ℓ and β by numpy's hypot and
    arctan2, the rates by ``_polar_rates``)."""
    x, z = p[:, 0], p[:, 1]
    ell = np.hypot(x, z)
    beta = np.arctan2(x, z)
    elld, elldd, betad, betadd = _polar_rates(
        *(np.ascontiguousarray(a, dtype=float) for a in (p, pd, pdd, ell))
    )
    return (ell, elld, elldd), (beta, betad, betadd)


def two_link(
    p: np.ndarray,
    pd: np.ndarray,
    pdd: np.ndarray,
    l1: float,
    l2: float,
    *,
    t: np.ndarray,
    target: str,
) -> tuple[Triple, Triple]:
    """Two-link chain p = l1·e(φ1) + l2·e(φ2) (ankle → knee → hip) on the knee-forward branch
    θ = φ1 − φ2 ≥ 0 (A10). Returns (φ1, φ̇1, φ̈1) and (θ, θ̇, θ̈).

    Raises ``ReachabilityError`` when |p| leaves the open interval (|l1 − l2|, l1 + l2).
    """
    (ell, elld, elldd), (beta, betad, betadd) = polar(p, pd, pdd)
    reach, inner = l1 + l2, abs(l1 - l2)
    margin = 1e-9 * reach
    over = ell - (reach - margin)
    under = (inner + margin) - ell
    for bad, what in ((over, "too far"), (under, "too close")):
        if np.any(bad > 0):
            k = int(np.argmax(bad))  # the worst sample: its time and its excess
            first = float(t[int(np.argmax(bad > 0))])
            detail = (
                f"{what}: distance {ell[k]:.4f} m, the legs reach "
                f"{inner:.4f}..{reach:.4f} m; out of reach from t = {first:.3f} s"
            )
            hint = (
                "shorten the step (gait.d, gait.L_ao, gait.H_ao) or lengthen the legs "
                "(body.L1, body.L2)"
            )
            raise ReachabilityError(target, float(t[k]), float(bad[k]), detail, hint)
    # Compiled (``_cosine_law``, ``_knee_terms``, ``_shank_terms``); arccos, sin, cos, arctan2
    # and ℓ⁴ (numpy's power) by numpy, the scalars (l1², l2², 2 l1 l2, …) by Python as before.
    u, ud, udd = (np.empty(ell.size) for _ in range(3))
    _cosine_law(ell, elld, elldd, l1**2, l2**2, 2 * l1 * l2, l1 * l2, u, ud, udd)
    th = np.arccos(u)
    s, c = np.sin(th), np.cos(th)
    thd, thdd, y, x, g1, g2 = (np.empty(ell.size) for _ in range(6))
    _knee_terms(ud, udd, s, c, ell, ell**4, l1, l2, l2**2 - l1**2, thd, thdd, y, x, g1, g2)
    gam = np.arctan2(y, x)
    phi, phid, phidd = (np.empty(ell.size) for _ in range(3))
    _shank_terms(beta, betad, betadd, gam, thd, thdd, g1, g2, phi, phid, phidd)
    return (phi, phid, phidd), (th, thd, thdd)


@njit(cache=True, error_model="numpy")
def _cosine_law(
    ell: np.ndarray,
    elld: np.ndarray,
    elldd: np.ndarray,
    l1_sq: float,
    l2_sq: float,
    two_l1l2: float,
    l1l2: float,
    u: np.ndarray,
    ud: np.ndarray,
    udd: np.ndarray,
) -> None:
    """``two_link``'s cos θ = u = (ℓ² − l1² − l2²)/(2 l1 l2) and its rates u̇ = ℓ ℓ̇/(l1 l2),
    ü = (ℓ̇² + ℓ ℓ̈)/(l1 l2) (N,) into ``u``, ``ud``, ``udd``, in the array version's order
    (ℓ² as ℓ·ℓ; the scalar products given). Compiled (numba): one pass instead of eight array
    operations."""
    for n in range(ell.size):
        r = ell[n]
        u[n] = (r * r - l1_sq - l2_sq) / two_l1l2
        ud[n] = r * elld[n] / l1l2
        udd[n] = (elld[n] * elld[n] + r * elldd[n]) / l1l2


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _knee_terms(
    ud: np.ndarray,
    udd: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    ell: np.ndarray,
    ell4: np.ndarray,
    l1: float,
    l2: float,
    diff_sq: float,
    thd: np.ndarray,
    thdd: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    g1: np.ndarray,
    g2: np.ndarray,
) -> None:
    """``two_link``'s θ̇ = −u̇/sin θ, θ̈ = −(ü + cos θ θ̇²)/sin θ, arctan2's arguments of γ
    (l2 sin θ, l1 + l2 cos θ) and γ's derivatives dγ/dθ = l2 (l1 cos θ + l2)/ℓ², d²γ/dθ² =
    l1 l2 sin θ (l2² − l1²)/ℓ⁴ (``diff_sq`` = l2² − l1², ``ell4`` = ℓ⁴ by numpy), each (N,), in
    the array version's order (squares as products). Compiled (numba): one pass instead of
    ~14 array operations."""
    l1l2 = l1 * l2
    for n in range(ud.size):
        sn, cn, r = s[n], c[n], ell[n]
        w = -ud[n] / sn
        thd[n] = w
        thdd[n] = -(udd[n] + cn * (w * w)) / sn
        y[n], x[n] = l2 * sn, l1 + l2 * cn
        g1[n] = l2 * (l1 * cn + l2) / (r * r)
        g2[n] = l1l2 * sn * diff_sq / ell4[n]


@njit(cache=True)
def _shank_terms(
    beta: np.ndarray,
    betad: np.ndarray,
    betadd: np.ndarray,
    gam: np.ndarray,
    thd: np.ndarray,
    thdd: np.ndarray,
    g1: np.ndarray,
    g2: np.ndarray,
    phi: np.ndarray,
    phid: np.ndarray,
    phidd: np.ndarray,
) -> None:
    """``two_link``'s φ1 = β + γ, φ̇1 = β̇ + γ′ θ̇, φ̈1 = β̈ + γ′ θ̈ + γ″ θ̇² (N,), in the array
    version's order (θ̇² as θ̇·θ̇). Compiled (numba): one pass instead of six array operations."""
    for n in range(beta.size):
        w = thd[n]
        phi[n] = beta[n] + gam[n]
        phid[n] = betad[n] + g1[n] * w
        phidd[n] = betadd[n] + g1[n] * thdd[n] + g2[n] * (w * w)
