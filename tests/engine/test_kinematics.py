"""Forward kinematics: eq. (14) written out, Jacobians and J̇q̇ against central differences
(tolerances derived from the step), the mirrored swing leg (A10), shapes and errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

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


def random_q(model: ChainModel, rng: np.random.Generator, n: int = 8) -> np.ndarray:
    """Angles in [−1.2, 1.2] rad, d6 in [0.1, 0.9] m."""
    q = rng.uniform(-1.2, 1.2, (n, model.ndof))
    if model.prismatic >= 0:
        q[:, model.prismatic] = rng.uniform(0.1, 0.9, n)
    return q


def fd_scale(model: ChainModel, q: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
    """Per point, a bound on the ``order``-th derivative of p(q + εu) in ε: each term ℓ_k e(φ_k)
    gives at most (|ℓ_k| + order·|D_k u_d6|)·max(1, |A_k u|)^order, since φ_k changes at the rate
    A_k u and ℓ_k (affine in d6) at D_k u_d6. ``u`` (N, n) or (n,); returns (N, P, 1)."""
    u = np.broadcast_to(u, q.shape)
    i = model.prismatic
    d6 = np.abs(q[:, i]) if i >= 0 else np.zeros(len(q))
    ud6 = np.abs(u[:, i]) if i >= 0 else np.zeros(len(q))
    ell = (
        np.abs(model.L)[None]
        + np.abs(model.D)[None] * d6[:, None, None]
        + order * np.abs(model.D)[None] * ud6[:, None, None]
    )  # (N, P, K)
    rate = np.maximum(1.0, np.abs(u @ model.A.T))  # (N, K)
    return np.einsum("npk,nk->np", ell, rate**order)[..., None]


def central_tol(h: float, scale: np.ndarray | float) -> np.ndarray | float:
    """Central first difference: truncation h²/6·|f'''| + rounding 2ε|f|/h (``scale`` bounds
    both |f'''| and |f|), with a margin of 4."""
    return 4 * scale * (h**2 / 6 + 2 * EPS / h) + 1e-14


# ---------------------------------------------------------------------------------------------
# Eq. (14) and the other points written out


def eq14_tip(q: np.ndarray, sc: Scenario) -> np.ndarray:
    """Eq. (14) literally; the ground point (x0, z0) is under the stance ankle (A8)."""
    t1, t2, t3, t4, t5, d6 = (q[:, i] for i in range(6))
    b, c = sc.body, sc.crutch
    x = (
        b.L1 * np.sin(t1)
        + b.L2 * np.sin(t1 - t2)
        + b.L3 * np.sin(t1 - (t2 + t3))
        + b.L4 * np.sin(t1 + t4 - (t2 + t3))
        + (c.L5 + d6) * np.sin(t1 + t4 + t5 - (t2 + t3))
    )
    z = (
        b.L1 * np.cos(t1)
        + b.L2 * np.cos(t1 - t2)
        + b.L3 * np.cos(t1 - (t2 + t3))
        + b.L4 * np.cos(t1 + t4 - (t2 + t3))
        + (c.L5 + d6) * np.cos(t1 + t4 + t5 - (t2 + t3))
        + b.L0
    )
    return np.stack([x, z], axis=1)


def e(phi: np.ndarray) -> np.ndarray:
    return np.stack([np.sin(phi), np.cos(phi)], axis=-1)


def test_tip_is_eq14() -> None:
    q = random_q(FULL, np.random.default_rng(1), 50)
    tip = kin.positions(FULL, q, [FULL.index("tip")])[:, 0]
    np.testing.assert_allclose(tip, eq14_tip(q, SC), rtol=0, atol=1e-14)


def test_tip_jacobian_is_the_gradient_of_eq14() -> None:
    """W = ∂r_c/∂q of eq. (14), by central differences of the literal expression."""
    rng = np.random.default_rng(2)
    q = random_q(FULL, rng, 6)
    W = kin.jacobians(FULL, q, [FULL.index("tip")])[:, 0]
    h = 1e-5
    for i in range(9):
        dq = np.zeros(9)
        dq[i] = h
        fd = (eq14_tip(q + dq, SC) - eq14_tip(q - dq, SC)) / (2 * h)
        scale = fd_scale(FULL, q, dq / h, 3)[:, FULL.index("tip")]
        np.testing.assert_allclose(W[:, :, i], fd, rtol=0, atol=central_tol(h, scale.max()))
    np.testing.assert_array_equal(W[:, :, 6:], 0.0)  # the swing leg does not move the tip


def test_all_joint_positions_written_out() -> None:
    """Stance chain with the eq. (14) signs; swing leg mirrored (A10) from the pelvis."""
    b, c = SC.body, SC.crutch
    q = random_q(FULL, np.random.default_rng(3), 20)
    t1, t2, t3, t4, t5, d6, t3r, t2r, t1r = q.T
    ankle = np.array([0.0, b.L0])
    knee = ankle + b.L1 * e(t1)
    hip = knee + b.L2 * e(t1 - t2)
    pelvis = t1 - t2 - t3
    lowback = hip + b.L3 * e(pelvis)
    shoulder = lowback + b.L4 * e(pelvis + t4)
    crutch = pelvis + t4 + t5
    tip = shoulder + (c.L5 + d6)[:, None] * e(crutch)
    knee_r = hip - b.L2 * e(pelvis + t3r)
    ankle_r = knee_r - b.L1 * e(pelvis + t3r + t2r)
    foot = pelvis + t3r + t2r - t1r
    sole_r = ankle_r - b.L0 * e(foot)
    toe_r = sole_r + b.l_af * np.stack([np.cos(foot), -np.sin(foot)], axis=1)
    expected = {
        "knee_l": knee,
        "hip": hip,
        "lowback": lowback,
        "shoulder": shoulder,
        "tip": tip,
        "knee_r": knee_r,
        "ankle_r": ankle_r,
        "sole_r": sole_r,
        "toe_r": toe_r,
        "tube_end": shoulder + c.L5 * e(crutch),
        "rod_com": shoulder + (c.L5 + d6 - c.L6 / 2)[:, None] * e(crutch),
        "pelvis_com": hip + b.L3 / 2 * e(pelvis),
        "thigh_r_com": hip - b.L2 / 2 * e(pelvis + t3r),
    }
    p = kin.positions(FULL, q)
    for name, value in expected.items():
        np.testing.assert_allclose(p[:, FULL.index(name)], value, atol=1e-14, err_msg=name)
    angles = kin.link_angles(FULL, q)
    np.testing.assert_allclose(angles[:, 2], pelvis, atol=1e-15)
    np.testing.assert_allclose(angles[:, 4], crutch, atol=1e-15)


def test_equal_joint_values_mean_the_same_posture() -> None:
    """A10: with the pelvis upright (θ3l = θ1l − θ2l) and the swing joints equal to the stance
    joints, the swing leg coincides with the stance leg and its foot is flat on the ground."""
    rng = np.random.default_rng(4)
    q = random_q(FULL, rng, 10)
    q[:, 2] = q[:, 0] - q[:, 1]
    q[:, 6], q[:, 7], q[:, 8] = q[:, 2], q[:, 1], q[:, 0]
    p = kin.positions(FULL, q)
    np.testing.assert_allclose(p[:, FULL.index("knee_r")], p[:, FULL.index("knee_l")], atol=1e-14)
    np.testing.assert_allclose(p[:, FULL.index("ankle_r")], [[0.0, SC.body.L0]] * 10, atol=1e-14)
    np.testing.assert_allclose(p[:, FULL.index("sole_r")], 0.0, atol=1e-14)
    np.testing.assert_allclose(p[:, FULL.index("toe_r")], [[SC.body.l_af, 0]] * 10, atol=1e-14)
    np.testing.assert_allclose(kin.link_angles(FULL, q)[:, 7], 0.0, atol=1e-15)


def test_reduced_model_is_the_upper_body_of_the_full_model() -> None:
    """A22: rooted at the lower back with a frozen pelvis, the reduced chain's points coincide
    with the full chain's at the same (θ4, θ5, d6)."""
    q = random_q(FULL, np.random.default_rng(5), 10)
    full_p = kin.positions(FULL, q)
    for i in range(10):
        base = full_p[i, FULL.index("lowback")]
        red = reduced_model(SC, base, kin.link_angles(FULL, q[i])[0, 2])
        red_p = kin.positions(red, q[i, 3:6])[0]
        for name in red.point_names:
            np.testing.assert_allclose(
                red_p[red.index(name)], full_p[i, FULL.index(name)], atol=1e-14, err_msg=name
            )


# ---------------------------------------------------------------------------------------------
# Derivatives against finite differences


@pytest.mark.parametrize("name", sorted(MODELS))
def test_jacobians_match_central_differences(name: str) -> None:
    model = MODELS[name]
    q = random_q(model, np.random.default_rng(6), 8)
    J = kin.jacobians(model, q)
    h = 1e-5
    for i in range(model.ndof):
        dq = np.zeros(model.ndof)
        dq[i] = h
        tol = central_tol(h, fd_scale(model, q, dq / h, 3))
        fd = (kin.positions(model, q + dq) - kin.positions(model, q - dq)) / (2 * h)
        err = np.abs(J[..., i] - fd)
        assert np.all(err <= tol), f"column {i}: worst {err.max():.2e}"


@pytest.mark.parametrize("name", sorted(MODELS))
def test_bias_acceleration_matches_derivative_of_jacobian(name: str) -> None:
    """J̇q̇ = (d/dε J(q + ε q̇))|₀ · q̇, by a central difference in ε."""
    model = MODELS[name]
    rng = np.random.default_rng(7)
    q = random_q(model, rng, 8)
    qd = rng.uniform(-2, 2, q.shape)
    h = 1e-5
    fd = np.einsum(
        "npci,ni->npc",
        (kin.jacobians(model, q + h * qd) - kin.jacobians(model, q - h * qd)) / (2 * h),
        qd,
    )
    tol = central_tol(h, fd_scale(model, q, qd, 3))
    err = np.abs(kin.bias_accelerations(model, q, qd) - fd)
    assert np.all(err <= tol), f"worst {err.max():.2e}"


def test_velocities_and_accelerations_along_a_trajectory() -> None:
    """q(t) = q + q̇t + ½q̈t²: ṗ(0) = J q̇ and p̈(0) = J q̈ + J̇ q̇ against central differences
    of p(q(t)); second difference truncation h²/12·|p''''|, rounding 4ε|p|/h²."""
    rng = np.random.default_rng(8)
    q = random_q(FULL, rng, 6)
    qd, qdd = rng.uniform(-2, 2, q.shape), rng.uniform(-5, 5, q.shape)

    def p(t: float) -> np.ndarray:
        return kin.positions(FULL, q + qd * t + 0.5 * qdd * t**2)

    h = 1e-4
    scale = fd_scale(FULL, q, np.abs(qd) + np.abs(qdd), 4)  # |q̇ + q̈t| ≤ |q̇| + |q̈| for t ≤ 1
    v = (p(h) - p(-h)) / (2 * h)
    a = (p(h) - 2 * p(0) + p(-h)) / h**2
    assert np.all(np.abs(kin.velocities(FULL, q, qd) - v) <= central_tol(h, scale))
    tol2 = 4 * scale * (h**2 / 12 + 4 * EPS / h**2)
    assert np.all(np.abs(kin.accelerations(FULL, q, qd, qdd) - a) <= tol2)


@settings(max_examples=40, deadline=None)
@given(
    q=arrays(float, 9, elements=st.floats(-1.5, 1.5)),
    qd=arrays(float, 9, elements=st.floats(-3, 3)),
)
def test_tip_velocity_property(q: np.ndarray, qd: np.ndarray) -> None:
    """W q̇ is the time derivative of eq. (14) along q + q̇t for any state."""
    h = 1e-6
    fd = (eq14_tip((q + h * qd)[None], SC) - eq14_tip((q - h * qd)[None], SC)) / (2 * h)
    v = kin.velocities(FULL, q, qd, [FULL.index("tip")])[:, 0]
    scale = float(fd_scale(FULL, q[None], qd, 3)[0, FULL.index("tip"), 0])
    np.testing.assert_allclose(v, fd, rtol=0, atol=central_tol(h, scale))


# ---------------------------------------------------------------------------------------------
# Shapes and errors


def test_point_selection_and_batching_agree() -> None:
    rng = np.random.default_rng(9)
    q, qd = random_q(FULL, rng, 5), rng.normal(size=(5, 9))
    idx = np.array([FULL.index("tip"), FULL.index("hip"), FULL.index("rod_com")])
    assert kin.positions(FULL, q).shape == (5, len(FULL.point_names), 2)
    assert kin.jacobians(FULL, q).shape == (5, len(FULL.point_names), 2, 9)
    # The selected points go through their own einsum, whose summation order numpy may change
    # between releases: equal to a few ulps of the magnitudes summed (positions ~1 m,
    # Jacobian entries ~1 m, bias accelerations ~|qd|^2 m), not bit for bit.
    eps = np.finfo(float).eps
    pairs = [
        (kin.positions(FULL, q, idx), kin.positions(FULL, q)[:, idx], 1.0),
        (kin.jacobians(FULL, q, idx), kin.jacobians(FULL, q)[:, idx], 1.0),
        (
            kin.bias_accelerations(FULL, q, qd, idx),
            kin.bias_accelerations(FULL, q, qd)[:, idx],
            float(np.max(np.sum(qd**2, axis=1))),
        ),
    ]
    for picked, whole, scale in pairs:
        np.testing.assert_allclose(picked, whole, rtol=0, atol=16 * 9 * eps * scale)
    for i in range(5):  # one sample (n,) gives the same row as the batch
        np.testing.assert_allclose(
            kin.jacobians(FULL, q[i])[0], kin.jacobians(FULL, q)[i], rtol=0, atol=1e-15
        )


def test_bad_shapes_name_the_argument() -> None:
    with pytest.raises(ValueError, match=r"^q must have shape \(N, 9\)"):
        kin.positions(FULL, np.zeros(8))
    with pytest.raises(ValueError, match=r"^qd must have shape"):
        kin.bias_accelerations(FULL, np.zeros(9), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"^qdd must have shape"):
        kin.accelerations(FULL, np.zeros(9), np.zeros(9), np.zeros((1, 1, 9)))
    assert kin.as_samples("x", [1.0, 2.0], 2).shape == (1, 2)


# ---------------------------------------------------------------------------------------------
# The fast paths agree with the plain formulas


def plain_terms(model: ChainModel, q: np.ndarray):
    """ℓ (N, P, K), e and n (N, K, 2) straight from the model docstring."""
    phi = q @ model.A.T + model.phi0
    e_ = np.stack([np.sin(phi), np.cos(phi)], axis=-1)
    n_ = np.stack([np.cos(phi), -np.sin(phi)], axis=-1)
    ell = model.L[None] + model.D[None] * (
        q[:, model.prismatic, None, None] if model.prismatic >= 0 else 0.0
    )
    return ell, e_, n_


@pytest.mark.parametrize("name", sorted(MODELS))
def test_fast_kinematics_equal_the_plain_sums(name: str) -> None:
    """p = Σ ℓ e, J = Σ ℓ n A (+ D e), J̇q̇ = Σ (2ℓ̇φ̇ n − ℓφ̇² e) by einsum, for all points and
    for subsets (single points use a shorter chain), with and without shared sin/cos."""
    model = MODELS[name]
    rng = np.random.default_rng(10)
    q = random_q(model, rng, 12)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    ell, e_, n_ = plain_terms(model, q)
    p = model.base + np.einsum("npk,nkc->npc", ell, e_)
    J = np.einsum("npk,nkc,ki->npci", ell, n_, model.A)
    phid = qd @ model.A.T
    bias = -np.einsum("npk,nk,nkc->npc", ell, phid**2, e_)
    if model.prismatic >= 0:
        J[..., model.prismatic] += np.einsum("pk,nkc->npc", model.D, e_)
        bias += 2 * np.einsum("pk,n,nk,nkc->npc", model.D, qd[:, model.prismatic], phid, n_)
    vel = np.einsum("npci,ni->npc", J, qd)
    acc = np.einsum("npci,ni->npc", J, qdd) + bias
    trig = kin.direction_trig(model, q)
    P = len(model.point_names)
    for pts in (
        None,
        [model.index("tip")] if "tip" in model.point_names else [P - 1],
        [0],
        list(range(0, P, 3)),
        model.massive,
    ):
        sel = slice(None) if pts is None else pts
        for t in (None, trig):
            got = {
                "positions": kin.positions(model, q, pts, trig=t),
                "jacobians": kin.jacobians(model, q, pts, trig=t),
                "bias": kin.bias_accelerations(model, q, qd, pts, trig=t),
                "velocities": kin.velocities(model, q, qd, pts, trig=t),
                "accelerations": kin.accelerations(model, q, qd, qdd, pts, trig=t),
            }
            ref = {
                "positions": p[:, sel],
                "jacobians": J[:, sel],
                "bias": bias[:, sel],
                "velocities": vel[:, sel],
                "accelerations": acc[:, sel],
            }
            for key, value in got.items():
                np.testing.assert_allclose(value, ref[key], rtol=0, atol=1e-13, err_msg=key)
            mp = kin.motion_of_points(model, q, qd, qdd, pts, trig=t)
            for value, key in zip(mp, ("positions", "velocities", "accelerations"), strict=True):
                np.testing.assert_allclose(value, ref[key], rtol=0, atol=1e-13, err_msg=key)
        f = rng.normal(size=(12, P, 2))[:, sel]
        np.testing.assert_allclose(
            kin.generalised_forces(model, q, f, pts),
            np.einsum("npci,npc->ni", J[:, sel], f),
            rtol=0,
            atol=1e-13,
        )
