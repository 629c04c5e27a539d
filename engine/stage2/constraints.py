"""Stage 2's constraints in toppra's form and as bounds on w0 = ṡ0².

Every constraint is an entry ``Constraint``: v = a(s)·s̈ + b(s)·ṡ² + c(s), F·v ≤ g per path sample
(toppra's ``a, b, c, F, g``; Pham & Pham 2018). Along the passive time law of eq. (27)
(``engine.stage2.affine``) v is affine in w0, so each row becomes a ``Bound`` P·w0 ≤ R; the
feet's conditions (``engine.feet``) come as ``Bound`` directly (``feet_bounds``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from .. import feet as feet_mod
from ..model import ChainModel
from ..params import Scenario
from .affine import Affine
from .path import Coefficients, Path


@dataclass(frozen=True)
class Bound:
    """One family of linear constraints on w0 = ṡ0² over the path grid: ``P``·w0 ≤ ``R``
    (K,) at every sample from ``start`` on; ``constraint`` in symbols and its reason ``code``;
    ``limit`` the bound's value for the plain text (``Limit.limit``)."""

    constraint: str
    code: str
    P: np.ndarray
    R: np.ndarray
    start: int = 0
    limit: float | None = None


@dataclass(frozen=True)
class Row:
    """One row of a ``Constraint``: ``constraint`` in symbols, its reason ``code``, the bound's
    value ``limit`` for the plain text (``Limit.limit``), checked from path sample ``start`` on."""

    constraint: str
    code: str
    limit: float | None = None
    start: int = 0


@dataclass(frozen=True)
class Constraint:
    """toppra's second-order constraint on the path grid (K samples): v = a·s̈ + b·ṡ² + c with
    ``a``, ``b``, ``c`` (K, m), and F·v ≤ g with ``F`` (n, m), ``g`` (n,); ``rows`` (n,) name each
    row of F (``Row``)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    F: np.ndarray
    g: np.ndarray
    rows: tuple[Row, ...]

    def on_w0(self, aff: Affine, PQ: tuple[np.ndarray, np.ndarray] | None = None) -> list[Bound]:
        """The rows as ``Bound`` on w0 along eq. (27)'s solution ``aff``: v = P_v·w0 + Q_v
        (``Affine.affine``, or ``PQ`` when already formed), so row i is (F_i·P_v)·w0 ≤ g_i −
        F_i·Q_v (sums over the nonzero entries of F_i only)."""
        return self.on_w0_rows(aff, PQ)[0]

    def on_w0_rows(
        self, aff: Affine, PQ: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[list[Bound], np.ndarray, np.ndarray]:
        """``on_w0`` with the P, R (n, K) whose rows the bounds are (for
        ``exact.row_extrema``)."""
        assert aff.co is not None
        P, Q = PQ if PQ is not None else aff.affine(aff.co, self.a, self.b, self.c)
        Pw, Rw = _on_w0(*(np.asarray(x, dtype=float) for x in (self.F, self.g, P, Q)))
        out = [
            Bound(row.constraint, row.code, Pw[i], Rw[i], row.start, row.limit)
            for i, row in enumerate(self.rows)
        ]
        return out, Pw, Rw


@njit(cache=True)
def _on_w0(
    F: np.ndarray, g: np.ndarray, P: np.ndarray, Q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``Constraint.on_w0``'s rows (n, K) of P·w0 ≤ R: F_i·P_v and g_i − F_i·Q_v for v = P_v·w0
    + Q_v (K, m), summed over F_i's nonzero entries in order from the first's product (F (n, m),
    g (n,)). Compiled (numba): one pass instead of ~5 array operations a row."""
    n, m = F.shape
    K = P.shape[0]
    Pw, Rw = np.empty((n, K)), np.empty((n, K))
    for i in range(n):
        first = -1
        for j in range(m):
            if F[i, j] != 0:
                first = j
                break
        if first < 0:
            raise ValueError("a constraint row without a nonzero entry")
        for k in range(K):
            f = F[i, first]
            p, q = f * P[k, first], f * Q[k, first]
            for j in range(first + 1, m):
                if F[i, j] != 0:
                    p, q = p + F[i, j] * P[k, j], q + F[i, j] * Q[k, j]
            Pw[i, k], Rw[i, k] = p, g[i] - q
    return Pw, Rw


def actuator_constraints(co: Coefficients, bounds: tuple[float, float]) -> list[Constraint]:
    """w > 0 on (s0, s_f) (v = ṡ², −v ≤ 0 from the second sample: w(s_f) = 0 is allowed, the
    crutch lands at rest) and the drive bounds |τ5| ≤ bounds[0], |f6| ≤ bounds[1] (v = rows
    τ5, f6 of eq. 25)."""
    return [_stall_constraint(co.s.size), _drive_constraint(co, bounds)]


def _stall_constraint(n: int) -> Constraint:
    """w > 0 on a grid of ``n`` samples (``actuator_constraints``' first)."""
    one, zero = np.ones((n, 1)), np.zeros((n, 1))
    stalls = (Row("w > 0", "crutch_stalls", start=1),)
    return Constraint(zero, one, zero, -np.ones((1, 1)), np.zeros(1), stalls)


#: The drive bounds' F (``_drive_constraint``): τ5 ≤, τ5 ≥, f6 ≤, f6 ≥ (read-only).
_DRIVE_F = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
_DRIVE_F.flags.writeable = False


def _drive_rows(bounds: tuple[float, float]) -> tuple[tuple[Row, ...], np.ndarray]:
    """The drive bounds' rows (``_DRIVE_F``'s order) and their g (4,)."""
    rows = []
    for name, bound in zip(("tau5", "f6"), bounds, strict=True):
        rows += [
            Row(f"{name} <= {name}_max", f"{name}_bound", bound),
            Row(f"{name} >= -{name}_max", f"{name}_bound", bound),
        ]
    return tuple(rows), np.repeat(np.asarray(bounds, dtype=float), 2)


def _drive_constraint(co: Coefficients, bounds: tuple[float, float]) -> Constraint:
    """|τ5| ≤ bounds[0], |f6| ≤ bounds[1] (``actuator_constraints``' second)."""
    rows, g = _drive_rows(bounds)
    return Constraint(co.a[:, 1:], co.b[:, 1:], co.c[:, 1:], _DRIVE_F, g, rows)


def speed_constraints(path: Path, max_speed: dict[int, tuple[str, float]]) -> list[Constraint]:
    """A drive's speed limit |q′_j(s)|·ṡ ≤ ω_max for the coordinates j of ``max_speed``
    (j → (actuator, ω_max)) (MODEL.md N-DR3): v_j = q′_j²·ṡ² (a = c = 0, b = q′_j²) and
    v_j ≤ ω_max², linear in ṡ²."""
    if not max_speed:
        return []
    cols = sorted(max_speed)
    b = path.dq[:, cols] ** 2
    zero = np.zeros_like(b)
    rows = tuple(
        Row(f"|{max_speed[j][0]} speed| <= max_speed", "drive_speed", max_speed[j][1]) for j in cols
    )
    g = np.array([max_speed[j][1] ** 2 for j in cols])
    return [Constraint(zero, b, zero, np.eye(len(cols)), g, rows)]


def lumbar_constraint(co: Coefficients, torque_max: float) -> Constraint:
    """|τ4| ≤ ``torque_max`` of an actuated lumbar joint (v = row θ4 of eq. 25, N-J5)."""
    rows = (
        Row("tau4 <= tau4_max", "tau4_bound", torque_max),
        Row("tau4 >= -tau4_max", "tau4_bound", torque_max),
    )
    F, g = np.array([[1.0], [-1.0]]), np.array([torque_max, torque_max])
    return Constraint(co.a[:, :1], co.b[:, :1], co.c[:, :1], F, g, rows)


def feet_constraint(
    sc: Scenario, red: ChainModel, geo: feet_mod.FeetGeometry, path: Path
) -> Constraint:
    """The feet's conditions (``FEET_RULES``) in toppra's form: each is affine in the arch
    wrench, itself u·s̈ + v·ṡ² + g (``engine.feet.arch_wrench``), with coefficients fixed by the
    frozen legs' geometry, so a rule applied to (u, g) gives each condition's s̈ coefficient and
    constant, applied to (v, g) its ṡ² coefficient; value ≥ 0 is −value ≤ 0."""
    return feet_constraints(sc, red, geo, [path])[0]


def feet_constraints(
    sc: Scenario, red: ChainModel, geo: feet_mod.FeetGeometry, paths: list[Path]
) -> list[Constraint]:
    """``feet_constraint`` on each of ``paths``. Every rule acts sample by sample, so all come
    from one application of it to the samples (u, g), then (v, g), of every path."""
    q, dq, ddq = (np.concatenate([getattr(p, f) for p in paths]) for f in ("q", "dq", "ddq"))
    wr = feet_mod.arch_wrench(red, geo, q, dq, ddq)
    k = q.shape[0]
    cu = FEET_RULES[sc.stage2_ankles](geo, np.concatenate([wr.u, wr.v]), np.tile(wr.g, (2, 1)))
    mu = sc.friction.mu_foot
    a = np.stack([c.value.p[:k] for c in cu], axis=1)
    b = np.stack([c.value.p[k:] for c in cu], axis=1)
    c = np.stack([c.value.q[:k] for c in cu], axis=1)
    rows = tuple(Row(c.label, c.code, mu if c.code == "feet_slip" else None) for c in cu)
    n = len(rows)
    ends = np.cumsum([p.s.size for p in paths])[:-1]
    parts = zip(*(np.split(x, ends) for x in (a, b, c)), strict=True)
    return [Constraint(ai, bi, ci, -np.eye(n), np.zeros(n), rows) for ai, bi, ci in parts]


def actuator_bounds(
    aff: Affine, bounds: tuple[float, float], stall: list[Bound] | None = None
) -> list[Bound]:
    """``actuator_constraints`` as ``Bound`` on w0 along ``aff`` (eq. 27), the w > 0 row's
    first; ``stall``: that row's, if already formed along ``aff`` (it depends on no bound)."""
    assert aff.co is not None
    own = stall if stall is not None else _stall_constraint(aff.co.s.size).on_w0(aff)
    # v = (τ5, f6) along aff is aff.P·w0 + aff.Q, formed with aff (``affine._torques``)
    return own + _drive_constraint(aff.co, bounds).on_w0(aff, (aff.P, aff.Q))


def drive_bounds(
    aff: Affine, bounds: tuple[float, float]
) -> tuple[list[Bound], np.ndarray, np.ndarray]:
    """``actuator_bounds`` without the w > 0 row, with the rows' P, R (4, K) (every row from
    sample 0 on: ``exact.row_extrema`` of them is ``exact.bound_extrema`` of the bounds)."""
    rows, g = _drive_rows(bounds)  # ``Constraint.on_w0_rows`` on aff's P, Q (``_on_w0``)
    Pw, Rw = _on_w0(_DRIVE_F, g, *(np.asarray(x, dtype=float) for x in (aff.P, aff.Q)))
    out = [Bound(r.constraint, r.code, Pw[i], Rw[i], r.start, r.limit) for i, r in enumerate(rows)]
    return out, Pw, Rw


def stacked_bounds(
    bounds: list[Bound], n: int, skip: tuple[int, ...] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """P, R of the bounds as (B, n) arrays; samples before a bound's ``start`` and in ``skip``
    become 0·w0 ≤ 0 (always true)."""
    P, R = np.zeros((len(bounds), n)), np.zeros((len(bounds), n))
    for i, b in enumerate(bounds):
        P[i, b.start :], R[i, b.start :] = b.P[b.start :], b.R[b.start :]
    P[:, list(skip)], R[:, list(skip)] = 0.0, 0.0
    return P, R


#: ``Scenario.stage2_ankles`` → the feet's conditions, linear in w0 (N16, ``engine.feet``).
FEET_RULES: dict[str, Callable[..., list[feet_mod.FeetConstraint]]] = {
    "passive": lambda geo, P, Q: feet_mod.eliminate_thrust(feet_mod.passive_constraints(geo, P, Q)),
    "locked": feet_mod.locked_constraints,
}
# a spring's or a motor's ankles: the pins with the couples ``geo.ankle_moments`` (N-J10)
FEET_RULES["spring"] = FEET_RULES["actuated"] = FEET_RULES["passive"]


def feet_bounds(
    sc: Scenario,
    red: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    aff: Affine,
) -> list[Bound]:
    """The feet's conditions (``engine.feet``) as ``Bound`` on w0 over the path grid."""
    wr = feet_mod.arch_wrench(red, geo, path.q, path.dq, path.ddq, trig=co.trig)
    P, Q = aff.affine(co, wr.u, wr.v, wr.g)
    cons = FEET_RULES[sc.stage2_ankles](geo, P, Q)
    mu = sc.friction.mu_foot  # the value of the feet_slip bounds, for the plain text
    return [  # p w0 + q ≥ 0
        Bound(c.label, c.code, -c.value.p, c.value.q, limit=mu if c.code == "feet_slip" else None)
        for c in cons
    ]


@njit(cache=True)
def _band(
    P: np.ndarray, R: np.ndarray, alpha: np.ndarray, beta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``band`` per sample: the largest lower bound (from 0) and the smallest upper bound
    (from ∞) over the rows in their order, as numpy's reductions with ``np.maximum`` /
    ``np.minimum`` (a NaN wins, a tie gives the later value: the sign of a zero kept), −∞
    where a row fails for every w0. Compiled (numba): one pass over (B, K)."""
    B, K = P.shape
    lo, hi, fail = np.zeros(K), np.full(K, np.inf), np.zeros(K, dtype=np.bool_)
    for r in range(B):  # row by row, as the reductions go
        for k in range(K):
            p, a, b = P[r, k], lo[k], hi[k]
            v = alpha[k] * (R[r, k] / p) + beta[k] if p != 0 else 0.0  # w where P ≠ 0
            if p < 0:
                lo[k] = a if np.isnan(a) else (v if np.isnan(v) or not a > v else a)
            else:  # where(P < 0, w, 0.0)
                lo[k] = a if np.isnan(a) or a > 0.0 else 0.0
            if p > 0:
                hi[k] = b if np.isnan(b) else (v if np.isnan(v) or not b < v else b)
            fail[k] = fail[k] or (p == 0 and R[r, k] < 0)
    for k in range(K):
        a = lo[k]
        lo[k] = a if np.isnan(a) or a > 0.0 else 0.0  # np.maximum(·, 0.0)
        if fail[k]:
            hi[k] = -np.inf
    return lo, hi


def band(P: np.ndarray, R: np.ndarray, aff: Affine) -> tuple[np.ndarray, np.ndarray]:
    """The phase-plane band [w_lower, w_upper] (K,) of stacked bounds P·w0 ≤ R (B, K)
    (``stacked_bounds``): at each sample the w0 bounds mapped through w = α w0 + β (α > 0),
    w ≥ 0 (``_band``)."""
    return _band(
        np.ascontiguousarray(P, dtype=float),
        np.ascontiguousarray(R, dtype=float),
        np.ascontiguousarray(aff.alpha, dtype=float),
        np.ascontiguousarray(aff.beta, dtype=float),
    )
