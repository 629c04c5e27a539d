"""Gait planning, eqs. (3)–(12): the three-knot spline against its definition, finite
differences and scipy's CubicSpline; the paper's eq. (5) system written out; rest-to-rest
cubics; the stage-1 and stage-2 knot values."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from engine.params import LEAN, Scenario, scenario_from_dict
from engine.planning import (
    RestToRestCubic,
    ThreeKnotSpline,
    plan_stage1,
    plan_stage2,
    stage1_window,
)

EPS = np.finfo(float).eps

knots_st = st.tuples(st.floats(-5, 5), st.floats(0.05, 3), st.floats(0.05, 3)).map(
    lambda a: (a[0], a[0] + a[1], a[0] + a[1] + a[2])
)
values_st = st.tuples(*[st.floats(-2, 2)] * 3)
ends_st = st.sampled_from(["natural", "clamped"])


def scipy_spline(s: ThreeKnotSpline) -> CubicSpline:
    return CubicSpline(s.knots, s.values, bc_type=s.ends)


def fd_points(knots: tuple[float, float, float], h: float, n: int = 41) -> np.ndarray:
    """Sample points at least 3h away from every knot: within a piece the spline is one cubic,
    so the central-difference error bounds below hold exactly."""
    t0, t1, t2 = knots
    a = np.linspace(t0 + 3 * h, t1 - 3 * h, n)
    b = np.linspace(t1 + 3 * h, t2 - 3 * h, n)
    return np.concatenate([a, b])


# ---------------------------------------------------------------------------------------------
# ThreeKnotSpline


@settings(max_examples=60, deadline=None)
@given(knots=knots_st, values=values_st, ends=ends_st)
def test_spline_interpolates_its_knots(knots, values, ends) -> None:
    s = ThreeKnotSpline(knots, values, ends)
    y, _, _ = s(np.array(knots))
    scale = max(1.0, max(map(abs, values)))
    np.testing.assert_allclose(y, values, rtol=0, atol=50 * EPS * scale)


@settings(max_examples=60, deadline=None)
@given(knots=knots_st, values=values_st)
def test_natural_ends_have_zero_curvature(knots, values) -> None:
    s = ThreeKnotSpline(knots, values, "natural")
    _, _, ydd = s(np.array([knots[0], knots[2]]))
    h = min(knots[1] - knots[0], knots[2] - knots[1])
    scale = max(1.0, max(map(abs, values))) / h**2
    np.testing.assert_allclose(ydd, 0.0, atol=1e3 * EPS * scale)


@settings(max_examples=60, deadline=None)
@given(knots=knots_st, values=values_st)
def test_clamped_ends_have_zero_slope(knots, values) -> None:
    s = ThreeKnotSpline(knots, values, "clamped")
    _, yd, _ = s(np.array([knots[0], knots[2]]))
    h = min(knots[1] - knots[0], knots[2] - knots[1])
    np.testing.assert_allclose(yd, 0.0, atol=1e3 * EPS * max(1.0, max(map(abs, values))) / h)


@settings(max_examples=60, deadline=None)
@given(knots=knots_st, values=values_st, ends=ends_st)
def test_c2_at_the_middle_knot(knots, values, ends) -> None:
    """Left limits at t1 by exact polynomial extrapolation from t1 − kε (k = 1..4): the left
    piece is a cubic, so value/slope/curvature extrapolate exactly with 4/3/2 points."""
    s = ThreeKnotSpline(knots, values, ends)
    t1 = knots[1]
    eps = 1e-3 * (knots[1] - knots[0])
    y, yd, ydd = s(t1 - eps * np.arange(1, 5))
    left = (
        4 * y[0] - 6 * y[1] + 4 * y[2] - y[3],
        3 * yd[0] - 3 * yd[1] + yd[2],
        2 * ydd[0] - ydd[1],
    )
    right = [a[0] for a in s(np.array([t1]))]
    h = min(knots[1] - knots[0], knots[2] - knots[1])
    scale = max(1.0, max(map(abs, values)))
    for k, (lv, rv) in enumerate(zip(left, right, strict=True)):
        np.testing.assert_allclose(lv, rv, rtol=0, atol=1e5 * EPS * scale / h**k)


@settings(max_examples=40, deadline=None)
@given(knots=knots_st, values=values_st, ends=ends_st)
def test_spline_derivatives_match_finite_differences(knots, values, ends) -> None:
    """Central differences with step h: error of y' is h²/6·|y'''| (+ rounding 2ε|y|/h);
    y'' has no truncation error for a cubic (y'''' = 0), only rounding 4ε|y|/h²."""
    s = ThreeKnotSpline(knots, values, ends)
    h = 1e-4 * min(knots[1] - knots[0], knots[2] - knots[1])
    t = fd_points(knots, h)
    y, yd, ydd = s(t)
    yp, _, _ = s(t + h)
    ym, _, _ = s(t - h)
    y3 = np.max(np.abs(scipy_spline(s)(t, 3)))  # the spline's |y'''| (piecewise constant)
    ymax = max(np.max(np.abs(y)), 1.0)
    tol1 = h**2 / 6 * y3 + 8 * EPS * ymax / h
    tol2 = 16 * EPS * ymax / h**2
    np.testing.assert_allclose((yp - ym) / (2 * h), yd, rtol=0, atol=2 * tol1)
    np.testing.assert_allclose((yp - 2 * y + ym) / h**2, ydd, rtol=0, atol=2 * tol2 + 1e-9)


@settings(max_examples=60, deadline=None)
@given(knots=knots_st, values=values_st, ends=ends_st)
def test_spline_agrees_with_scipy(knots, values, ends) -> None:
    """Eqs. (3)–(6) are the textbook cubic spline (A3: local coordinate per interval)."""
    s = ThreeKnotSpline(knots, values, ends)
    ref = scipy_spline(s)
    t = np.linspace(knots[0], knots[2], 201)
    y, yd, ydd = s(t)
    h = min(knots[1] - knots[0], knots[2] - knots[1])
    scale = max(1.0, max(map(abs, values)))
    np.testing.assert_allclose(y, ref(t), rtol=0, atol=1e3 * EPS * scale)
    np.testing.assert_allclose(yd, ref(t, 1), rtol=0, atol=1e3 * EPS * scale / h)
    np.testing.assert_allclose(ydd, ref(t, 2), rtol=0, atol=1e3 * EPS * scale / h**2)
    np.testing.assert_allclose(s.slopes(), ref(np.array(knots), 1), atol=1e3 * EPS * scale / h)


def test_paper_eq5_system_for_the_ankle_angle() -> None:
    """Eq. (5) written out with the paper's T_d, T_m, T_c and q_b, q_f; eq. (6) for a_i, b_i;
    eq. (3) in the local coordinate. The engine's θ_a spline must give the same numbers."""
    sc = Scenario()
    g = sc.gait
    Td, Tm, Tc, qb, qf = g.Td, g.Tm, g.Tc, g.q_b, g.q_f
    a11, a12 = 2 / (Tm - Td), 1 / (Tm - Td)
    a22 = 2 * (1 / (Tm - Td) + 1 / (Tc - Tm))
    a23 = 1 / (Tc - Tm)
    a33 = 2 / (Tc - Tm)
    A = np.array([[a11, a12, 0], [a12, a22, a23], [0, a23, a33]])
    e = np.array(
        [
            3 * (-0.5 * qb) / (Tm - Td) ** 2,
            3 * (-0.5 * qb / (Tm - Td) ** 2 - (qf + 0.5 * qb) / (Tc - Tm) ** 2),
            -3 * (qf + 0.5 * qb) / (Tc - Tm) ** 2,
        ]
    )
    c = np.linalg.solve(A, e)
    tha = plan_stage1(sc).tha
    np.testing.assert_allclose(tha.slopes(), c, rtol=1e-13)
    # Eq. (6) and eq. (3), local u on each interval.
    ts, ys = (Td, Tm, Tc), (qb, 0.5 * qb, -qf)
    for i in (1, 2):
        h, dy = ts[i] - ts[i - 1], ys[i] - ys[i - 1]
        a_i = c[i - 1] * h - dy
        b_i = -c[i] * h + dy
        tt = np.linspace(ts[i - 1], ts[i], 7)[1:-1]
        u = (tt - ts[i - 1]) / h
        literal = (1 - u) * ys[i - 1] + u * ys[i] + u * (1 - u) * (a_i * (1 - u) + b_i * u)
        np.testing.assert_allclose(tha(tt)[0], literal, rtol=1e-13, atol=1e-15)


def test_unit_spline_by_hand() -> None:
    """Knots (0, 1, 2), values (0, 1, 0), natural. Eq. (5): c1 = 0 by symmetry and
    2c0 + c1 = 3 → c0 = 1.5. Eq. (6): a1 = 0.5, b1 = 1 (a2 = 1, b2 = 0.5). Eq. (3) at u = ½:
    y = 0.5 + ¼(0.5·½ + 1·½) = 0.6875, y' = 1 + a1 + 2(b1 − 2a1)u − 3(b1 − a1)u² = 1.125,
    y'' = 2(b1 − 2a1) − 6(b1 − a1)u = −1.5; at t1 from the right y'' = 2(b2 − 2a2) = −3."""
    s = ThreeKnotSpline((0.0, 1.0, 2.0), (0.0, 1.0, 0.0))
    np.testing.assert_allclose(s.slopes(), [1.5, 0.0, -1.5], atol=1e-15)
    y, yd, ydd = s(np.array([0.5, 1.0, 1.5]))
    np.testing.assert_allclose(y, [0.6875, 1.0, 0.6875], atol=1e-15)
    np.testing.assert_allclose(yd, [1.125, 0.0, -1.125], atol=1e-15)
    np.testing.assert_allclose(ydd, [-1.5, -3.0, -1.5], atol=1e-14)


# ---------------------------------------------------------------------------------------------
# Rest-to-rest cubic, eqs. (8) and (11)


@settings(max_examples=40, deadline=None)
@given(t0=st.floats(-3, 3), T=st.floats(0.05, 5), y0=st.floats(-2, 2), y1=st.floats(-2, 2))
def test_rest_to_rest_cubic(t0, T, y0, y1) -> None:
    c = RestToRestCubic(t0, t0 + T, y0, y1)
    y, yd, ydd = c(np.array([t0, t0 + 0.5 * T, t0 + T]))
    scale = max(1.0, abs(y0), abs(y1))
    np.testing.assert_allclose(y, [y0, 0.5 * (y0 + y1), y1], atol=20 * EPS * scale)
    np.testing.assert_allclose(yd[[0, 2]], 0.0, atol=20 * EPS * scale / T)
    np.testing.assert_allclose(yd[1], 1.5 * (y1 - y0) / T, atol=20 * EPS * scale / T)
    np.testing.assert_allclose(
        ydd[[0, 2]], [6 * (y1 - y0) / T**2, -6 * (y1 - y0) / T**2], atol=50 * EPS * scale / T**2
    )
    # Finite differences: y'''= −12Δy/T³ is constant, y'''' = 0.
    h = 1e-4 * T
    t = np.linspace(t0 + 2 * h, t0 + T - 2 * h, 25)
    yp, ym, (yy, yyd, yydd) = c(t + h)[0], c(t - h)[0], c(t)
    tol1 = h**2 / 6 * 12 * abs(y1 - y0) / T**3 + 8 * EPS * scale / h
    np.testing.assert_allclose((yp - ym) / (2 * h), yyd, atol=2 * tol1)
    np.testing.assert_allclose((yp - 2 * yy + ym) / h**2, yydd, atol=32 * EPS * scale / h**2)


# ---------------------------------------------------------------------------------------------
# The stage plans


def test_stage1_window_eq4() -> None:
    """t0 = (k−1)T_c + T_d, t1 = (k−1)T_c + T_m, t2 = k·T_c."""
    np.testing.assert_allclose(stage1_window(Scenario()), (0.36, 1.08, 1.8), atol=1e-14)
    sc = scenario_from_dict({"gait": {"k": 3}})
    np.testing.assert_allclose(
        stage1_window(sc), (2 * 1.8 + 0.36, 2 * 1.8 + 1.08, 3 * 1.8), atol=1e-13
    )


def test_stage1_knot_values_eq4_eq7() -> None:
    """Eq. (7) shifted by −k·d (stance ankle at x = 0), eq. (4) foot angle."""
    sc = Scenario()
    b, g, p = sc.body, sc.gait, plan_stage1(sc)
    d, qb, qf = g.d, g.q_b, g.q_f
    xa = (
        -d + b.L0 * np.sin(qb) + b.l_af * (1 - np.cos(qb)),
        -d + g.L_ao,
        d - b.L0 * np.sin(qf) - b.l_ab * (1 - np.cos(qf)),
    )
    za = (b.l_af * np.sin(qb) + b.L0 * np.cos(qb), g.H_ao, b.L0 * np.cos(qf) + b.l_ab * np.sin(qf))
    knots = np.array(stage1_window(sc))
    np.testing.assert_allclose(p.xa(knots)[0], xa, atol=1e-15)
    np.testing.assert_allclose(p.za(knots)[0], za, atol=1e-15)
    np.testing.assert_allclose(p.tha(knots)[0], (qb, 0.5 * qb, -qf), atol=1e-15)
    assert p.tip == (d, 0.0)
    assert (p.t0, p.tf) == (knots[0], knots[2])


def test_stage1_toe_and_heel_on_the_ground_at_the_ends() -> None:
    """Eq. (7) puts the toe (start) and the heel (end) on the ground: ankle − L0·e(θ_a) ± foot
    length along the foot's forward direction (cos θ_a, −sin θ_a) lands at z = 0."""
    sc = Scenario()
    b, p = sc.body, plan_stage1(sc)
    t = np.array([p.t0, p.tf])
    xa, za, th = p.xa(t)[0], p.za(t)[0], p.tha(t)[0]
    sole = np.stack([xa - b.L0 * np.sin(th), za - b.L0 * np.cos(th)], axis=1)
    fwd = np.stack([np.cos(th), -np.sin(th)], axis=1)
    toe0 = sole[0] + b.l_af * fwd[0]
    heel1 = sole[1] - b.l_ab * fwd[1]
    np.testing.assert_allclose([toe0[1], heel1[1]], 0.0, atol=1e-15)
    np.testing.assert_allclose(toe0[0], -sc.gait.d + b.l_af, atol=1e-15)  # flat foot at −d
    np.testing.assert_allclose(heel1[0], sc.gait.d - b.l_ab, atol=1e-15)  # flat foot at +d


def test_stage1_lower_back_eq8_and_hip_eq10() -> None:
    sc = Scenario()
    b, p = sc.body, plan_stage1(sc)
    th4, th4d, _ = p.th4(np.array([p.t0, p.tf]))
    np.testing.assert_allclose(th4, [LEAN, 0.0], atol=1e-15)
    np.testing.assert_allclose(th4d, 0.0, atol=1e-15)
    t = np.linspace(p.t0, p.tf, 9)
    th_sa = p.theta_sa(t)[0]
    np.testing.assert_allclose(th_sa, LEAN - p.th4(t)[0], atol=1e-15)  # A5: C − θ4
    (x, _, _), (z, _, _) = p.hip(t)
    r = b.L1 + b.L2
    np.testing.assert_allclose(x, r * np.sin(th_sa), atol=1e-15)
    np.testing.assert_allclose(z, b.L0 + r * np.cos(th_sa), atol=1e-15)  # A6: about the ankle
    ground = plan_stage1(scenario_from_dict({"gait": {"hip_base": "ground"}}))
    np.testing.assert_allclose(ground.hip(t)[1][0], r * np.cos(th_sa), atol=1e-15)
    literal = plan_stage1(scenario_from_dict({"gait": {"hip_rule": "theta4-C"}}))
    np.testing.assert_allclose(literal.theta_sa(t)[0], p.th4(t)[0] - LEAN, atol=1e-15)


@pytest.mark.parametrize("ends", ["natural", "clamped"])
def test_stage1_plan_derivatives_match_finite_differences(ends: str) -> None:
    """Every (y, ẏ, ÿ) primitive of the stage-1 plan, hip arc included."""
    sc = scenario_from_dict({"gait": {"spline_ends": ends}})
    p = plan_stage1(sc)
    h = 1e-5
    t = fd_points(stage1_window(sc), h)
    prims = {
        "xa": p.xa,
        "za": p.za,
        "tha": p.tha,
        "th4": p.th4,
        "thsa": p.theta_sa,
        "hip_x": lambda t: p.hip(t)[0],
        "hip_z": lambda t: p.hip(t)[1],
    }
    for name, f in prims.items():
        y, yd, ydd = f(t)
        yp, ypd, _ = f(t + h)
        ym, ymd, _ = f(t - h)
        # Truncation error h²/6·|y'''| (resp. |y''''|), the higher derivatives estimated by
        # differences of ÿ with a coarser step; rounding 2ε|y|/h.
        H = 1e-3
        ddd = (f(t + H)[2] - f(t - H)[2]) / (2 * H)
        dddd = (f(t + H)[2] - 2 * ydd + f(t - H)[2]) / H**2
        tol1 = h**2 / 6 * (2 * np.abs(ddd).max() + 1) + 8 * EPS * max(1.0, np.abs(y).max()) / h
        tol2 = h**2 / 6 * (2 * np.abs(dddd).max() + 1) + 8 * EPS * max(1.0, np.abs(yd).max()) / h
        np.testing.assert_allclose((yp - ym) / (2 * h), yd, rtol=0, atol=tol1, err_msg=name)
        np.testing.assert_allclose((ypd - ymd) / (2 * h), ydd, rtol=0, atol=tol2, err_msg=name)


def test_stage2_plan_eq11_eq12() -> None:
    sc = Scenario()
    g, p = sc.gait, plan_stage2(sc)
    T = g.T_crutch
    s = np.array([0.0, 0.5 * T, T])
    assert (p.s0, p.sf) == (0.0, T)
    np.testing.assert_allclose(p.xc(s)[0], (g.d, 1.5 * g.d, 2 * g.d), atol=1e-15)
    np.testing.assert_allclose(p.zc(s)[0], (0.0, sc.body.L0, 0.0), atol=1e-15)  # A15: lift L0
    th4, th4d, _ = p.th4(s[[0, 2]])
    np.testing.assert_allclose(th4, (0.0, LEAN), atol=1e-15)
    np.testing.assert_allclose(th4d, 0.0, atol=1e-15)
    lifted = plan_stage2(scenario_from_dict({"gait": {"crutch_lift": 0.2}}))
    np.testing.assert_allclose(lifted.zc(s)[0][1], 0.2, atol=1e-15)
    # A18 / A4: with natural ends the path starts moving (q'(s0) ≠ 0), with clamped it rests.
    assert abs(p.xc(np.array([0.0]))[1][0]) > 0.1
    clamped = plan_stage2(scenario_from_dict({"gait": {"spline_ends": "clamped"}}))
    np.testing.assert_allclose(clamped.xc(np.array([0.0, T]))[1], 0.0, atol=1e-14)


def _dense_maximum(spline: ThreeKnotSpline, n: int = 400_001) -> tuple[float, float, float]:
    """Max of ``spline`` sampled on n points of [t0, t2], and the bound on how far the true
    maximum can lie above it: ½·max|y″|·(Δt/2)² (a cubic near its peak, Δt the spacing)."""
    t = np.linspace(spline.knots[0], spline.knots[2], n)
    y, _, ydd = spline(t)
    k = int(np.argmax(y))
    return float(t[k]), float(y[k]), 0.5 * float(np.abs(ydd).max()) * ((t[1] - t[0]) / 2) ** 2


def test_swing_ankle_apex_of_the_paper_is_above_the_knot() -> None:
    """A16: the z spline passes through H_ao = 0.16 m at T_m, but peaks at 0.16206 m,
    0.552 s after t0 (the issue's figures), which a dense sampling confirms."""
    plan = plan_stage1(Scenario())
    t, z = plan.ankle_apex()
    td, zd, gap = _dense_maximum(plan.za)
    assert zd <= z + 1e-15 and z - zd <= gap + 1e-15
    assert abs(t - td) <= (plan.tf - plan.t0) / 400_000
    assert abs(z - 0.16206) < 5e-6 and abs(t - plan.t0 - 0.552) < 5e-4
    assert plan.za(np.array([plan.za.knots[1]]))[0][0] == pytest.approx(0.16)
    assert abs(plan.za(np.array([t]))[1][0]) < 1e-12  # z' = 0 at the apex


@settings(max_examples=40, deadline=None)
@given(
    values=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    h=st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0)),
    ends=st.sampled_from(["natural", "clamped"]),
)
def test_spline_maximum_is_the_dense_maximum(values, h, ends) -> None:
    spline = ThreeKnotSpline((0.0, h[0], h[0] + h[1]), values, ends)
    _, y = spline.maximum()
    _, yd, gap = _dense_maximum(spline, 100_001)
    assert yd <= y + 1e-12 and y - yd <= gap + 1e-12
