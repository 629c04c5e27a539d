"""Forward kinematics of a ``ChainModel``: positions, Jacobians and the J̇q̇ term, batched.

Shapes: q, qd (N, n); positions (N, P, 2); Jacobians (N, P, 2, n); bias accelerations (N, P, 2)
with columns (x, z). ``points`` selects rows by index (default: all points).
"""

from __future__ import annotations

import numpy as np

from .model import ChainModel


def as_samples(name: str, x: np.ndarray, n: int) -> np.ndarray:
    """``x`` as a float array (N, n); one sample (n,) becomes (1, n). Raises naming ``name``."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}) or ({n},), got {np.shape(x)}")
    return a


def _terms(model: ChainModel, q: np.ndarray, points: np.ndarray | None):
    idx = slice(None) if points is None else points
    L, D = model.L[idx], model.D[idx]
    phi = q @ model.A.T + model.phi0  # (N, K)
    e = np.stack([np.sin(phi), np.cos(phi)], axis=-1)  # e(φ), (N, K, 2)
    nv = np.stack([np.cos(phi), -np.sin(phi)], axis=-1)  # de/dφ
    if model.prismatic >= 0:
        ell = L[None] + D[None] * q[:, model.prismatic, None, None]  # (N, P, K)
    else:
        ell = np.broadcast_to(L[None], (q.shape[0],) + L.shape)
    return L, D, e, nv, ell


def positions(model: ChainModel, q: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
    """p(q) = p_base + Σ_k ℓ_k e(φ_k) for the selected points, (N, P, 2)."""
    q = as_samples("q", q, model.ndof)
    _, _, e, _, ell = _terms(model, q, points)
    return model.base + np.einsum("npk,nkc->npc", ell, e)


def jacobians(model: ChainModel, q: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
    """∂p/∂q = Σ_k (D_k e_k δ_{i,d6} + ℓ_k n_k A_ki), (N, P, 2, n). Eq. (14)'s W is the tip row."""
    q = as_samples("q", q, model.ndof)
    _, D, e, nv, ell = _terms(model, q, points)
    J = np.einsum("npk,nkc,ki->npci", ell, nv, model.A)
    if model.prismatic >= 0:
        J[..., model.prismatic] += np.einsum("pk,nkc->npc", D, e)
    return J


def bias_accelerations(model: ChainModel, q: np.ndarray, qd: np.ndarray,
                       points: np.ndarray | None = None) -> np.ndarray:
    """J̇q̇ = Σ_k (2 ℓ̇_k φ̇_k n_k − ℓ_k φ̇_k² e_k): the point acceleration when q̈ = 0, (N, P, 2)."""
    q = as_samples("q", q, model.ndof)
    qd = as_samples("qd", qd, model.ndof)
    _, D, e, nv, ell = _terms(model, q, points)
    phid = qd @ model.A.T  # (N, K)
    out = -np.einsum("npk,nk,nkc->npc", ell, phid**2, e)
    if model.prismatic >= 0:
        elld = D[None] * qd[:, model.prismatic, None, None]
        out += 2 * np.einsum("npk,nk,nkc->npc", elld, phid, nv)
    return out


def velocities(model: ChainModel, q: np.ndarray, qd: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
    """ṗ = J q̇, (N, P, 2)."""
    qd = as_samples("qd", qd, model.ndof)
    return np.einsum("npci,ni->npc", jacobians(model, q, points), qd)


def accelerations(model: ChainModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  points: np.ndarray | None = None) -> np.ndarray:
    """p̈ = J q̈ + J̇ q̇, (N, P, 2)."""
    qdd = as_samples("qdd", qdd, model.ndof)
    return (np.einsum("npci,ni->npc", jacobians(model, q, points), qdd)
            + bias_accelerations(model, q, qd, points))


def link_angles(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Absolute direction angles φ_k = A q + φ0 [rad], (N, K)."""
    return as_samples("q", q, model.ndof) @ model.A.T + model.phi0
