"""Stage 2's geometric path q(s) (eqs. 11–12 through the crutch IK) and toppra's coefficients
a, b, c of eq. (25) on it (A17)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .. import dynamics, kinematics
from ..model import ChainModel, reduced_model
from ..params import Scenario
from ..planning import Stage2Plan, plan_stage2
from ..stage1 import check_crutch_travel, crutch_ik


@njit(cache=True)
def search(a: np.ndarray, v: np.ndarray, right: bool) -> np.ndarray:
    """``np.searchsorted(a, v, side="right" if right else "left")`` for a sorted a (K,): each v's
    insertion index (N,), a NaN above every number (numpy's order). Compiled (numba)."""
    out = np.empty(v.size, np.int64)
    for i in range(v.size):
        x, lo, hi = v[i], 0, a.size
        while lo < hi:  # the first a[m] after x (right) or not before it (left)
            m = (lo + hi) // 2
            y = a[m]
            before = (y <= x or x != x) if right else (y < x or (x != x and y == y))
            lo, hi = (m + 1, hi) if before else (lo, m)
        out[i] = lo
    return out


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _fractions(grid: np.ndarray, s: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``lerp``'s interval of each s after grid[k] (k clipped to 0 … K − 2, in place) and its
    fraction in [0, 1] (``np.clip``'s: a NaN kept, a tie the value's). Compiled (numba): one
    pass instead of ~8 array operations."""
    f = np.empty(s.size)
    last = grid.size - 2
    for i in range(s.size):
        j = min(max(k[i], 0), last)
        k[i] = j
        x = (s[i] - grid[j]) / (grid[j + 1] - grid[j])
        f[i] = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    return f


@njit(cache=True)
def _between(y: np.ndarray, k: np.ndarray, f: np.ndarray) -> np.ndarray:
    """y (K, m) linear between rows k and k + 1 at the fractions f (N,): lo + f·(hi − lo).
    Compiled (numba): one pass instead of four array operations."""
    out = np.empty((k.size, y.shape[1]))
    for i in range(k.size):
        for j in range(y.shape[1]):
            lo = y[k[i], j]
            out[i, j] = lo + f[i] * (y[k[i] + 1, j] - lo)
    return out


def lerp(grid: np.ndarray, s: np.ndarray, *ys: np.ndarray) -> list[np.ndarray]:
    """Each ``y`` of ``ys`` (K, …) given on the increasing ``grid`` (K,), linear between its
    points, at s (N,) (clipped to the grid's ends; ``_fractions``, ``_between``)."""
    k = np.searchsorted(grid, s) - 1
    f = _fractions(np.asarray(grid, dtype=float), np.asarray(s, dtype=float), k)
    out = []
    for y in ys:
        if y.ndim == 2:
            out.append(_between(y, k, f))
        else:
            flat = np.asarray(y, dtype=float).reshape(y.shape[0], -1)
            out.append(_between(flat, k, f).reshape((s.size, *y.shape[1:])))
    return out


def _columns(*cols: np.ndarray | float) -> np.ndarray:
    """The columns ``cols`` (each (N,) or a number) side by side, (N, len(cols))."""
    first = next(c for c in cols if isinstance(c, np.ndarray))
    out = np.empty((first.shape[0], len(cols)))
    for j, c in enumerate(cols):
        out[:, j] = c
    return out


@dataclass(frozen=True)
class Path:
    """q(s), q′(s), q″(s) of the reduced model, (K, 3) each, on the grid ``s`` (K,)."""

    s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


@dataclass(frozen=True)
class Stage2Setup:
    """The reduced model and the geometric path; ``q_full_final`` (9,) is the frozen stage-1
    final pose (``q_legs``), ``qd_full_final`` (9,) the stage-1 final velocity (for the
    transition report, N18)."""

    model: ChainModel
    plan: Stage2Plan
    q_full_final: np.ndarray
    qd_full_final: np.ndarray | None = None

    def path(self, s: np.ndarray, sc: Scenario) -> Path:
        """Eqs. (11)–(12) through the crutch inverse kinematics: q(s) and its s-derivatives."""
        s = np.asarray(s, dtype=float)
        th4 = self.plan.th4(s)
        q_up = tuple(_columns(th4[i], 0.0, 0.0) for i in range(3))
        xc, zc = self.plan.xc(s), self.plan.zc(s)
        tip = tuple(_columns(xc[i], zc[i]) for i in range(3))
        th5, d6 = crutch_ik(self.model, q_up, tip, sc, self.model.index("shoulder"), 0)
        q, dq, ddq = (_columns(th4[i], th5[i], d6[i]) for i in range(3))
        check_crutch_travel(sc, s, d6[0], "crutch tip (stage 2)")
        return Path(s, q, dq, ddq)


def stage2_setup(
    sc: Scenario,
    q_full_final: np.ndarray,
    full: ChainModel,
    qd_full_final: np.ndarray | None = None,
) -> Stage2Setup:
    """Reduced model rooted at the lower-back joint of the frozen final stage-1 pose (A22)."""
    q_full_final = np.asarray(q_full_final, dtype=float)
    base = kinematics.positions(full, q_full_final, np.array([full.index("lowback")]))[0, 0]
    pelvis = float(kinematics.link_angles(full, q_full_final)[0, 2])
    return Stage2Setup(
        reduced_model(sc, base, pelvis), plan_stage2(sc), q_full_final, qd_full_final
    )


@dataclass(frozen=True)
class Coefficients:
    """Eq. (25)/(27) coefficients on a path grid: ``a``, ``b``, ``c`` (K, 3); A, B, C = row θ4 of
    the passive equation A·s̈ + B·ṡ² + C = 0, where ``applied`` (K,) is the torque a lumbar
    spring applies, −k(θ4 − θ_rest) (N-J2: it shifts C = c₀ − applied), None for none;
    ``damping`` (K,) D = c·θ4′ of a damped spring, whose −c·θ̇4 = −D·ṡ adds D·ṡ to eq. (27)
    (N-J8), None for none. ``trig``: sin/cos of the model's directions along the path
    (``kinematics.direction_trig``, each (K, directions)) that the coefficients were formed
    with, for the feet's momentum balance on the same samples (``engine.feet.arch_wrench``);
    None when not at hand."""

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    applied: np.ndarray | None = None
    damping: np.ndarray | None = None
    trig: kinematics.Trig | None = None

    @property
    def A(self) -> np.ndarray:
        return self.a[:, 0]

    @property
    def B(self) -> np.ndarray:
        return self.b[:, 0]

    @property
    def C(self) -> np.ndarray:
        return self.c[:, 0] if self.applied is None else self.c[:, 0] - self.applied

    @property
    def tau4_applied(self) -> np.ndarray:
        """The lumbar torque the joint applies along eq. (27)'s law (K,) [N·m]: 0 if passive."""
        return np.zeros_like(self.s) if self.applied is None else self.applied


def coefficients(
    model: ChainModel,
    path: Path,
    applied: np.ndarray | None = None,
    damping: np.ndarray | None = None,
) -> Coefficients:
    """a = ID(q, 0, q′) − c, b = ID(q, q′, q″) − c, c = ID(q, 0, 0) (eqs. 25, 27; A17), sharing
    sin/cos of the directions; ID needs no Jacobians (``dynamics.inverse_dynamics``);
    ``applied`` the lumbar spring's torque (``lumbar_spring``), ``damping`` its D = c·θ4′."""
    q, zero = path.q, np.zeros_like(path.q)
    trig = kinematics.direction_trig(model, q)
    c = dynamics.inverse_dynamics(model, q, zero, zero, trig=trig)
    a = dynamics.inverse_dynamics(model, q, zero, path.dq, trig=trig) - c
    b = dynamics.inverse_dynamics(model, q, path.dq, path.ddq, trig=trig) - c
    return Coefficients(path.s, a, b, c, applied, damping, trig)


def path_at(path: Path, co: Coefficients, s: np.ndarray) -> tuple[Path, Coefficients]:
    """The path and its coefficients (``co`` on the grid ``path.s``) at s (N,), linear
    between the grid's points (``lerp``; a damped spring's D is left out)."""
    ys = (path.q, path.dq, path.ddq, co.a, co.b, co.c)
    spring = () if co.applied is None else (co.applied,)
    q, dq, ddq, a, b, c, *applied = lerp(path.s, s, *ys, *spring)
    return Path(s, q, dq, ddq), Coefficients(s, a, b, c, applied[0] if applied else None)
