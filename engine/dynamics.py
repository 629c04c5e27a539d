"""Rigid-body dynamics of a ``ChainModel``: eqs. (15)–(18), batched over samples.

With T = Σ_j ½ M_j v_j·v_j + ½ I_j ω_j² (16)–(17) and V = Σ_j M_j g z_j (18), the Lagrangian
terms of eq. (15) are, for point Jacobians J_j and direction rows A_j (ω_j = A_j q̇):

    M = Σ_j M_j J_jᵀ J_j + I_j A_jᵀ A_j,   B = Σ_j M_j J_jᵀ (J̇_j q̇),   G = Σ_j M_j g ∂z_j/∂q.

(B from eq. (15) equals this form; ``tests/engine/test_dynamics.py`` checks it against finite
differences of T.) Shapes: q, qd, qdd, tau (N, n); M (N, n, n); B, G (N, n).
"""

from __future__ import annotations

import numpy as np

from .kinematics import as_samples, bias_accelerations, jacobians, positions, velocities
from .model import ChainModel


def mass_matrix(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (15)–(17): M(q) (N, n, n), symmetric positive definite."""
    idx = model.massive
    J = jacobians(model, q, idx)
    return np.einsum("p,npci,npcj->nij", model.mass[idx], J, J) + model.rotational_inertia


def bias_forces(model: ChainModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. (15): B(q, q̇) (N, n), the Coriolis and centrifugal forces."""
    idx = model.massive
    J = jacobians(model, q, idx)
    return np.einsum("p,npci,npc->ni", model.mass[idx], J, bias_accelerations(model, q, qd, idx))


def gravity_forces(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (15), (18): G(q) = ∂V/∂q (N, n)."""
    idx = model.massive
    J = jacobians(model, q, idx)
    return model.gravity * np.einsum("p,npi->ni", model.mass[idx], J[:, :, 1, :])


def terms(model: ChainModel, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, B, G) from one Jacobian evaluation."""
    q = as_samples("q", q, model.ndof)
    idx = model.massive
    m = model.mass[idx]
    J = jacobians(model, q, idx)
    M = np.einsum("p,npci,npcj->nij", m, J, J) + model.rotational_inertia
    B = np.einsum("p,npci,npc->ni", m, J, bias_accelerations(model, q, qd, idx))
    G = model.gravity * np.einsum("p,npi->ni", m, J[:, :, 1, :])
    return M, B, G


def inverse_dynamics(model: ChainModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Eq. (24) solved for the generalised forces: τ = M q̈ + B + G (N, n)."""
    qdd = as_samples("qdd", qdd, model.ndof)
    M, B, G = terms(model, q, qd)
    return np.einsum("nij,nj->ni", M, qdd) + B + G


def forward_dynamics(model: ChainModel, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Eq. (29): q̈ = M⁻¹(τ − B − G) (N, n)."""
    tau = as_samples("tau", tau, model.ndof)
    M, B, G = terms(model, q, qd)
    return np.linalg.solve(M, (tau - B - G)[..., None])[..., 0]


def kinetic_energy(model: ChainModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. (16): T = ½ q̇ᵀ M q̇ (N,) [J]."""
    qd = as_samples("qd", qd, model.ndof)
    return 0.5 * np.einsum("ni,nij,nj->n", qd, mass_matrix(model, q), qd)


def potential_energy(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (18): V = Σ M_j g z_j (N,) [J], zero at ground level."""
    idx = model.massive
    return model.gravity * positions(model, q, idx)[..., 1] @ model.mass[idx]


def centre_of_mass(model: ChainModel, q: np.ndarray, qd: np.ndarray | None = None):
    """Moving-mass centre of mass (N, 2) [m] (and its velocity if ``qd`` is given)."""
    idx = model.massive
    m = model.mass[idx]
    c = np.einsum("p,npc->nc", m, positions(model, q, idx)) / m.sum()
    if qd is None:
        return c
    return c, np.einsum("p,npc->nc", m, velocities(model, q, qd, idx)) / m.sum()
