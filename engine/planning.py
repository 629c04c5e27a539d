"""Gait planning: eqs. (3)–(12). Every primitive returns its value and its analytic first and
second time derivatives, vectorised over samples: ``f(t) -> (y, yd, ydd)`` each shaped ``(N,)``.

World frame (issue contract): x forward, z up, origin on the ground under the stance ankle.
The paper's x is offset by k·d (its stance ankle stands at x = k·d); we subtract it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from .params import Scenario

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


@njit(cache=True)
def _three_knot(
    t: np.ndarray, knots: np.ndarray, y: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eqs. (3) and (6) and their t-derivatives at the samples ``t`` (N,) of the spline through
    ``knots``, ``y`` (3,) with the knot slopes ``c`` (3,) (``ThreeKnotSpline.__call__``), each
    sample in its interval. Compiled (numba): one pass instead of ~30 array operations, in the
    same arithmetic (u² and h² as products, as numpy's square)."""
    n = t.size
    val, d1, d2 = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        k = 1 if t[i] >= knots[1] else 0
        lo, h = knots[k], knots[k + 1] - knots[k]
        dy = y[k + 1] - y[k]
        a = c[k] * h - dy  # Eq. (6)
        b = -c[k + 1] * h + dy
        u = (t[i] - lo) / h
        v = 1 - u
        val[i] = v * y[k] + u * y[k + 1] + u * v * (a * v + b * u)  # Eq. (3)
        d1[i] = (dy + a + 2 * (b - 2 * a) * u - 3 * (b - a) * (u * u)) / h
        d2[i] = (2 * (b - 2 * a) - 6 * (b - a) * u) / (h * h)
    return val, d1, d2


@dataclass(frozen=True)
class ThreeKnotSpline:
    """Cubic spline through three knots, eqs. (3)–(6).

    On interval i (knots t_{i−1}, t_i, h_i = t_i − t_{i−1}, local u = (t − t_{i−1})/h_i, A3):
    y(u) = (1−u)·y_{i−1} + u·y_i + u(1−u)(a_i(1−u) + b_i·u)                       (3)
    with a_i = c_{i−1}h_i − Δy_i, b_i = −c_i·h_i + Δy_i (6) and the knot slopes c solving the
    tridiagonal system of eq. (5) (``ends="natural"``: y'' = 0 at both ends) or c0 = c2 = 0
    (``ends="clamped"``, A4). Outside [t0, t2] the end intervals are extended.
    """

    knots: tuple[float, float, float]
    values: tuple[float, float, float]
    ends: str = "natural"

    def slopes(self) -> np.ndarray:
        """Knot slopes c0, c1, c2 [unit/s] of eq. (5) (read-only: computed once)."""
        return self._slopes

    @cached_property
    def _slopes(self) -> np.ndarray:
        t0, t1, t2 = self.knots
        y0, y1, y2 = self.values
        h1, h2 = t1 - t0, t2 - t1
        e1 = 3 * (y1 - y0) / h1**2
        e3 = 3 * (y2 - y1) / h2**2
        e2 = e1 + e3
        if self.ends == "clamped":
            c = np.array([0.0, e2 / (2 / h1 + 2 / h2), 0.0])
        else:
            a = np.array(
                [[2 / h1, 1 / h1, 0.0], [1 / h1, 2 / h1 + 2 / h2, 1 / h2], [0.0, 1 / h2, 2 / h2]]
            )
            c = np.linalg.solve(a, np.array([e1, e2, e3]))  # Eq. (5)
        c.flags.writeable = False
        return c

    def __call__(self, t: np.ndarray) -> Triple:
        t = np.asarray(t, dtype=float)
        knots, y = np.array(self.knots, dtype=float), np.array(self.values, dtype=float)
        out = _three_knot(np.ascontiguousarray(t).reshape(-1), knots, y, self.slopes())
        return tuple(x.reshape(t.shape) for x in out)  # type: ignore[return-value]

    def maximum(self) -> tuple[float, float]:
        """(t, y) of the spline's largest value on [t0, t2]: a knot or a root of y′ = 0 inside
        an interval (eq. 3 differentiated, a quadratic in u per interval)."""
        t0, t1, t2 = self.knots
        y, c = np.asarray(self.values), self.slopes()
        candidates = [t0, t1, t2]
        for i, (lo, hi) in enumerate(((t0, t1), (t1, t2))):
            h, dy = hi - lo, y[i + 1] - y[i]
            a, b = c[i] * h - dy, -c[i + 1] * h + dy  # Eq. (6)
            # h·y′(u) = (dy + a) + 2(b − 2a)·u − 3(b − a)·u²
            roots = np.roots([-3 * (b - a), 2 * (b - 2 * a), dy + a])
            candidates += [lo + h * u.real for u in roots if abs(u.imag) < 1e-12 and 0 < u.real < 1]
        t = np.array(candidates)
        values = self(t)[0]
        k = int(np.argmax(values))
        return float(t[k]), float(values[k])


@dataclass(frozen=True)
class RestToRestCubic:
    """Cubic y(t) from y0 at t0 to y1 at t1 with zero end velocities, eqs. (8) and (11)."""

    t0: float
    t1: float
    y0: float
    y1: float

    def __call__(self, t: np.ndarray) -> Triple:
        T = self.t1 - self.t0
        u = (np.asarray(t, dtype=float) - self.t0) / T
        dy = self.y1 - self.y0
        return (
            self.y0 + dy * (3 * u**2 - 2 * u**3),
            dy * (6 * u - 6 * u**2) / T,
            dy * (6 - 12 * u) / T**2,
        )


@dataclass(frozen=True)
class Stage1Plan:
    """Task-space references of stage 1 (eqs. 3–10), world frame; each a (y, yd, ydd) triple.

    ``xa, za, tha``: swing-ankle position [m] and foot angle θ_a [rad]; ``th4``: lower-back
    angle; ``thsa``: stance-leg angle θ_sa; ``hip_x, hip_z``: the hip arc of eq. (10).
    """

    t0: float
    tf: float
    xa: ThreeKnotSpline
    za: ThreeKnotSpline
    tha: ThreeKnotSpline
    th4: RestToRestCubic
    hip_sign: float
    lean: float
    hip_radius: float
    hip_base_z: float
    tip: tuple[float, float]

    def theta_sa(self, t: np.ndarray) -> Triple:
        """Eq. (9) with A5: θ_sa = C − θ4 (default) or θ4 − C."""
        y, yd, ydd = self.th4(t)
        s = self.hip_sign
        return s * (self.lean - y), -s * yd, -s * ydd

    def ankle_apex(self) -> tuple[float, float]:
        """(t, z) of the swing ankle's true apex (A16): eq. (7)'s z spline passes through H_ao
        at T_m, but its maximum lies elsewhere and above it (0.16206 m at t0 + 0.552 s for the
        paper's 0.16 m knot at t0 + 0.72 s)."""
        return self.za.maximum()

    def hip(self, t: np.ndarray) -> tuple[Triple, Triple]:
        """Eq. (10), hip arc of radius L1 + L2 about the stance ankle (A6) or the ground point."""
        th, thd, thdd = self.theta_sa(t)
        r = self.hip_radius
        s, c = np.sin(th), np.cos(th)
        x = (r * s, r * c * thd, r * (c * thdd - s * thd**2))
        z = (self.hip_base_z + r * c, -r * s * thd, -r * (s * thdd + c * thd**2))
        return x, z


def stage1_window(sc: Scenario) -> tuple[float, float, float]:
    """Knot times t0 = (k−1)T_c + T_d, t1 = (k−1)T_c + T_m, t2 = k·T_c [s] of eq. (4)."""
    g = sc.gait
    base = (g.k - 1) * g.Tc
    return base + g.Td, base + g.Tm, g.k * g.Tc


def plan_stage1(sc: Scenario) -> Stage1Plan:
    """Stage-1 task-space plan: eqs. (4), (7) (swing ankle), (8) (θ4), (9)–(10) (hip)."""
    g, b = sc.gait, sc.body
    knots = stage1_window(sc)
    d, qb, qf = g.d, g.q_b, g.q_f
    # Eq. (7), shifted by −k·d into the world frame (stance ankle at x = 0).
    xa = (
        -d + b.L0 * np.sin(qb) + b.l_af * (1 - np.cos(qb)),
        -d + g.L_ao,
        d - b.L0 * np.sin(qf) - b.l_ab * (1 - np.cos(qf)),
    )
    za = (b.l_af * np.sin(qb) + b.L0 * np.cos(qb), g.H_ao, b.L0 * np.cos(qf) + b.l_ab * np.sin(qf))
    tha = (qb, 0.5 * qb, -qf)  # Eq. (4)
    return Stage1Plan(
        t0=knots[0],
        tf=knots[2],
        xa=ThreeKnotSpline(knots, tuple(map(float, xa)), g.spline_ends),
        za=ThreeKnotSpline(knots, tuple(map(float, za)), g.spline_ends),
        tha=ThreeKnotSpline(knots, tha, g.spline_ends),
        th4=RestToRestCubic(knots[0], knots[2], g.lean, 0.0),  # Eq. (8)
        hip_sign=1.0 if g.hip_rule == "C-theta4" else -1.0,
        lean=g.lean,
        hip_radius=b.L1 + b.L2,
        hip_base_z=b.L0 if g.hip_base == "ankle" else 0.0,
        tip=(d, 0.0),  # the crutch tip stays at (k+1)d, i.e. d ahead of the stance ankle (A8)
    )


@dataclass(frozen=True)
class Stage2Plan:
    """Stage-2 path in the path parameter s ∈ [0, T_crutch] (A18: s is nominal time).

    ``th4`` eq. (11); ``xc, zc`` crutch-tip splines of eq. (12) (A15: z knots at the x knot times).
    Each returns (y, y', y'') with primes d/ds.
    """

    s0: float
    sf: float
    th4: RestToRestCubic
    xc: ThreeKnotSpline
    zc: ThreeKnotSpline


def plan_stage2(sc: Scenario) -> Stage2Plan:
    """Eqs. (11)–(12) in the world frame."""
    g = sc.gait
    T = g.T_crutch
    knots = (0.0, 0.5 * T, T)
    lift = sc.body.L0 if g.crutch_lift is None else g.crutch_lift
    return Stage2Plan(
        s0=0.0,
        sf=T,
        th4=RestToRestCubic(0.0, T, 0.0, g.lean),
        xc=ThreeKnotSpline(knots, (g.d, 1.5 * g.d, 2 * g.d), g.crutch_ends),
        zc=ThreeKnotSpline(knots, (0.0, lift, 0.0), g.crutch_ends),
    )
