"""Rigid-body dynamics, eqs. (15)–(18): identities and round trips of M, B, G; eq. (15) against
finite differences of the energies written out from eqs. (16)–(18); the energy balance along a
forward-dynamics trajectory; closed-form pendulum, double pendulum and slider models."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp

from engine import dynamics as dyn
from engine import kinematics as kin
from engine.model import ChainModel, full_model, reduced_model
from engine.params import Scenario, scenario_from_dict

EPS = np.finfo(float).eps
SC = Scenario()
FULL = full_model(SC)
REDUCED = reduced_model(SC, np.array([0.05, 0.9]), 0.1)
MODELS = {
    "full": FULL,
    "reduced": REDUCED,
    "midway": full_model(scenario_from_dict({"crutch": {"rod_com": "midway"}})),
}


def random_state(model: ChainModel, rng: np.random.Generator, n: int = 6):
    q = rng.uniform(-1.2, 1.2, (n, model.ndof))
    if model.prismatic >= 0:
        q[:, model.prismatic] = rng.uniform(0.1, 0.9, n)
    return q, rng.uniform(-2, 2, q.shape), rng.uniform(-5, 5, q.shape)


def force_scale(model: ChainModel, q, qd, qdd) -> float:
    """A magnitude for generalised forces: Σm·(g + |q̇|² + |q̈|)·(reach)² plus inertia terms."""
    reach = float(np.abs(model.L).sum(axis=1).max() + 1.0)
    rates = 1.0 + np.abs(qd).max() ** 2 + np.abs(qdd).max()
    return float(model.mass.sum() * reach * (model.gravity + rates * reach) + 1.0)


# ---------------------------------------------------------------------------------------------
# Eqs. (16)–(18) written out: energies from the points, independent of M, B, G


def kinetic_literal(model: ChainModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. (16): T = Σ ½ M_j v_j·v_j + ½ I_j ω_j², v_j = J_j q̇, ω_j = A_{body(j)} q̇."""
    v = kin.velocities(model, q, qd)
    T = 0.5 * np.einsum("p,npc,npc->n", model.mass, v, v)
    for j in np.flatnonzero(model.inertia > 0):
        w = np.atleast_2d(qd) @ model.A[model.body_dir[j]]
        T = T + 0.5 * model.inertia[j] * w**2
    return T


def momentum_literal(model: ChainModel, q: np.ndarray, qd: np.ndarray, i: int) -> float:
    """∂T/∂q̇_i by polarisation, exact because T is a quadratic form in q̇:
    T(q̇ + e_i) − T(q̇) − T(e_i) = e_iᵀ M q̇."""
    e_i = np.eye(model.ndof)[i]
    return float(
        kinetic_literal(model, q, qd + e_i)[0]
        - kinetic_literal(model, q, qd)[0]
        - kinetic_literal(model, q, e_i)[0]
    )


def potential_literal(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Eq. (18): V = Σ −M_j r_j·g with g = (0, −g)."""
    return model.gravity * kin.positions(model, q)[..., 1] @ model.mass


# ---------------------------------------------------------------------------------------------
# Identities


@pytest.mark.parametrize("name", sorted(MODELS))
def test_mass_matrix_symmetric_positive_definite(name: str) -> None:
    model = MODELS[name]
    q, _, _ = random_state(model, np.random.default_rng(1), 20)
    M = dyn.mass_matrix(model, q)
    np.testing.assert_allclose(M, M.transpose(0, 2, 1), rtol=0, atol=1e-14 * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M)[:, 0] > 0)
    np.linalg.cholesky(M)  # raises if not positive definite


@pytest.mark.parametrize("name", sorted(MODELS))
def test_inverse_dynamics_identities(name: str) -> None:
    """ID(q, q̇, 0) = B + G; ID(q, 0, 0) = G; ID is affine in q̈ with slope M; B(q, 0) = 0."""
    model = MODELS[name]
    q, qd, qdd = random_state(model, np.random.default_rng(2))
    M, B, G = dyn.terms(model, q, qd)
    zero = np.zeros_like(q)
    s = force_scale(model, q, qd, qdd)
    tol = dict(rtol=0, atol=1e-13 * s)
    np.testing.assert_allclose(dyn.inverse_dynamics(model, q, qd, zero), B + G, **tol)
    np.testing.assert_allclose(dyn.inverse_dynamics(model, q, zero, zero), G, **tol)
    np.testing.assert_allclose(dyn.gravity_forces(model, q), G, **tol)
    np.testing.assert_allclose(dyn.bias_forces(model, q, qd), B, **tol)
    np.testing.assert_allclose(dyn.bias_forces(model, q, zero), 0.0, **tol)
    np.testing.assert_allclose(dyn.mass_matrix(model, q), M, **tol)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(model, q, qd, qdd), np.einsum("nij,nj->ni", M, qdd) + B + G, **tol
    )
    # B is quadratic in q̇: B(q, 2q̇) = 4 B(q, q̇).
    np.testing.assert_allclose(dyn.bias_forces(model, q, 2 * qd), 4 * B, **tol)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_forward_of_inverse_dynamics_is_identity(name: str) -> None:
    model = MODELS[name]
    q, qd, qdd = random_state(model, np.random.default_rng(3))
    tau = dyn.inverse_dynamics(model, q, qd, qdd)
    M = dyn.mass_matrix(model, q)
    tol = 1e-12 * np.linalg.cond(M).max() * np.abs(qdd).max()
    np.testing.assert_allclose(dyn.forward_dynamics(model, q, qd, tau), qdd, rtol=0, atol=tol)


def test_kinetic_energy_and_momentum_helpers() -> None:
    q, qd, _ = random_state(FULL, np.random.default_rng(4))
    np.testing.assert_allclose(
        dyn.kinetic_energy(FULL, q, qd), kinetic_literal(FULL, q, qd), rtol=1e-13
    )
    np.testing.assert_allclose(
        dyn.potential_energy(FULL, q), potential_literal(FULL, q), rtol=1e-13
    )
    c, cd = dyn.centre_of_mass(FULL, q, qd)
    m = FULL.mass
    np.testing.assert_allclose(
        c, np.einsum("p,npc->nc", m, kin.positions(FULL, q)) / m.sum(), rtol=1e-13
    )
    np.testing.assert_allclose(
        cd, np.einsum("p,npc->nc", m, kin.velocities(FULL, q, qd)) / m.sum(), rtol=1e-12, atol=1e-14
    )
    np.testing.assert_allclose(dyn.centre_of_mass(FULL, q), c, rtol=0, atol=0)


# ---------------------------------------------------------------------------------------------
# Eq. (15) against finite differences of T and V


@pytest.mark.parametrize("name", sorted(MODELS))
def test_eq15_against_derivatives_of_the_energies(name: str) -> None:
    """M_ij = ∂²T/∂q̇_i∂q̇_j (T is a quadratic form in q̇: polarisation is exact),
    B_i = (∂²T/∂q̇_i∂q_j) q̇_j − ∂T/∂q_i, G_i = ∂V/∂q_i, by central differences in q with
    step h (error h²/6 of the third derivative, bounded by force_scale, plus rounding)."""
    model = MODELS[name]
    rng = np.random.default_rng(5)
    n = model.ndof
    h = 1e-5
    for _ in range(3):
        q = random_state(model, rng, 1)[0][0]
        qd = rng.uniform(-2, 2, n)
        M, B, G = (x[0] for x in dyn.terms(model, q, qd))
        unit = np.eye(n)
        # M by polarisation of T(q, ·).
        T = [kinetic_literal(model, q, u)[0] for u in unit]
        Mfd = np.array(
            [
                [kinetic_literal(model, q, unit[i] + unit[j])[0] - T[i] - T[j] for j in range(n)]
                for i in range(n)
            ]
        )
        np.testing.assert_allclose(M, Mfd, rtol=0, atol=1e-12 * np.abs(M).max())
        # (∂²T/∂q̇_i∂q_j) q̇_j is the derivative of ∂T/∂q̇_i along q̇ (a directional derivative).
        dpdq_qd = np.array(
            [
                (
                    momentum_literal(model, q + h * qd, qd, i)
                    - momentum_literal(model, q - h * qd, qd, i)
                )
                / (2 * h)
                for i in range(n)
            ]
        )
        dTdq = np.array(
            [
                (
                    kinetic_literal(model, q + h * unit[i], qd)[0]
                    - kinetic_literal(model, q - h * unit[i], qd)[0]
                )
                / (2 * h)
                for i in range(n)
            ]
        )
        dVdq = np.array(
            [
                (
                    potential_literal(model, q + h * unit[i])[0]
                    - potential_literal(model, q - h * unit[i])[0]
                )
                / (2 * h)
                for i in range(n)
            ]
        )
        s = force_scale(model, q, qd, 0 * qd) * (1 + np.abs(qd).max()) ** 3
        tol = 10 * s * (h**2 / 6 + 4 * EPS / h)
        np.testing.assert_allclose(B, dpdq_qd - dTdq, rtol=0, atol=tol)
        np.testing.assert_allclose(G, dVdq, rtol=0, atol=tol)


# ---------------------------------------------------------------------------------------------
# Energy balance dE/dt = q̇ᵀτ along a forward-dynamics trajectory


@pytest.mark.parametrize("name", ["full", "reduced"])
def test_energy_balance_along_forward_dynamics(name: str) -> None:
    """Integrate q̈ = FD(q, q̇, τ(t, q̇)) with solve_ivp and the work W = ∫ q̇ᵀτ dt alongside:
    E(t) − E(0) = W(t) to within a multiple of the requested tolerance."""
    model = MODELS[name]
    n = model.ndof
    rng = np.random.default_rng(6)
    q0 = random_state(model, rng, 1)[0][0]
    qd0 = rng.uniform(-1, 1, n)
    amp, freq = rng.uniform(-20, 20, n), rng.uniform(1, 5, n)

    def torque(t: float, qd: np.ndarray) -> np.ndarray:
        return amp * np.sin(freq * t) - 2.0 * qd  # a drive and a damper

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, qd = x[:n], x[n : 2 * n]
        tau = torque(t, qd)
        qdd = dyn.forward_dynamics(model, q, qd, tau)[0]
        return np.concatenate([qd, qdd, [qd @ tau]])

    rtol, atol = 1e-10, 1e-12
    t_end = 0.4
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        np.concatenate([q0, qd0, [0.0]]),
        method="DOP853",
        rtol=rtol,
        atol=atol,
        dense_output=False,
        t_eval=np.linspace(0, t_end, 9),
    )
    assert sol.success, sol.message
    q, qd, work = sol.y[:n].T, sol.y[n : 2 * n].T, sol.y[2 * n]
    energy = dyn.kinetic_energy(model, q, qd) + dyn.potential_energy(model, q)
    change = energy - energy[0]
    scale = np.abs(energy).max() + np.abs(work).max() + 1.0
    np.testing.assert_allclose(change, work, rtol=0, atol=1e3 * rtol * scale)
    assert np.abs(work).max() > 1e4 * rtol * scale  # the test is not vacuous: work was done


def test_energy_is_conserved_without_torque() -> None:
    model = REDUCED
    q0 = np.array([0.3, -0.5, 0.4])

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[3:], dyn.forward_dynamics(model, x[:3], x[3:], np.zeros(3))[0]])

    sol = solve_ivp(
        rhs,
        (0.0, 0.6),
        np.concatenate([q0, [0.5, 1.0, -0.2]]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
    )
    q, qd = sol.y[:3].T, sol.y[3:].T
    energy = dyn.kinetic_energy(model, q, qd) + dyn.potential_energy(model, q)
    assert np.ptp(energy) <= 1e-8 * np.abs(energy).max()
    assert np.ptp(q[:, 0]) > 0.05  # it did move


# ---------------------------------------------------------------------------------------------
# Closed-form cases built as ChainModel instances directly


def chain(
    A, L, D, mass, inertia=None, body_dir=None, prismatic=-1, g=9.81, phi0=None
) -> ChainModel:
    A = np.atleast_2d(np.array(A, dtype=float))
    L = np.atleast_2d(np.array(L, dtype=float))
    P = L.shape[0]
    return ChainModel(
        joint_names=tuple(f"q{i}" for i in range(A.shape[1])),
        point_names=tuple(f"p{i}" for i in range(P)),
        base=np.zeros(2),
        A=A,
        phi0=np.zeros(A.shape[0]) if phi0 is None else np.asarray(phi0, dtype=float),
        L=L,
        D=np.atleast_2d(np.array(D, dtype=float)),
        mass=np.asarray(mass, dtype=float),
        inertia=np.zeros(P) if inertia is None else np.asarray(inertia, dtype=float),
        body_dir=-np.ones(P, dtype=int) if body_dir is None else np.asarray(body_dir),
        prismatic=prismatic,
        gravity=g,
    )


angles = arrays(float, 2, elements=st.floats(-3.1, 3.1))
rates = arrays(float, 2, elements=st.floats(-4, 4))


@settings(max_examples=50, deadline=None)
@given(
    th=st.floats(-3.1, 3.1),
    thd=st.floats(-4, 4),
    thdd=st.floats(-10, 10),
    m=st.floats(0.1, 10),
    ell=st.floats(0.1, 2),
)
def test_single_pendulum(th, thd, thdd, m, ell) -> None:
    """Point mass m at ℓ from the pivot, angle θ from the upward vertical: M = mℓ²,
    B = 0, V = mgℓ cos θ → G = −mgℓ sin θ; a uniform rod (centre at ℓ/2, I = mℓ²/12) gives
    M = mℓ²/3 and G = −mgℓ sin θ/2."""
    g = 9.81
    point = chain([[1.0]], [[ell]], [[0.0]], [m])
    M, B, G = (x[0] for x in dyn.terms(point, [th], [thd]))
    np.testing.assert_allclose(M, [[m * ell**2]], rtol=1e-13)
    np.testing.assert_allclose(B, [0.0], atol=1e-13 * m * ell**2 * (1 + thd**2))
    np.testing.assert_allclose(G, [-m * g * ell * np.sin(th)], rtol=1e-12, atol=1e-12 * m * ell)
    tau = dyn.inverse_dynamics(point, [th], [thd], [thdd])[0, 0]
    assert tau == pytest.approx(
        m * ell**2 * thdd - m * g * ell * np.sin(th),
        rel=1e-12,
        abs=1e-11 * m * ell * (g + ell * abs(thdd)),
    )
    rod = chain([[1.0]], [[ell / 2]], [[0.0]], [m], inertia=[m * ell**2 / 12], body_dir=[0])
    M, B, G = (x[0] for x in dyn.terms(rod, [th], [thd]))
    np.testing.assert_allclose(M, [[m * ell**2 / 3]], rtol=1e-13)
    np.testing.assert_allclose(G, [-m * g * ell / 2 * np.sin(th)], rtol=1e-12, atol=1e-12 * m * ell)
    hanging = chain([[1.0]], [[ell]], [[0.0]], [m], phi0=[np.pi])  # θ = 0 hangs down
    G = dyn.gravity_forces(hanging, [th])[0]
    np.testing.assert_allclose(G, [m * g * ell * np.sin(th)], rtol=1e-12, atol=1e-12 * m * ell)


@settings(max_examples=50, deadline=None)
@given(
    th=angles,
    thd=rates,
    thdd=arrays(float, 2, elements=st.floats(-10, 10)),
    m1=st.floats(0.1, 10),
    m2=st.floats(0.1, 10),
    l1=st.floats(0.1, 2),
    l2=st.floats(0.1, 2),
)
def test_double_pendulum(th, thd, thdd, m1, m2, l1, l2) -> None:
    """Point masses m1 at l1 e(θ1) and m2 at l1 e(θ1) + l2 e(θ1 + θ2) (relative angles):
    M11 = (m1+m2)l1² + m2l2² + 2m2l1l2 cos θ2, M12 = m2l2² + m2l1l2 cos θ2, M22 = m2l2²;
    with h = m2l1l2 sin θ2: B1 = −h(2θ̇1θ̇2 + θ̇2²), B2 = hθ̇1²;
    G1 = −(m1+m2)g l1 sin θ1 − m2 g l2 sin(θ1+θ2), G2 = −m2 g l2 sin(θ1+θ2)."""
    g = 9.81
    model = chain([[1, 0], [1, 1]], [[l1, 0], [l1, l2]], np.zeros((2, 2)), [m1, m2])
    M, B, G = (x[0] for x in dyn.terms(model, th, thd))
    c2, s2 = np.cos(th[1]), np.sin(th[1])
    M_ref = np.array(
        [
            [
                (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2,
                m2 * l2**2 + m2 * l1 * l2 * c2,
            ],
            [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2],
        ]
    )
    hh = m2 * l1 * l2 * s2
    B_ref = np.array([-hh * (2 * thd[0] * thd[1] + thd[1] ** 2), hh * thd[0] ** 2])
    G_ref = np.array(
        [
            -(m1 + m2) * g * l1 * np.sin(th[0]) - m2 * g * l2 * np.sin(th.sum()),
            -m2 * g * l2 * np.sin(th.sum()),
        ]
    )
    s = (m1 + m2) * (l1 + l2) ** 2 * (1 + np.abs(thd).max() ** 2 + np.abs(thdd).max()) + 1
    np.testing.assert_allclose(M, M_ref, rtol=0, atol=1e-13 * s)
    np.testing.assert_allclose(B, B_ref, rtol=0, atol=1e-13 * s)
    np.testing.assert_allclose(G, G_ref, rtol=0, atol=1e-13 * s * g)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(model, th, thd, thdd)[0],
        M_ref @ thdd + B_ref + G_ref,
        rtol=0,
        atol=1e-12 * s * g,
    )


@settings(max_examples=50, deadline=None)
@given(
    th=st.floats(-3.1, 3.1),
    r=st.floats(0.1, 2),
    thd=st.floats(-4, 4),
    rd=st.floats(-4, 4),
    m=st.floats(0.1, 10),
)
def test_revolute_prismatic_slider(th, r, thd, rd, m) -> None:
    """A mass m at distance r (prismatic) along a rod at angle θ, p = r e(θ):
    M = diag(mr², m), B = (2mrṙθ̇, −mrθ̇²), G = (−mgr sin θ, mg cos θ)."""
    g = 9.81
    model = chain([[1.0, 0.0]], [[0.0]], [[1.0]], [m], prismatic=1)
    M, B, G = (x[0] for x in dyn.terms(model, [th, r], [thd, rd]))
    s = m * (1 + r) ** 2 * (1 + thd**2 + rd**2) + 1
    np.testing.assert_allclose(M, np.diag([m * r**2, m]), rtol=0, atol=1e-13 * s)
    np.testing.assert_allclose(B, [2 * m * r * rd * thd, -m * r * thd**2], rtol=0, atol=1e-13 * s)
    np.testing.assert_allclose(
        G, [-m * g * r * np.sin(th), m * g * np.cos(th)], rtol=0, atol=1e-13 * s * g
    )


# ---------------------------------------------------------------------------------------------
# Property tests over random states of the full model


@settings(max_examples=40, deadline=None)
@given(
    q=arrays(float, 9, elements=st.floats(-1.5, 1.5)),
    qd=arrays(float, 9, elements=st.floats(-3, 3)),
    qdd=arrays(float, 9, elements=st.floats(-10, 10)),
)
def test_full_model_properties(q, qd, qdd) -> None:
    M, B, G = (x[0] for x in dyn.terms(FULL, q, qd))
    assert np.allclose(M, M.T, rtol=0, atol=1e-13 * np.abs(M).max())
    assert np.linalg.eigvalsh(M)[0] > 0
    # Passivity of the Coriolis terms: q̇ᵀB = ½ q̇ᵀṀ q̇ with Ṁ = dM/dt along q̇.
    h = 1e-6
    Mdot = (dyn.mass_matrix(FULL, q + h * qd)[0] - dyn.mass_matrix(FULL, q - h * qd)[0]) / (2 * h)
    s = force_scale(FULL, q[None], qd[None], qdd[None]) * (1 + np.abs(qd).max()) ** 3
    assert abs(qd @ B - 0.5 * qd @ Mdot @ qd) <= 10 * s * (h**2 / 6 + 4 * EPS / h)
    tau = dyn.inverse_dynamics(FULL, q, qd, qdd)
    back = dyn.forward_dynamics(FULL, q, qd, tau)[0]
    assert np.allclose(back, qdd, rtol=0, atol=1e-11 * np.linalg.cond(M) * (1 + np.abs(qdd).max()))


# ---------------------------------------------------------------------------------------------
# The fast paths agree with the plain formulas of the module docstring


@pytest.mark.parametrize("name", sorted(MODELS))
def test_fast_dynamics_equal_the_plain_sums(name: str) -> None:
    """M = Σ M_j J_jᵀJ_j + I_j A_jᵀA_j, B = Σ M_j J_jᵀ J̇_j q̇, G = Σ M_j g ∂z_j/∂q by einsum over
    the point Jacobians; ID, the momentum rate Σ M_j p̈_j and the centre of mass likewise."""
    model = MODELS[name]
    q, qd, qdd = random_state(model, np.random.default_rng(11), 10)
    idx = model.massive
    m = model.mass[idx]
    J = kin.jacobians(model, q, idx)
    bias = kin.bias_accelerations(model, q, qd, idx)
    rot = sum(
        model.inertia[j] * np.outer(model.A[model.body_dir[j]], model.A[model.body_dir[j]])
        for j in np.flatnonzero(model.inertia)
    )
    M = np.einsum("p,npci,npcj->nij", m, J, J) + rot
    B = np.einsum("p,npci,npc->ni", m, J, bias)
    G = model.gravity * np.einsum("p,npi->ni", m, J[:, :, 1, :])
    s = force_scale(model, q, qd, qdd)
    tol = dict(rtol=0, atol=1e-13 * s)
    Mf, Bf, Gf = dyn.terms(model, q, qd)
    np.testing.assert_allclose(Mf, M, **tol)
    np.testing.assert_allclose(Bf, B, **tol)
    np.testing.assert_allclose(Gf, G, **tol)
    tau, rate = dyn.inverse_dynamics_and_momentum(model, q, qd, qdd)
    np.testing.assert_allclose(tau, np.einsum("nij,nj->ni", M, qdd) + B + G, **tol)
    acc = np.einsum("npci,ni->npc", J, qdd) + bias
    np.testing.assert_allclose(rate, np.einsum("p,npc->nc", m, acc), **tol)
    trig = kin.direction_trig(model, q)
    np.testing.assert_allclose(dyn.inverse_dynamics(model, q, qd, qdd, trig=trig), tau, **tol)
    com = np.einsum("p,npc->nc", m, kin.positions(model, q, idx)) / m.sum()
    np.testing.assert_allclose(dyn.centre_of_mass(model, q, trig=trig), com, rtol=0, atol=1e-14)
    gram, mu = dyn.mass_moments(model)
    LD = kin.lengths(model, idx)  # Γ = Σ M_j LD_jᵀ LD_j, μ = Σ M_j LD_j
    np.testing.assert_allclose(gram, np.einsum("p,pk,pl->kl", m, LD, LD), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(mu, m @ LD, rtol=1e-14, atol=1e-15)
