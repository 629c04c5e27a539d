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
    u = (ell**2 - l1**2 - l2**2) / (2 * l1 * l2)
    ud = ell * elld / (l1 * l2)
    udd = (elld**2 + ell * elldd) / (l1 * l2)
    th = np.arccos(u)
    s, c = np.sin(th), np.cos(th)
    thd = -ud / s
    thdd = -(udd + c * thd**2) / s
    gam = np.arctan2(l2 * s, l1 + l2 * c)
    g1 = l2 * (l1 * c + l2) / ell**2  # dγ/dθ
    g2 = l1 * l2 * s * (l2**2 - l1**2) / ell**4  # d²γ/dθ²
    phi = beta + gam
    phid = betad + g1 * thd
    phidd = betadd + g1 * thdd + g2 * thd**2
    return (phi, phid, phidd), (th, thd, thdd)
