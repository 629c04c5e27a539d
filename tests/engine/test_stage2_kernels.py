"""Stage 2's compiled kernels against the array versions they replace (MODEL.md N-J14): the
time law on the grid and its cubic Hermite interpolant (``affine._grid_law``, ``hermite``),
a constraint's rows on w0, their extremes and the binding rows (``constraints._on_w0``,
``exact._extrema``, ``bound_extrema``, ``_binding``),
the path's linear interpolation (``path.lerp``), a law's s̈, motion and efforts
(``solve._eq27``, ``_motion_terms``), the feet's two-pin split and friction ratios
(``feet.split``, ``friction_ratios``), the arch's wrench (``feet._wrench``) and the leg
torques' full path and front force's share (``feet.full_path``, ``_holding``), bit for bit on random
inputs with zeros, signed zeros and NaN; and the sizing's demand run's (issue 28): the sorted
search and the time law's resampling (``path.search``, ``affine._linspace``, ``_resample``),
its motion off the grid (``solve._demand_terms`` against ``path_at``, ``_sddot``,
``_motion_terms``) and the held legs' sin/cos (``kinematics.held_trig``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine import kinematics
from engine.feet import (
    FeetGeometry,
    FeetSplit,
    _holding,
    _two_pin,
    _wrench,
    feet_total,
    friction_ratios,
    full_path,
    split,
)
from engine.model import full_model
from engine.presets import PRESETS
from engine.stage2.affine import Affine, _grid_law, _hermite, _linspace, _resample, hermite
from engine.stage2.constraints import Bound, _on_w0, stacked_bounds
from engine.stage2.exact import _binding, _extrema, bound_extrema, row_extrema
from engine.stage2.path import Coefficients, Path, lerp, path_at, search
from engine.stage2.solve import _demand_terms, _eq27, _motion_terms, _sddot


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=float).tobytes()


def _grid(rng: np.random.Generator, k: int) -> np.ndarray:
    """An increasing grid of k points with a repeated point (a zero-length interval)."""
    x = np.cumsum(rng.uniform(0.0, 1.0, k))
    x[k // 2] = x[k // 2 - 1]
    return x


def _values(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    y = rng.normal(size=shape)
    y[rng.random(shape) < 0.1] = 0.0
    y[rng.random(shape) < 0.1] = -0.0
    y[rng.random(shape) < 0.02] = np.nan
    return y


def _samples(rng: np.random.Generator, x: np.ndarray, n: int) -> np.ndarray:
    """Points inside and just outside [x0, x_K], on the grid's points, a NaN and −0."""
    at = rng.uniform(x[0] - 0.1, x[-1] + 0.1, n)
    at[: x.size] = x[: min(x.size, n)]
    at[-1], at[-2] = np.nan, -0.0
    return at


def _hermite_by_arrays(x, y, dy, at):
    k = np.clip(np.searchsorted(x, at, side="right") - 1, 0, x.size - 2)
    x0, y0, d0 = x.take(k), y.take(k), dy.take(k)
    x1, y1, d1 = x.take(k + 1), y.take(k + 1), dy.take(k + 1)
    h = x1 - x0
    u = (at - x0) / h
    v = 1.0 - u
    return v * v * ((1.0 + 2.0 * u) * y0 + u * h * d0) + u * u * ((3.0 - 2.0 * u) * y1 - v * h * d1)


def _lerp_by_arrays(grid, s, *ys):
    k = np.clip(np.searchsorted(grid, s) - 1, 0, grid.size - 2)
    k1 = k + 1
    f = np.clip((s - grid[k]) / (grid[k1] - grid[k]), 0.0, 1.0)
    out = []
    for y in ys:
        lo = y.take(k, axis=0)
        fy = f.reshape(f.shape + (1,) * (y.ndim - 1))
        out.append(lo + fy * (y.take(k1, axis=0) - lo))
    return out


@pytest.mark.parametrize("seed", range(5))
def test_hermite_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = _grid(rng, int(rng.integers(3, 300)))
    x[0] = -0.0 if seed % 2 else 0.0
    y, dy = _values(rng, x.shape), _values(rng, x.shape)
    at = _samples(rng, x, int(rng.integers(3, 500)))
    with np.errstate(divide="ignore", invalid="ignore"):
        want = _hermite_by_arrays(x, y, dy, at)
        assert _bits(hermite(x, y, dy, at)) == _bits(want)
        k = np.searchsorted(x, at, side="right") - 1
        lo, hi = (-0.0, 0.5) if seed % 2 else (0.0, 0.0)  # ties at the ends, signed zeros
        clipped = _hermite(x, y, dy, at, k, 1, lo, hi)
        assert _bits(clipped) == _bits(np.clip(want, lo, hi))
        assert _bits(_hermite(x, y, dy, at, k, 2)) == _bits(np.sqrt(np.maximum(want, 0.0)))


@pytest.mark.parametrize("seed", range(5))
def test_lerp_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = _grid(rng, int(rng.integers(3, 300)))
    grid[0] = 0.0
    ys = (_values(rng, (grid.size, 3)), _values(rng, (grid.size,)), _values(rng, (grid.size, 2)))
    s = _samples(rng, grid, int(rng.integers(3, 500)))
    with np.errstate(divide="ignore", invalid="ignore"):
        want = _lerp_by_arrays(grid, s, *ys)
    got = lerp(grid, s, *ys)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape and _bits(g) == _bits(w)


def _split_by_arrays(geo: FeetGeometry, arch: np.ndarray) -> FeetSplit:
    """``feet.split`` as array operations (its closed form, then ``_two_pin``)."""
    tot = feet_total(geo, arch)
    (lo_r, _), (lo_f, _) = geo.ankle_moments
    Fx, Fz, M = arch.T
    M = M - lo_r - lo_f
    dx, dz = geo.delta
    mg = geo.m_f * geo.g

    def normals(H):
        Rfz = (dz * H - M) / dx
        return Fz - Rfz + geo.W_r, Rfz + mg

    ok = tot[:, 1] > 0
    rho = np.where(ok, tot[:, 0] / np.where(ok, tot[:, 1], 1.0), 0.0)
    H_eq = rho * ((dz * rho * mg - M) / (dx - dz * rho) + mg)
    rear_eq, front_eq = normals(H_eq)
    H = np.where(
        ok & (rear_eq > 0) & (front_eq > 0),
        H_eq,
        np.where(normals(0 * Fx)[1] <= 0, 0.0, np.where(normals(Fx)[0] <= 0, Fx, 0.5 * Fx)),
    )
    if lo_r == 0 and lo_f == 0:
        return _two_pin(geo, arch, H)
    return _two_pin(geo, arch, H, lo_r, lo_f)


@pytest.mark.parametrize("seed", range(6))
def test_split_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """Every branch of the thrust's choice (both feet pushing, the front or the rear pulling,
    the total pulling), passive ankles and a spring's fixed couples (one of them −0)."""
    rng = np.random.default_rng(seed)
    rear = np.array([0.0, rng.uniform(0.0, 0.1)])
    front = rear + [rng.uniform(0.1, 0.6), rng.uniform(-0.1, 0.1)]
    couples = ((0.0, 0.0), (0.0, 0.0)) if seed < 3 else ((3.0, 3.0), (-0.0, -0.0))
    if seed == 5:
        couples = ((-2.5, -2.5), (1.5, 1.5))
    geo = FeetGeometry(
        rear,
        front,
        front + [rng.uniform(-0.05, 0.15), -0.03],
        rng.uniform(0.5, 2.0),
        rng.uniform(0.0, 20.0),
        np.zeros(0, dtype=int),
        0.05,
        0.2,
        0.6,
        9.81,
        ankle_moments=couples,
    )
    k = 2000
    arch = rng.normal(size=(k, 3)) * [100.0, 400.0, 80.0] + [0.0, 200.0, 0.0]
    arch[::2, 0] *= 30.0  # large thrusts: a foot pulls under equal ratios, or both at H = Fx/2
    arch[rng.random((k, 3)) < 0.05] = 0.0
    arch[rng.random((k, 3)) < 0.05] = -0.0
    arch[rng.random((k, 3)) < 0.02] = np.nan
    arch[:5, 1] = -geo.m_f * geo.g - geo.W_r  # a total Fz of 0
    with np.errstate(divide="ignore", invalid="ignore"):
        want = _split_by_arrays(geo, arch)
        got = split(geo, arch)
    thrust = {"H = Fx/2": 0.5 * arch[:, 0], "H = Fx": arch[:, 0], "H = 0": 0.0}
    for name, h in thrust.items():  # every branch of the choice is taken
        assert np.equal(want.front_fx, h).any(), name
    for f in dataclasses.fields(FeetSplit):
        assert _bits(getattr(got, f.name)) == _bits(getattr(want, f.name)), f.name


@pytest.mark.parametrize("seed", range(5))
def test_grid_law_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """``time_law``'s w, √w, t(s) and dw/ds on the grid: w clipped at 0 (signed zeros, NaN),
    a zero A (0/0 and x/0)."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 3000))
    s = _grid(rng, k) if k > 2 else np.array([0.0, 1.0])
    alpha, beta = _values(rng, (k,)), _values(rng, (k,))
    A, B, C = (_values(rng, (k, 3))[:, 0] for _ in "ABC")  # columns, as Coefficients gives
    A[rng.random(k) < 0.05] = 0.0
    w0 = float(rng.uniform(0.0, 3.0)) if seed else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.maximum(alpha * w0 + beta, 0.0)
        r = np.sqrt(w)
        t = np.concatenate([[0.0], np.cumsum(2 * np.diff(s) / (r[1:] + r[:-1]))])
        want = (w, r, t, -2 * (B * w + C) / A)
        got = _grid_law(s, alpha, beta, w0, A, B, C)
    for name, g, x in zip(("w", "r", "t", "wp"), got, want, strict=True):
        assert _bits(g) == _bits(x), name


@pytest.mark.parametrize("seed", range(4))
def test_motion_terms_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """q̇, q̈ and eq. (25)'s efforts of a time law (``solve._motion_terms``)."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 400))
    dq, ddq, a, b, c = (_values(rng, (k, 3)) for _ in range(5))
    sdot, sddot = _values(rng, (k,)), _values(rng, (k,))
    w = sdot**2
    want = (
        dq * sdot[:, None],
        dq * sddot[:, None] + ddq * w[:, None],
        a * sddot[:, None] + b * w[:, None] + c,
    )
    got = _motion_terms(dq, ddq, a, b, c, sdot, sddot)
    for name, g, x in zip(("qd", "qdd", "tau"), got, want, strict=True):
        assert g.flags.c_contiguous and _bits(g) == _bits(x), name


@pytest.mark.parametrize("seed", range(4))
def test_friction_ratios_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """The feet's larger |Fx|/Fz per sample (``feet.friction_ratios``): a foot that pulls or
    carries nothing (Fz ≤ 0, ±0), NaN forces, ties."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 500))
    fx, fz = _values(rng, (4, k)), _values(rng, (4, k))
    fz[1] = np.abs(fz[1])
    fx[2, ::3], fz[2, ::3] = fx[0, ::3], fz[0, ::3]  # equal ratios
    sp = FeetSplit(np.zeros((k, 3)), fx[0], fz[0], fx[1], fx[2], fz[2], fx[3])
    out = []
    for x, z in ((sp.rear_fx, sp.rear_fz), (sp.front_fx, sp.front_fz)):
        out.append(np.where(z > 0, np.abs(x) / np.where(z > 0, z, 1.0), np.inf))
    assert _bits(friction_ratios(sp)) == _bits(np.maximum(*out))


def _on_w0_by_arrays(F, g, P, Q):
    out = []
    for Fi, gi in zip(F, g, strict=True):
        (js,) = np.nonzero(Fi)
        Pi, Qi = Fi[js[0]] * P[:, js[0]], Fi[js[0]] * Q[:, js[0]]
        for j in js[1:]:
            Pi, Qi = Pi + Fi[j] * P[:, j], Qi + Fi[j] * Q[:, j]
        out.append((Pi, gi - Qi))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_on_w0_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """A constraint's rows as bounds on w0 (``constraints._on_w0``): rows of one or several
    nonzero entries, ±1 and general ones."""
    rng = np.random.default_rng(seed)
    k, m = int(rng.integers(1, 600)), 3
    F = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.5, -2.0], [0.3, 0.0, 1.0]])
    g = _values(rng, (4,))
    P, Q = _values(rng, (k, m)), _values(rng, (k, m))
    Pw, Rw = _on_w0(F, g, P, Q)
    for i, (p, r) in enumerate(_on_w0_by_arrays(F, g, P, Q)):
        assert _bits(Pw[i]) == _bits(p) and _bits(Rw[i]) == _bits(r), i


@pytest.mark.parametrize("seed", range(3))
def test_eq27_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """ṡ² and eq. (27)'s s̈ along a time law (``solve._eq27``), A = 0 included."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 400))
    A, B, C = (_values(rng, (k, 3))[:, 0] for _ in "ABC")
    A[rng.random(k) < 0.05] = 0.0
    sdot = _values(rng, (k,))
    w = sdot**2
    with np.errstate(divide="ignore", invalid="ignore"):
        want = -(B * w + C) / A
    got_w, got = _eq27(A, B, C, sdot)
    assert _bits(got_w) == _bits(w) and _bits(got) == _bits(want)


@pytest.mark.parametrize("seed", range(5))
def test_row_extrema_kernel_is_the_array_version(seed: int) -> None:
    """One row's reductions (``exact._extrema``) against the array version on the stacked row
    (0·w0 ≤ 0 before ``start``): numpy's argmin of R/P where P > 0 (∞ elsewhere), argmax where
    P < 0 (−∞ elsewhere), the first P = 0, R < 0, with ±∞, NaN and signed zeros in P and R."""
    rng = np.random.default_rng(seed)
    for _ in range(60):
        k = int(rng.integers(1, 80))
        P, R = _values(rng, (k,)), _values(rng, (k,))
        P[rng.random(k) < 0.05], R[rng.random(k) < 0.05] = np.inf, -np.inf
        if rng.random() < 0.3:
            P[np.isnan(P)], R[np.isnan(R)] = 1.0, 2.0  # no NaN: the plain extremes
        start = int(rng.integers(0, k))
        Ps, Rs = P.copy(), R.copy()
        Ps[:start], Rs[:start] = 0.0, 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            v = Rs / Ps
        up, low = np.where(Ps > 0, v, np.inf), np.where(Ps < 0, v, -np.inf)
        fails = (Ps == 0) & (Rs < 0)
        j, i = int(np.argmin(up)), int(np.argmax(low))
        want = (up[j], j, low[i], i, int(np.argmax(fails)) if fails.any() else -1)
        got = _extrema(P, R, start)
        assert np.array(got[::2]).tobytes() == np.array(want[::2]).tobytes()
        assert got[1::2] == want[1::2]


@pytest.mark.parametrize("seed", range(5))
def test_binding_rows_kernel_is_the_array_version(seed: int) -> None:
    """The interval's binding rows (``exact._binding``) against numpy's argmax of the failing
    rows (−1 without one), argmin of the upper and argmax of the lower bounds, with ties, ±∞,
    NaN and signed zeros."""
    rng = np.random.default_rng(seed)
    for _ in range(60):
        b = int(rng.integers(1, 12))
        ub, lb = np.round(_values(rng, (2, b)), 1)
        ub[rng.random(b) < 0.2], lb[rng.random(b) < 0.2] = np.inf, -np.inf
        fail_k = np.where(rng.random(b) < 0.2, rng.integers(0, 9, b), -1)
        failing = fail_k >= 0
        want = (int(np.argmax(failing)) if failing.any() else -1, np.argmin(ub), np.argmax(lb))
        assert _binding(ub, lb, fail_k) == want


@pytest.mark.parametrize("seed", range(5))
def test_bound_extrema_are_the_stacked_rows_extrema(seed: int) -> None:
    """``exact.bound_extrema`` (each bound from its ``start``, unstacked) against
    ``row_extrema`` of ``stacked_bounds``: every field, a failing row's shortfall, rows that
    are ∓∞ everywhere, NaN, and no bounds at all."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 500))
    bounds = []
    for i in range(int(rng.integers(0, 7))):
        P, R = _values(rng, (k,)), _values(rng, (k,))
        if i == 1:
            P[:] = np.abs(P) * -1.0  # lower bounds only: no upper bound (∞)
        if i == 2:
            P[rng.random(k) < 0.3], R[rng.random(k) < 0.3] = 0.0, -1.0  # fails for every w0
        start = int(rng.integers(0, 3)) if i else 0
        bounds.append(Bound(f"row {i}", "code", P, R, start))
    got = bound_extrema(bounds)
    with np.errstate(divide="ignore", invalid="ignore"):
        want = row_extrema(*stacked_bounds(bounds, k))
    for f in ("ub", "ub_k", "lb", "lb_k", "fail_k"):
        g, w = getattr(got, f), getattr(want, f)
        assert g.dtype == w.dtype and g.tobytes() == w.tobytes(), f
    assert np.asarray(got.shortfall, float).tobytes() == np.asarray(want.shortfall, float).tobytes()


@pytest.mark.parametrize("seed", range(3))
def test_full_path_and_front_force_kernels_are_the_array_versions_bit_for_bit(seed: int) -> None:
    """The frozen legs' full q, q′, q″ (``feet.full_path``) and the leg torques' front force
    through the ankle's Jacobian and its couple about the ankle (``feet._holding``)."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 300))
    legs, q, dq, ddq = _values(rng, (9,)), *(_values(rng, (k, 3)) for _ in range(3))
    want = [np.tile(legs, (k, 1)), np.zeros((k, 9)), np.zeros((k, 9))]
    for o, x in zip(want, (q, dq, ddq), strict=True):
        o[:, 3:6] = x
    for g, w in zip(full_path(legs, q, dq, ddq), want, strict=True):
        assert _bits(g) == _bits(w)
    cop, fx, fz = _values(rng, (3, k))
    front = _values(rng, (2,))
    h, J, foot_dir = _values(rng, (k, 9)), _values(rng, (k, 1, 2, 9))[:, 0], _values(rng, (9,))
    c = np.column_stack([cop, np.zeros_like(cop)]) - front
    moment = c[:, 1] * fx - c[:, 0] * fz
    want = h - np.einsum("kci,kc->ki", J, np.column_stack([fx, fz])) - moment[:, None] * foot_dir
    assert _bits(_holding(h, J, fx, fz, cop, *front, foot_dir)) == _bits(want)


@pytest.mark.parametrize("seed", range(3))
def test_arch_wrench_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """The arch's wrench about O from its terms (``feet._wrench``), without and with the
    weights, as the array version formed and added them."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 300))
    Fx, Fz, M, turn, arm = _values(rng, (5, k))
    bx, bz, m, held_mass, held_mx, g = (*_values(rng, (2,)), 3.5, 0.7, -0.0 if seed else 0.2, 9.81)
    c = np.array([bx, bz, (m + held_mass) * g, g, bx * m, held_mx])
    wrench = np.column_stack([Fx, Fz, M + bz * Fx - bx * Fz + turn])
    grav = np.zeros((k, 3))
    grav[:, 1] = (m + held_mass) * g
    grav[:, 2] = -g * (arm + bx * m + held_mx)
    assert _bits(_wrench(Fx, Fz, M, turn, arm, c, False)) == _bits(wrench)
    assert _bits(_wrench(Fx, Fz, M, turn, arm, c, True)) == _bits(wrench + grav)


@pytest.mark.parametrize("seed", range(6))
def test_search_is_numpys_searchsorted(seed: int) -> None:
    """Both sides on a sorted grid with repeats, NaN at its end (seeds 1, 3, 5), keys on the
    grid's points, outside it, ±0 and NaN."""
    rng = np.random.default_rng(seed)
    a = _grid(rng, int(rng.integers(1, 300)))
    if seed % 2:
        a[-1] = np.nan
    v = rng.uniform(-1.0, a[np.isfinite(a)][-1] + 1.0, int(rng.integers(1, 400)))
    v[: min(a.size, v.size)] = a[: min(a.size, v.size)]
    v[-1], v[0] = np.nan, -0.0
    for side in ("left", "right"):
        got = search(a, v, side == "right")
        assert got.dtype == np.int64
        assert (got == np.searchsorted(a, v, side=side)).all(), side


@pytest.mark.parametrize("stop", [0.0, -0.0, 5e-324, 0.183, 1.0 / 3.0, 12.5, np.inf, np.nan])
def test_linspace_is_numpys(stop: float) -> None:
    for n in (2, 3, 20, 184, 1001):
        with np.errstate(invalid="ignore"):
            assert _bits(_linspace(stop, n)) == _bits(np.linspace(0.0, stop, n)), n


@pytest.mark.parametrize("seed", range(4))
def test_resample_is_the_time_laws_steps(seed: int) -> None:
    """The samples of a grid law: a linspace of the times, s(t) clipped to the path and
    ṡ = √max(w, 0), each by its Hermite interpolant on the intervals numpy's search gives."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(3, 2001))
    s = _grid(rng, k)
    r, w, wp = rng.uniform(0.0, 2.0, k), rng.normal(size=k), rng.normal(size=k)
    w[rng.random(k) < 0.1] = 0.0
    t_grid = np.concatenate([[0.0], np.cumsum(rng.uniform(0.0, 1e-3, k - 1))])
    n = int(rng.integers(20, 400))
    t = np.linspace(0.0, t_grid[-1], n)
    with np.errstate(divide="ignore", invalid="ignore"):
        at = _hermite(t_grid, s, r, t, np.searchsorted(t_grid, t, side="right") - 1, 1, s[0], s[-1])
        sdot = _hermite(s, w, wp, at, np.searchsorted(s, at, side="right") - 1, 2)
        got = _resample(t_grid, s, r, w, wp, n)
    for name, g, x in zip(("t", "s", "sdot"), got, (t, at, sdot), strict=True):
        assert _bits(g) == _bits(x), name


@pytest.mark.parametrize(("seed", "spring"), [(0, False), (1, True), (2, False), (3, True)])
def test_demand_terms_are_path_at_eq27_and_the_motion(seed: int, spring: bool) -> None:
    """q, q̇, q̈, the efforts and the applied torque (a spring's, or 0) at the samples: those
    of ``path_at``, ``_sddot`` and ``_motion_terms`` on the same grid, bit for bit."""
    rng = np.random.default_rng(seed)
    g = int(rng.integers(3, 2001))
    grid = _grid(rng, g)
    q, dq, ddq, a, b, c = (rng.normal(size=(g, 3)) for _ in range(6))
    a[rng.random(g) < 0.05, 0] = 0.0  # A = 0: x/0 as numpy's
    applied = rng.normal(size=g) if spring else None
    path, co = Path(grid, q, dq, ddq), Coefficients(grid, a, b, c, applied)
    s = rng.uniform(grid[0] - 0.1, grid[-1] + 0.1, int(rng.integers(20, 400)))
    s[: min(g, s.size)] = grid[: min(g, s.size)]
    sdot = rng.uniform(0.0, 2.0, s.size)
    aff = Affine(np.ones(g), np.zeros(g), np.zeros((g, 2)), np.zeros((g, 2)), co=co)
    with np.errstate(divide="ignore", invalid="ignore"):
        p, pc = path_at(path, co, s)
        sddot = _sddot(pc, s, sdot, aff)
        want = (p.q, *_motion_terms(p.dq, p.ddq, pc.a, pc.b, pc.c, sdot, sddot), pc.tau4_applied)
        held = np.zeros((0, 1)) if applied is None else applied.reshape(-1, 1)
        got = _demand_terms(grid, q, dq, ddq, a, b, c, held, s, sdot)
    for name, x, y in zip(("q", "qd", "qdd", "tau", "tau4"), got, want, strict=True):
        assert x.shape == y.shape and _bits(x) == _bits(y), name


@pytest.mark.parametrize("seed", range(4))
def test_held_trig_is_direction_trig(seed: int) -> None:
    """The full model with the legs held (the same leg angles at every sample) and θ4, θ5, d6
    moving: the same sin, cos bits, C-ordered, as ``direction_trig``'s; with the legs moving
    too (seed 3) every direction is evaluated at every sample."""
    full = full_model(PRESETS["paper"]())
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400)) if seed else 0  # no samples too
    q = np.tile(rng.uniform(-1.0, 1.0, 9), (n, 1))
    q[:, 3:6] = rng.uniform(-1.0, 1.0, (n, 3))
    if seed == 3:
        q[:, 0] = rng.uniform(-1.0, 1.0, n)
    want = kinematics.direction_trig(full, q)
    got = kinematics.held_trig(full, q, (3, 4, 5))
    for x, y in zip(got, want, strict=True):
        assert x.flags.c_contiguous and _bits(x) == _bits(y)
    held, turned = full.memo[("held", (3, 4, 5))]  # the legs' directions, the upper body's
    assert held.tolist() == [0, 1, 2, 5, 6, 7, 8] and turned.tolist() == [3, 4]
