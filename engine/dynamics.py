"""Rigid-body dynamics of a ``ChainModel``: eqs. (15)–(18), batched over samples.

With T = Σ_j ½ M_j v_j·v_j + ½ I_j ω_j² (16)–(17) and V = Σ_j M_j g z_j (18), the Lagrangian
terms of eq. (15) are, for point Jacobians J_j and direction rows A_j (ω_j = A_j q̇):

    M = Σ_j M_j J_jᵀ J_j + I_j A_jᵀ A_j,   B = Σ_j M_j J_jᵀ (J̇_j q̇),   G = Σ_j M_j g ∂z_j/∂q.

(B from eq. (15) equals this form; ``tests/engine/test_dynamics.py`` checks it against finite
differences of T.) Shapes: q, qd, qdd, tau (N, n); M (N, n, n); B, G (N, n).

B, G and the inverse dynamics M q̈ + B + G are generalised forces Σ_j J_jᵀ f_j of the point
forces f_j = M_j (p̈_j − g⃗) (d'Alembert). Since every point acceleration is p̈_j = X·LD_j
(direction terms X, constant lengths LD_j = [L_j | D_j,k], see ``kinematics``), the sums over
the massive points that the generalised force needs collapse onto constant matrices:

    Σ_j M_j p̈_j LD_j = X · Γ,   Γ = Σ_j M_j LD_jᵀ LD_j   (the mass-weighted Gram matrix),
    Σ_j M_j g LD_j = g·μ,        μ = Σ_j M_j LD_j          (the mass-weighted lengths),

so no per-point array is formed (``inverse_dynamics``). Only M needs the Jacobians.
"""

from __future__ import annotations

import numpy as np

from .kinematics import (
    Trig,
    as_samples,
    direction_forces,
    direction_terms,
    direction_trig,
    jacobians,
    lengths,
    positions,
    velocities,
)
from .model import ChainModel, memo


def mass_moments(model: ChainModel) -> tuple[np.ndarray, np.ndarray]:
    """(Γ, μ) of the massive points: Γ = Σ_j M_j LD_jᵀ LD_j (K + k, K + k) and
    μ = Σ_j M_j LD_j (K + k,), with LD_j = [L_j | D_j,k] (``kinematics.lengths``)."""

    def make() -> tuple[np.ndarray, np.ndarray]:
        idx = model.massive
        LD = lengths(model, idx)
        m = model.mass[idx]
        return LD.T @ (m[:, None] * LD), LD.T @ m

    return memo(model, "mass_moments", make)


def direction_inertia(model: ChainModel) -> np.ndarray:
    """Σ of the rotational inertias I_j of the bodies turning with each direction (K,), so that
    Σ_j I_j A_jᵀ A_j = Aᵀ diag(·) A (eq. 17)."""

    def make() -> np.ndarray:
        j = np.flatnonzero(model.inertia > 0)
        return np.bincount(model.body_dir[j], weights=model.inertia[j], minlength=model.A.shape[0])

    return memo(model, "direction_inertia", make)


def _setup(model: ChainModel, q: np.ndarray, trig: Trig | None):
    q = as_samples("q", q, model.ndof)
    return q, direction_trig(model, q) if trig is None else trig


def _dalembert(model: ChainModel, q: np.ndarray, t: Trig, terms, gravity: bool) -> np.ndarray:
    """Σ_j J_jᵀ M_j (p̈_j − g⃗) for point accelerations with direction terms ``terms``."""
    gram, mu = mass_moments(model)
    Fx, Fz = terms[0] @ gram, terms[1] @ gram
    if gravity:
        Fz = Fz + model.gravity * mu
    return direction_forces(model, q, (Fx, Fz), trig=t)


def mass_matrix(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (15)–(17): M(q) (N, n, n), symmetric positive definite."""
    q = as_samples("q", q, model.ndof)
    idx = model.massive
    J = jacobians(model, q, idx) * np.sqrt(model.mass[idx])[:, None, None]  # √M_j J_j
    J = J.reshape(q.shape[0], -1, model.ndof)  # (N, 2P, n)
    return J.transpose(0, 2, 1) @ J + model.rotational_inertia


def bias_forces(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, *, trig: Trig | None = None
) -> np.ndarray:
    """Eq. (15): B(q, q̇) = Σ_j M_j J_jᵀ (J̇_j q̇) (N, n), the Coriolis and centrifugal forces."""
    q, (s, c) = _setup(model, q, trig)
    qd = as_samples("qd", qd, model.ndof)
    terms = direction_terms(model, q, (s, c), "b", qd)
    return _dalembert(model, q, (s, c), terms, gravity=False)


def gravity_forces(model: ChainModel, q: np.ndarray, *, trig: Trig | None = None) -> np.ndarray:
    """Eq. (15), (18): G(q) = ∂V/∂q = Σ_j J_jᵀ (0, M_j g) (N, n)."""
    q, t = _setup(model, q, trig)
    _, mu = mass_moments(model)
    zero = np.zeros((q.shape[0], mu.size))
    return direction_forces(model, q, (zero, zero + model.gravity * mu), trig=t)


def terms(
    model: ChainModel, q: np.ndarray, qd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, B, G) of eq. (15) at (q, q̇)."""
    q, t = _setup(model, q, None)
    return (
        mass_matrix(model, q),
        bias_forces(model, q, qd, trig=t),
        gravity_forces(model, q, trig=t),
    )


def inverse_dynamics(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, *, trig: Trig | None = None
) -> np.ndarray:
    """Eq. (24) solved for the generalised forces: τ = M q̈ + B + G (N, n), as the virtual work
    of the d'Alembert forces plus the rotational inertia Σ_j I_j A_jᵀ A_j q̈ (module docstring).
    ``trig`` as in ``kinematics``."""
    return _inverse_dynamics(model, q, qd, qdd, trig)[0]


def inverse_dynamics_and_momentum(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, *, trig: Trig | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """τ = M q̈ + B + G (N, n) and the rate of linear momentum of the moving masses
    Σ_j M_j p̈_j (N, 2) [N], from one evaluation of the acceleration direction terms X:
    Σ_j M_j p̈_j = X·μ."""
    tau, (ax, az) = _inverse_dynamics(model, q, qd, qdd, trig)
    _, mu = mass_moments(model)
    return tau, np.stack([ax @ mu, az @ mu], axis=1)


def _inverse_dynamics(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, trig: Trig | None
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """``inverse_dynamics``' τ (N, n) and the acceleration direction terms it was formed from."""
    q, (s, c) = _setup(model, q, trig)
    qd = as_samples("qd", qd, model.ndof)
    qdd = as_samples("qdd", qdd, model.ndof)
    ax, az = direction_terms(model, q, (s, c), "a", qd, qdd)
    tau = _dalembert(model, q, (s, c), (ax, az), gravity=True)
    tau += ((qdd @ model.A.T) * direction_inertia(model)) @ model.A  # Σ_j I_j A_jᵀ A_j q̈
    if model.armature is not None:
        tau += qdd * model.armature  # the drives' reflected inertia N²·J_m q̈ (N-DR2)
    return tau, (ax, az)


def forward_dynamics(
    model: ChainModel, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """Eq. (29): q̈ = M⁻¹(τ − B − G) (N, n)."""
    tau = as_samples("tau", tau, model.ndof)
    M, B, G = terms(model, q, qd)
    return np.linalg.solve(M, (tau - B - G)[..., None])[..., 0]


def kinetic_energy(model: ChainModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. (16): T = Σ_j ½ M_j v_j·v_j + ½ I_j ω_j² = ½ q̇ᵀ M q̇ (N,) [J]."""
    qd = as_samples("qd", qd, model.ndof)
    idx = model.massive
    v = velocities(model, q, qd, idx)
    return 0.5 * np.einsum("p,npc,npc->n", model.mass[idx], v, v) + 0.5 * np.einsum(
        "ni,ij,nj->n", qd, model.rotational_inertia, qd
    )


def potential_energy(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (18): V = Σ M_j g z_j (N,) [J], zero at ground level."""
    idx = model.massive
    return model.gravity * positions(model, q, idx)[..., 1] @ model.mass[idx]


def centre_of_mass(
    model: ChainModel, q: np.ndarray, qd: np.ndarray | None = None, *, trig: Trig | None = None
):
    """Moving-mass centre of mass (N, 2) [m] (and its velocity if ``qd`` is given)."""
    q, (s, c) = _setup(model, q, trig)
    _, mu = mass_moments(model)
    total = model.mass[model.massive].sum()
    x, z = direction_terms(model, q, (s, c), "p")
    com = np.stack([x @ mu, z @ mu], axis=1) / total + model.base
    if qd is None:
        return com
    vx, vz = direction_terms(model, q, (s, c), "v", as_samples("qd", qd, model.ndof))
    return com, np.stack([vx @ mu, vz @ mu], axis=1) / total
