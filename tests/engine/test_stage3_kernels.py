"""Stage 3's compiled kernels (and the two-link inverse kinematics stage 1 shares) against the
array versions they replace (MODEL.md N-J14): a sub-phase's hip − ankle vector and its joint
columns (``stage3._leg_gap``, ``_columns_into``), the constraint Jacobian with its flat foot's
row (``stage3._rows``: ``_with_flat_row``), the conditions (``stage3._conditions``, its rows
formed once by ``_condition_rows``), the two-link inverse kinematics after its transcendental
functions (``ik._cosine_law``, ``_knee_terms``, ``_shank_terms``), the split x0 + z·n of the
inverse dynamics (``redundancy.actuated_split``: ``_passive_system``, ``_split_into``), the
conditions on a line per segment (``redundancy.Conditions.along``: ``_take_rows``,
``_put_rows``), the admissible interval's roots (``redundancy.interval``: ``_roots``), the
max–min's rising and falling rows (``redundancy.maximin``: ``_best_pairs``) and the
smoothing's window means (``redundancy.moving_average``: ``_window_means``), bit for bit on
random inputs with zeros, signed zeros and NaN (a NaN's sign left out where LLVM leaves it
unspecified: ``_same_but_nan_signs``). Exact equality is the right test here only because each
kernel replays its array version's arithmetic in the same order (squares as products, sums
from 0 in the same order, no fused multiply-add) or copies what it copied, with numpy's own
sin, cos, arccos, arctan2, powers, products, solves and reductions."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit

from engine.ik import _cosine_law, _knee_terms, _shank_terms, polar
from engine.params import Scenario
from engine.redundancy import (
    Conditions,
    _best_pairs,
    actuated_split,
    interval,
    maximin,
    moving_average,
)
from engine.stage3 import (
    ACTUATED3,
    ACTUATOR_NAMES3,
    MOMENT,
    _columns_into,
    _conditions,
    _leg_gap,
)

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=float).tobytes()


def _values(rng: np.random.Generator, shape: tuple[int, ...], nan: bool = True) -> np.ndarray:
    y = rng.normal(size=shape)
    y[rng.random(shape) < 0.1] = 0.0
    y[rng.random(shape) < 0.1] = -0.0
    if nan:
        y[rng.random(shape) < 0.02] = np.nan
    return y


def _triple(rng: np.random.Generator, n: int) -> Triple:
    return tuple(_values(rng, (n,)) for _ in range(3))  # type: ignore[return-value]


def _same_but_nan_signs(got: np.ndarray, want: np.ndarray) -> None:
    """Every bit of every number, NaN in the same places; a NaN's sign is not compared: LLVM
    leaves it unspecified (it commutes x + y and x·y, folds −x / y), numpy keeps its operands'
    order, and sums in numpy kept them in the array version. Neither kernel sees a NaN in an
    analysis: the plans are finite and ``two_link``'s reach check keeps ℓ > 0 and sin θ > 0."""
    nan = np.isnan(want)
    assert (np.isnan(got) == nan).all()
    assert _bits(got[~nan]) == _bits(want[~nan])


# The array versions (the code the kernels replaced).


def _add(*xs: Triple) -> Triple:
    return tuple(sum(x[i] for x in xs) for i in range(3))  # type: ignore[return-value]


def _neg(x: Triple) -> Triple:
    return -x[0], -x[1], -x[2]


def _const(value: float, n: int) -> Triple:
    return np.full(n, float(value)), np.zeros(n), np.zeros(n)


def _fixed(p: np.ndarray, n: int) -> Triple:
    return np.broadcast_to(p, (n, 2)), np.zeros((n, 2)), np.zeros((n, 2))


@njit
def _arm_terms(length, s, c, pd, pdd, r, rd, rdd) -> None:
    """The kernel ``stage3._arm`` was before it joined ``_gap_terms`` (its array version)."""
    for i in range(s.size):
        lw, w2 = length * pd[i], pd[i] * pd[i]
        r[i, 0], r[i, 1] = length * s[i], length * c[i]
        rd[i, 0], rd[i, 1] = lw * c[i], lw * -s[i]
        rdd[i, 0] = length * (pdd[i] * c[i] - w2 * s[i])
        rdd[i, 1] = length * (pdd[i] * -s[i] - w2 * c[i])


def _arm(length: float, phi: Triple) -> Triple:
    p, pd, pdd = phi
    out = tuple(np.empty((p.size, 2)) for _ in range(3))
    _arm_terms(float(length), np.sin(p), np.cos(p), pd, pdd, *out)
    return out  # type: ignore[return-value]


def _gap_by_arrays(base, planned, foot_base, arms, psi, shift) -> Triple:
    (sh, kn), n = planned, psi[0].size
    hip = _add(_fixed(base, n), _arm(1.2, sh), _arm(0.7, _add(sh, _neg(kn))))
    ankle = _add(
        _fixed(foot_base, n), _arm(arms[0], _add(psi, _const(shift, n))), _arm(arms[1], psi)
    )
    return _add(hip, _neg(ankle))


@pytest.mark.parametrize("seed", range(5))
def test_leg_gap_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 300))
    planned = (_triple(rng, n), _triple(rng, n))
    psi = _triple(rng, n)
    base, foot_base = _values(rng, (2,), nan=False), np.array([0.15, -0.0])
    shift = (np.pi / 2, -np.pi / 2)[seed % 2]
    body = SimpleNamespace(L1=1.2, L2=0.7)  # the two lengths ``_leg_gap`` reads
    got = _leg_gap(base, planned, foot_base, (0.05, 0.1), psi, shift, body)
    want = _gap_by_arrays(base, planned, foot_base, (0.05, 0.1), psi, shift)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape
        _same_but_nan_signs(g, w)


def _columns_by_arrays(left, right, psi, pelvis, th4, rear: bool) -> Triple:
    (shank_l, knee_l), (shank_r, knee_r) = left, right
    n = psi[0].size
    thigh_l, thigh_r = _add(shank_l, _neg(knee_l)), _add(shank_r, _neg(knee_r))
    zero = _const(0.0, n)
    cols = [
        _add(shank_l, _neg(psi)) if rear else shank_l,
        knee_l,
        _add(thigh_l, _neg(pelvis)),
        th4,
        zero,
        zero,
        _add(thigh_r, _neg(pelvis)),
        knee_r,
        shank_r if rear else _add(shank_r, _neg(psi)),
        psi if rear else zero,
    ]
    return tuple(np.stack([c[i] for c in cols], axis=1) for i in range(3))  # type: ignore


@pytest.mark.parametrize("seed", range(6))
def test_columns_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, row = int(rng.integers(0, 300)), int(rng.integers(0, 5))
    left, right = (_triple(rng, n), _triple(rng, n)), (_triple(rng, n), _triple(rng, n))
    psi, pelvis, th4 = _triple(rng, n), _triple(rng, n), _triple(rng, n)
    rear = bool(seed % 2)
    want = _columns_by_arrays(left, right, psi, pelvis, th4, rear)
    for i in range(3):
        out = np.full((row + n, 10), 7.0)
        sides = [(leg[0][i], leg[1][i]) for leg in (left, right)]
        _columns_into(row, *sides, psi[i], pelvis[i], th4[i], rear, out)
        assert _bits(out[row:]) == _bits(want[i]) and (out[:row] == 7.0).all()


def _row(*terms: tuple[int, float]) -> np.ndarray:
    v = np.zeros(11)
    for k, c in terms:
        v[k] += c
    return v


def _conditions_by_arrays(sc, phase, r0):
    """``stage3._conditions`` before its rows were formed once (main's version)."""
    N = phase.size
    fr, b = sc.friction, sc.body
    sole = b.l_af + b.l_ab
    zero = np.zeros(N)
    soft = []
    for name, (ix, iz), mu in (("crutch", (6, 7), fr.mu_crutch), ("front", (8, 9), fr.mu_foot)):
        soft.append((f"{name}_normal", _row((iz, 1.0)), zero))
        for s in (1.0, -1.0):
            soft.append((f"{name}_friction", _row((iz, mu), (ix, -s)), zero))
    rx, rz = -_row((6, 1.0), (8, 1.0)), -_row((7, 1.0), (9, 1.0))
    soft.append(("rear_normal", rz, r0[:, 1]))
    for s in (1.0, -1.0):
        soft.append(
            ("rear_friction", fr.mu_foot * rz - s * rx, fr.mu_foot * r0[:, 1] - s * r0[:, 0])
        )
    m = _row((10, 1.0))
    soft.append(("cop_on_sole", np.stack([m, -m]) / sole, zero))
    G = np.stack([sole * rz - m, sole * _row((9, 1.0)) + m]) / sole
    soft.append(("cop_on_sole", G, np.where(phase == 0, r0[:, 1], 0.0)))
    limits = {2: sc.bounds.tau5_max, 3: sc.bounds.f6_max}
    if sc.bounds.leg_torque_max is not None:
        limits.update(dict.fromkeys((0, 1, 4, 5), sc.bounds.leg_torque_max))
    hard = [
        (ACTUATOR_NAMES3[i], _row((i, -s)), np.full(N, lim))
        for i, lim in limits.items()
        for s in (1.0, -1.0)
    ]

    def pack(items):
        G = np.stack([np.broadcast_to(Gi, (2, 11)) for _, Gi, _ in items], axis=1)
        g = np.stack([gi for _, _, gi in items], axis=1)
        return G, g, tuple(nm for nm, _, _ in items)

    return pack(soft), pack(hard)


@pytest.mark.parametrize("legs", [None, 80.0])
def test_conditions_are_the_array_version_bit_for_bit(legs: float | None) -> None:
    """The rows formed once (``_condition_rows``, read-only, shared) and g per analysis."""
    sc = Scenario()
    sc = dataclasses.replace(sc, bounds=dataclasses.replace(sc.bounds, leg_torque_max=legs))
    rng = np.random.default_rng(7)
    phase = (np.arange(301) > 150).astype(int)
    r0 = _values(rng, (301, 2))
    got = _conditions(sc, phase, r0)
    for g, (G, gg, names) in zip(got, _conditions_by_arrays(sc, phase, r0), strict=True):
        assert g.names == names and (g.segment == phase).all()
        assert _bits(g.G) == _bits(G) and _bits(g.g) == _bits(gg) and not g.G.flags.writeable
    assert _conditions(sc, phase, r0)[0].G is got[0].G


def _two_link_by_arrays(ell, elld, elldd, beta, betad, betadd, l1, l2):
    """``ik.two_link`` after ``polar`` and its reach check, as array operations."""
    u = (ell**2 - l1**2 - l2**2) / (2 * l1 * l2)
    ud = ell * elld / (l1 * l2)
    udd = (elld**2 + ell * elldd) / (l1 * l2)
    th = np.arccos(u)
    s, c = np.sin(th), np.cos(th)
    thd = -ud / s
    thdd = -(udd + c * thd**2) / s
    gam = np.arctan2(l2 * s, l1 + l2 * c)
    g1 = l2 * (l1 * c + l2) / ell**2
    g2 = l1 * l2 * s * (l2**2 - l1**2) / ell**4
    phi = beta + gam
    phid = betad + g1 * thd
    phidd = betadd + g1 * thdd + g2 * thd**2
    return (u, ud, udd), (phi, phid, phidd), (th, thd, thdd)


@pytest.mark.parametrize("seed", range(6))
def test_two_link_kernels_are_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    l1, l2 = 0.43 + 0.1 * seed, 0.45
    ell = rng.uniform(0.0, 1.0, n) * (l1 + l2)
    ell[rng.random(n) < 0.1] = 0.0
    ell[rng.random(n) < 0.1] = -0.0
    ell[rng.random(n) < 0.02] = np.nan
    elld, elldd, beta, betad, betadd = (_values(rng, (n,)) for _ in range(5))
    with np.errstate(all="ignore"):
        (wu, wud, wudd), want_phi, want_th = _two_link_by_arrays(
            ell, elld, elldd, beta, betad, betadd, l1, l2
        )
        u, ud, udd = (np.empty(n) for _ in range(3))
        _cosine_law(ell, elld, elldd, l1**2, l2**2, 2 * l1 * l2, l1 * l2, u, ud, udd)
        for g, w in ((u, wu), (ud, wud), (udd, wudd)):
            _same_but_nan_signs(g, w)
        th = np.arccos(u)
        s, c = np.sin(th), np.cos(th)
        thd, thdd, y, x, g1, g2 = (np.empty(n) for _ in range(6))
        _knee_terms(ud, udd, s, c, ell, ell**4, l1, l2, l2**2 - l1**2, thd, thdd, y, x, g1, g2)
        phi, phid, phidd = (np.empty(n) for _ in range(3))
        _shank_terms(beta, betad, betadd, np.arctan2(y, x), thd, thdd, g1, g2, phi, phid, phidd)
    for g, w in zip((phi, phid, phidd, th, thd, thdd), (*want_phi, *want_th), strict=True):
        _same_but_nan_signs(g, w)


def test_two_link_on_a_reachable_arc_is_the_array_version() -> None:
    """The whole of ``two_link`` (its polar form first) on a smooth reachable motion."""
    from engine.ik import two_link

    t = np.linspace(0.0, 1.0, 201)
    p = np.stack([0.2 * np.sin(t), 0.7 + 0.1 * t], axis=1)
    pd = np.stack([0.2 * np.cos(t), np.full_like(t, 0.1)], axis=1)
    pdd = np.stack([-0.2 * np.sin(t), np.zeros_like(t)], axis=1)
    (phi, phid, phidd), (th, thd, thdd) = two_link(p, pd, pdd, 0.43, 0.45, t=t, target="test")
    (ell, elld, elldd), (beta, betad, betadd) = polar(p, pd, pdd)
    _, want_phi, want_th = _two_link_by_arrays(ell, elld, elldd, beta, betad, betadd, 0.43, 0.45)
    for g, w in zip((phi, phid, phidd, th, thd, thdd), (*want_phi, *want_th), strict=True):
        assert _bits(g) == _bits(w)


def _split_by_arrays(h, J, actuated, free):
    """``actuated_split`` as array operations (the version before its kernels)."""
    N, c, r = J.shape
    na = len(actuated)
    passive = [i for i in range(r) if i not in actuated]
    others = [k for k in range(c) if k != free]
    Jp = J[:, :, passive].transpose(0, 2, 1)
    rhs = np.stack([h[:, passive], -Jp[:, :, free]], axis=2)
    sol = rhs / Jp[:, :, others] if len(others) == 1 else np.linalg.solve(Jp[:, :, others], rhs)
    lam = np.zeros((N, c, 2))
    lam[:, others] = sol
    lam[:, free, 1] = 1.0
    Ja = J[:, :, list(actuated)]
    tau = np.stack([h[:, list(actuated)], np.zeros((N, na))], axis=2)
    tau -= sum(Ja[:, k, :, None] * lam[:, k, None, :] for k in range(c))
    x = np.concatenate([tau, lam], axis=1)
    return x[:, :, 0], x[:, :, 1]


@pytest.mark.parametrize("seed", range(6))
def test_actuated_split_kernels_are_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    N = int(rng.integers(1, 200))
    if seed % 2:  # stage 3: ten rows, five multipliers, the moment free
        r, c, actuated, free = 10, 5, ACTUATED3, MOMENT - 6
    else:  # stage 1 with one extra motor: one passive row, two multipliers
        r, c, actuated, free = 9, 2, (1, 2, 3, 4, 5, 6, 7, 8), 1
    J, h = _values(rng, (N, c, r), nan=False), _values(rng, (N, r))
    passive = [i for i in range(r) if i not in actuated]
    for i, k in zip(passive, [k for k in range(c) if k != free], strict=True):
        J[:, k, i] += 3.0  # a well-conditioned passive system
    with np.errstate(all="ignore"):
        want = _split_by_arrays(h, J, actuated, free)
        got = actuated_split(h, J, actuated, free)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape and g.strides == w.strides and _bits(g) == _bits(w)


def _interval_by_arrays(a, b, tol=0.0):
    root = -(a + tol) / b
    lo = np.where(b > 0, root, -np.inf).max(axis=1, initial=-np.inf)
    hi = np.where(b < 0, root, np.inf).min(axis=1, initial=np.inf)
    flat_bad = ((b == 0) & (a < -tol)).any(axis=1)
    return np.where(flat_bad, np.inf, lo), np.where(flat_bad, -np.inf, hi)


@pytest.mark.parametrize("seed", range(6))
def test_interval_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 300)), int(rng.integers(0, 12)))
    a, b = _values(rng, shape), _values(rng, shape)
    b[rng.random(shape) < 0.1] = np.inf
    tol = (0.0, -0.0, 1e-9)[seed % 3]
    with np.errstate(all="ignore"):
        want = _interval_by_arrays(a, b, tol)
    got = interval(a, b, tol)
    for g, w in zip(got, want, strict=True):
        assert _bits(g) == _bits(w)


def _moving_average_by_arrays(z, width, segments):
    half = width // 2
    out = np.empty_like(z)
    edges = np.flatnonzero(np.diff(segments)) + 1
    for s, e in zip(np.r_[0, edges], np.r_[edges, z.size], strict=True):
        c = np.concatenate([[0.0], np.cumsum(z[s:e])])
        k = np.arange(e - s)
        lo, hi = np.maximum(k - half, 0), np.minimum(k + half + 1, e - s)
        out[s:e] = (c[hi] - c[lo]) / (hi - lo)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_moving_average_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    z = _values(rng, (n,), nan=seed % 2 == 1)
    segments = np.cumsum(rng.random(n) < 0.02) % 3  # runs, some of one sample, labels reused
    width = (3, 21, 1001)[seed % 3]
    got = moving_average(z, width, segments)
    assert _bits(got) == _bits(_moving_average_by_arrays(z, width, segments))


def _maximin_by_arrays(a, b, lo, hi):
    """``redundancy.maximin`` with the rows' rising and falling flags by numpy (main's)."""
    rise, fall = b > 0, b < 0
    v_min, z_pair = _best_pairs(np.ascontiguousarray(a, float), np.ascontiguousarray(b, float))[:2]
    best = np.where(np.isfinite(v_min), z_pair, np.where(rise.any(axis=1), hi, lo))
    best = np.where(rise.any(axis=1) | fall.any(axis=1), best, 0.0)
    best = np.clip(best, lo, hi)
    best = np.where(np.isfinite(best), best, np.clip(0.0, lo, hi))
    best = np.where(np.isfinite(best), best, 0.0)
    return best, (a + b * best[:, None]).min(axis=1)


@pytest.mark.parametrize("seed", range(6))
def test_maximin_flags_are_the_array_version_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 300)), int(rng.integers(0, 12)))
    a, b = _values(rng, shape), _values(rng, shape)
    b[rng.random(shape) < 0.2] = 0.0  # rows with no rising or no falling margin
    lo, hi = -np.abs(_values(rng, shape[:1])), np.abs(_values(rng, shape[:1]))
    lo[rng.random(shape[0]) < 0.1] = -np.inf
    with np.errstate(all="ignore"):
        want = _maximin_by_arrays(a, b, lo, hi)
        got = maximin(a, b, lo, hi)
    for g, w in zip(got, want, strict=True):
        assert _bits(g) == _bits(w)


def _along_by_arrays(c: Conditions, x0, n, samples=slice(None)):
    seg = c.segment[samples]
    a, b = np.empty(seg.shape + c.g.shape[1:]), np.empty(seg.shape + c.g.shape[1:])
    for s, G in enumerate(c.G):
        rows = seg == s
        a[rows], b[rows] = x0[rows] @ G.T, n[rows] @ G.T
    return a + c.g[samples], b


@pytest.mark.parametrize("seed", range(4))
def test_along_rows_are_the_masks_bit_for_bit(seed: int) -> None:
    """Each segment's rows gathered and put back by kernels, the products by numpy."""
    rng = np.random.default_rng(seed)
    N, m, p, S = int(rng.integers(1, 300)), int(rng.integers(1, 12)), 11, 2 + seed % 2
    x = _values(rng, (N, p, 2))  # x0 and n strided, as actuated_split returns them
    x0, n = x[:, :, 0], x[:, :, 1]
    segment = rng.integers(0, S, N)
    c = Conditions(_values(rng, (S, m, p)), _values(rng, (N, m)), ("c",) * m, segment)
    k = int(rng.integers(0, N))
    for samples in (slice(None), slice(k, k + 1)):
        rows = slice(None) if samples == slice(None) else samples
        with np.errstate(all="ignore"):
            want = _along_by_arrays(c, x0[rows], n[rows], samples)
            got = c.along(x0[rows], n[rows], samples)
        for g, w in zip(got, want, strict=True):
            assert _bits(g) == _bits(w)


def test_rows_are_the_array_version_bit_for_bit() -> None:
    """Stage 3's constraint Jacobian with the flat foot's row (``_with_flat_row``)."""
    from engine import kinematics
    from engine.stage3 import PHI, _rows, stage3_model

    model = stage3_model(Scenario())
    rng = np.random.default_rng(3)
    q = _values(rng, (201, 10), nan=False)
    phase = (np.arange(201) > 90).astype(int)
    pts = np.array([model.index("tip"), model.index("heel_r")])
    J = kinematics.jacobians(model, q, pts).reshape(201, 4, -1)
    flat = np.where(phase[:, None] == 0, np.eye(10)[PHI], model.A[7])
    assert _bits(_rows(model, q, phase)) == _bits(np.concatenate([J, flat[:, None, :]], axis=1))
