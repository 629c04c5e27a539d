"""Lift-off at the start of stage 2 (eqs. 30–32) against a real MuJoCo tip–ground contact."""

from __future__ import annotations

import numpy as np
import pytest

from engine.params import Friction, Scenario

pytest.importorskip("mujoco")

from engine.verify import compare_liftoff, liftoff_experiment, region_distance  # noqa: E402

SQUARE = [
    {"mode": "x+", "a": 1, "b": 0, "c": -1},
    {"mode": "x-", "a": -1, "b": 0, "c": -1},
    {"mode": "y+", "a": 0, "b": 1, "c": -1},
    {"mode": "y-", "a": 0, "b": -1, "c": -1},
]


def test_region_distance_of_a_square():
    x = np.array([0.0, 0.5, 2.0, 2.0, -3.0, 0.0])
    y = np.array([0.0, 0.0, 0.0, 2.0, -5.0, 1.0])
    d = region_distance(SQUARE, x, y)
    assert np.allclose(d, [-1.0, -0.5, 1.0, np.sqrt(2.0), np.hypot(2.0, 4.0), 0.0])


def test_region_distance_scaling_unbounded_and_empty():
    wedge = [{"a": -1, "b": 0, "c": 0}, {"a": 0, "b": -1, "c": 0}]  # x ≥ 0, y ≥ 0
    assert np.allclose(region_distance(wedge, [-3.0, 1.0], [-4.0, 5.0]), [5.0, -1.0])
    # |τ5| ≤ 1 is |τ5/2| ≤ 0.5 in normalised coordinates: 4 → 2, at 1.5 from 0.5.
    assert np.allclose(region_distance(SQUARE, [4.0], [0.0], scale=(2.0, 1.0)), [1.5])
    empty = [{"a": 1, "b": 0, "c": 1}, {"a": -1, "b": 0, "c": 1}]  # x ≤ −1 and x ≥ 1
    assert np.isinf(region_distance(empty, [0.0], [0.0])[0])
    with pytest.raises(ValueError, match="numeric a, b, c"):
        region_distance([{"a": 1}], [0.0], [0.0])


def test_pulling_the_rod_in_lifts_and_pushing_it_out_presses():
    sc = Scenario()
    exp = liftoff_experiment(sc, [0.0, 0.0, 0.0], [-1000.0, 0.0, 1000.0])
    assert exp.separated.tolist() == [True, False, False]
    assert exp.normal_force0[0] == 0.0 and exp.normal_force0[2] > exp.normal_force0[1] > 0
    assert exp.rise[0] > 1e-3


def _reference_inequalities(sc: Scenario) -> list[dict]:
    """Eqs. (30)–(31) at rest, written here from the engine's reduced model (independent of
    engine.region): each mode's λn as an affine function of (τ5, f6)."""
    from engine import dynamics, kinematics
    from engine.model import full_model, reduced_model
    from engine.stage1 import stage1_motion

    qf = stage1_motion(sc).q[-1]
    fm = full_model(sc)
    base = kinematics.positions(fm, qf, np.array([fm.index("lowback")]))[0, 0]
    rm = reduced_model(sc, base, kinematics.link_angles(fm, qf)[0, 2])
    q = qf[3:6]
    M, B, G = (x[0] for x in dynamics.terms(rm, q, np.zeros(3)))
    W = kinematics.jacobians(rm, q, np.array([rm.index("tip")]))[0, 0]
    Mi = np.linalg.inv(M)
    E = np.eye(3)[:, 1:]
    row = np.linalg.solve(W @ Mi @ W.T, W @ Mi)[1]  # λn = row·(B + G − E u)
    out = [{"mode": "stick", "a": -row @ E[:, 0], "b": -row @ E[:, 1], "c": row @ (B + G)}]
    for sigma in (1.0, -1.0):
        k = W[1] @ Mi / (W[1] @ Mi @ (W[1] - sigma * sc.friction.mu_crutch * W[0]))
        out.append(
            {"mode": f"slip{sigma:+.0f}", "a": -k @ E[:, 0], "b": -k @ E[:, 1], "c": k @ (B + G)}
        )
    return out


@pytest.mark.parametrize("mu", [0.2878, 0.6])
def test_reference_region_agrees_with_mujoco(mu):
    sc = Scenario(friction=Friction(mu_crutch=mu))
    cmp = compare_liftoff(sc, _reference_inequalities(sc), n=11)
    assert cmp.agreement >= 0.97
    # Every disagreement is next to the boundary (bound-normalised distance).
    assert all(abs(d["distance"]) < 0.02 for d in cmp.disagreements), cmp.disagreements
    assert cmp.distance.shape == (121,) and cmp.predicted.any() and (~cmp.predicted).any()


def test_engine_region_agrees_with_mujoco():
    """engine.region's half-planes (via the pipeline) against MuJoCo on a 15 × 15 grid."""
    from engine.pipeline import analyze

    sc = Scenario()
    an = analyze(sc)
    cmp = compare_liftoff(sc, an.region.inequalities, n=15)
    assert cmp.agreement >= 0.97
    assert all(abs(d["distance"]) < 0.02 for d in cmp.disagreements), cmp.disagreements
    if an.region.point is not None and an.region.inside:
        exp = liftoff_experiment(sc, [an.region.point[0]], [an.region.point[1]])
        assert exp.separated[0]
