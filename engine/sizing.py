"""Sizing every actuator over the analysed step (stages 1–2; MODEL.md N-DR4–N-DR6, N-DR8, N-DR9).

Per actuator — the 7 of eq. (19) and, when the concept has them, the lumbar motor τ4 (an
actuated lumbar joint) and the stance-ankle motor τ1l (actuated ankles) — on the stage-1 clock:
torque τ(t) (force for f6), speed ω(t) = q̇ of its joint, mechanical power P = τ·ω; the peak
|τ|, the RMS τ over the step's duration (the continuous rating's check), the peak |ω| and |P|,
positive and negative work W± = ∫ max(±P, 0) dt (exact for P linear between samples, the zero
crossings included), electrical energy drawn E = W+/η and what regeneration would return η·W−.
In stage 2 the legs are held still (A22, N15): their torques are the feet report's
(``engine.feet``), their speed and power zero. τ4 is stage 1's θ4 column (the redundancy's
choice, N-J11) and stage 2's applied ``tau4``; τ1l is stage 1's θ1l column and stage 2's rear
ankle couple (the feet split's, at rest). Verdicts (reason codes ``drive_peak_torque``,
``drive_continuous_torque``, ``drive_speed``, ``drive_power``) for the actuators with a drive,
a figure the drive does not rate is "not checked". Shapes: N samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numba import njit

from .catalogue import LINEAR_ACTUATORS, Catalogue, load_catalogue
from .drives import Limits
from .feet import LEG_JOINT_NAMES
from .names import ACTUATOR_NAMES, ANKLE_DRIVE, DRIVE_NAMES, LUMBAR_DRIVE
from .params import Drive, Scenario
from .reasons import Reason, reason
from .stage1 import ACTUATED, PASSIVE, Stage1Result
from .stage2 import DemandMotion, Stage2Result

_T = TypeVar("_T")

#: The stage-2 coordinate (θ4, θ5, d6 order) of the crutch actuators and the lumbar motor.
STAGE2_CRUTCH = {"tau4": 0, "tau5": 1, "f6": 2}
#: The feet report's column of each leg actuator (``feet.LEG_JOINT_NAMES``).
STAGE2_LEG = {
    "tau2l": LEG_JOINT_NAMES.index("theta2l"),
    "tau3l": LEG_JOINT_NAMES.index("theta3l"),
    "tau3r": LEG_JOINT_NAMES.index("theta3r"),
    "tau2r": LEG_JOINT_NAMES.index("theta2r"),
    "tau1r": LEG_JOINT_NAMES.index("theta1r"),
    "tau1l": LEG_JOINT_NAMES.index("theta1l"),  # the rear ankle's couple (N-J10, N-DR9)
}
#: Relative slack of a rating check (the time law meets its bounds to rounding).
REL = 1e-9


def rms(t: np.ndarray, tau: np.ndarray, dt: np.ndarray | None = None) -> np.ndarray:
    """√(∫ τ² dt / T) over the last axis of ``tau`` (…, N) on the samples t (N,) (trapezoid);
    ``dt`` their ``np.diff(t)`` if already formed."""
    sq = tau**2
    dt = np.diff(t) if dt is None else dt
    integral = np.sum(0.5 * (sq[..., 1:] + sq[..., :-1]) * dt, axis=-1)
    return np.sqrt(integral / (t[-1] - t[0]))


@njit(cache=True)
def _segment(a: float, b: float) -> float:
    """2·∫ max(p, 0) dt / Δt on a segment from p = a to p = b (``segment_work``)."""
    if (a > 0) != (b > 0):  # p crosses zero: the part above it, hi²/(hi − lo)
        return a * a / (a - b) if a > b else (b * b / (b - a) if b > a else 0.0)
    # the trapezoid of max(p, 0) (np.maximum's: a NaN kept, the later value on a tie)
    return (b if b > 0 or np.isnan(b) else 0.0) + (a if a > 0 or np.isnan(a) else 0.0)


@njit(cache=True)
def _segments(dt: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """``segment_work`` of the rows of p (A, N) into ``out`` (A, N − 1). Compiled (numba):
    one pass instead of ~15 array operations, in their arithmetic."""
    for r in range(p.shape[0]):
        for i in range(p.shape[1] - 1):
            out[r, i] = _segment(p[r, i], p[r, i + 1]) * dt[i]


def segment_work(dt: np.ndarray, p: np.ndarray) -> np.ndarray:
    """2·∫ max(p, 0) dt on each segment (…, N − 1) of p (N,) or (A, N) sampled Δt = ``dt``
    (N − 1,) apart, for p linear between the samples, exact at zero crossings: the trapezoid
    of the clipped samples, but on a segment where p changes sign only the part above zero,
    hi²/(hi − lo)·Δt (``_segments``; in p's memory order, as the array operations gave it, for
    the sum that follows)."""
    out = np.empty_like(p[..., 1:], dtype=float)
    _segments(np.asarray(dt, dtype=float), np.atleast_2d(p), np.atleast_2d(out))
    return out


@njit(cache=True)
def _column_work(t: np.ndarray, tau: np.ndarray, qd: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``column_work``'s arithmetic: P = τ·q̇ per sample, ``_segment`` by segment, each
    column's sum from 0.0 in sample order (numpy's sum over a row of the transposed power, a
    Fortran-ordered array: a running sum), halved. Compiled (numba): one pass instead of the
    power, its transposed segments and their sum."""
    out = np.zeros(cols.size)
    for i in range(t.size - 1):
        dt = t[i + 1] - t[i]
        for j in range(cols.size):
            a, b = tau[i, j] * qd[i, cols[j]], tau[i + 1, j] * qd[i + 1, cols[j]]
            out[j] += _segment(a, b) * dt
    for j in range(cols.size):
        out[j] = 0.5 * out[j]
    return out


def column_work(t: np.ndarray, tau: np.ndarray, qd: np.ndarray, cols: Any) -> np.ndarray:
    """``positive_work`` of the powers τ_j·q̇_cols[j] (A,) of the torques ``tau`` (N, A) and the
    speeds ``qd`` (N, ·) on the samples t (N,): ``positive_work(t, (tau * qd[:, cols]).T)`` bit
    for bit for ``tau`` in row order, as stage 3's (C-ordered or columns of a C array: the
    power C-ordered, its transpose Fortran-ordered; ``_column_work``)."""
    return _column_work(t, tau, qd, np.asarray(cols))


def positive_work(t: np.ndarray, p: np.ndarray) -> Any:
    """∫ max(p, 0) dt over the last axis of p (…, N) on the samples t (N,) (``segment_work``
    summed). A float for p (N,), else an array (…)."""
    work = 0.5 * np.sum(segment_work(np.diff(t), p), axis=-1)  # row by row, as rms
    return float(work) if np.ndim(work) == 0 else work


def _frozen(cls: type[_T], **values: Any) -> _T:
    """The frozen dataclass ``cls`` with every field's value ``values``, equal to
    ``cls(**values)``, without the generated ``__init__``'s ``object.__setattr__`` per field:
    the keyword arguments' own new dict becomes the instance's (copying 22 fields into the
    empty one took ~3 µs more; the sizing forms one ``ActuatorSizing`` and one ``Series`` per
    actuator per analysis, issue 28); ``tests/engine/test_sizing_demand.py`` checks the fields."""
    obj = object.__new__(cls)
    object.__setattr__(obj, "__dict__", values)
    return obj


@dataclass(frozen=True)
class Series:
    """One actuator over the step: ``t``, ``tau``, ``omega``, ``qdd`` (its joint acceleration,
    for the armature's share), ``stage`` (N,) 1 or 2; ``stages`` the stages it covers."""

    t: np.ndarray
    tau: np.ndarray
    omega: np.ndarray
    qdd: np.ndarray
    stage: np.ndarray
    stages: tuple[str, ...]


@dataclass(frozen=True)
class Group:
    """Actuators on the same samples, the rows of one table each: ``names`` (A,), ``t`` and
    ``stage`` (N,) 1 or 2, ``stages`` covered, ``tau``, ``omega``, ``qdd`` (A, N)."""

    names: tuple[str, ...]
    t: np.ndarray
    stage: np.ndarray
    stages: tuple[str, ...]
    tau: np.ndarray
    omega: np.ndarray
    qdd: np.ndarray

    def series(self) -> dict[str, Series]:
        """Each actuator's ``Series``: its rows of the tables."""
        return {
            n: _frozen(
                Series,
                t=self.t,
                tau=self.tau[i],
                omega=self.omega[i],
                qdd=self.qdd[i],
                stage=self.stage,
                stages=self.stages,
            )
            for i, n in enumerate(self.names)
        }


@njit(cache=True)
def _columns_into(x: np.ndarray, cols: np.ndarray, tab: np.ndarray) -> None:
    """tab[r, :N] = x[:, cols[r]] (x (N, ·), tab (R, ≥ N)): stage 1's columns as rows of a
    table. Compiled (numba): one copy instead of a gathered copy and its transposed one."""
    for r in range(cols.size):
        for i in range(x.shape[0]):
            tab[r, i] = x[i, cols[r]]


@njit(cache=True)
def _second_into(
    tau4: np.ndarray,
    tau5: np.ndarray,
    f6: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    leg_tau: np.ndarray,
    leg: np.ndarray,
    cols: np.ndarray,
    n1: int,
    tau: np.ndarray,
    om: np.ndarray,
    acc: np.ndarray,
) -> None:
    """Stage 2's K samples into the rows of the tables τ, ω, q̈ (R, n1 + K) from column n1 on:
    a crutch row (``leg[r]`` False) its effort (``cols[r]`` 0, 1, 2: τ4, τ5, f6) and its
    coordinate's q̇, q̈ (K, 3); a leg row (held) its column ``cols[r]`` of the feet report's
    ``leg_tau`` and zeros. Compiled (numba): one call instead of three row copies per
    actuator."""
    for r in range(cols.size):
        c = cols[r]
        for i in range(qd.shape[0]):
            if leg[r]:
                tau[r, n1 + i], om[r, n1 + i], acc[r, n1 + i] = leg_tau[i, c], 0.0, 0.0
            else:
                tau[r, n1 + i] = tau4[i] if c == 0 else (tau5[i] if c == 1 else f6[i])
                om[r, n1 + i], acc[r, n1 + i] = qd[i, c], qdd[i, c]


def groups(
    s1: Stage1Result,
    s2: Stage2Result | DemandMotion | None,
    lumbar: bool = False,
    ankle: bool = False,
) -> list[Group]:
    """Each actuator's torque and speed over stage 1 and, when ``s2`` has a trajectory, stage 2
    (the legs there only when the feet report computed their torques); the lumbar motor τ4 too
    when ``lumbar`` (an actuated θ4), the stance-ankle motor τ1l when ``ankle`` (actuated
    ankles: stage 1's θ1l column, stage 2's rear couple, N-DR9): the actuators with a stage-2
    part, then those without."""
    m = s1.motion
    names, tau1, joints = list(ACTUATOR_NAMES), s1.actuators, list(ACTUATED)
    for on, name, k in ((lumbar, LUMBAR_DRIVE, PASSIVE[1]), (ankle, ANKLE_DRIVE, PASSIVE[0])):
        if on:
            names.append(name)
            tau1 = np.column_stack([tau1, s1.tau[:, k]])
            joints.append(k)
    stage1 = [tau1, m.qd, m.qdd]  # (N1, ·) each: τ by actuator, the others by joint
    second: dict[str, tuple[bool, int]] = {}  # stage 2's source of each: (a leg's, its column)
    t2, leg_tau = None, np.zeros((0, 6))
    if s2 is not None and s2.has_trajectory:
        t2 = s2.t + float(m.t[-1])
        if isinstance(s2, DemandMotion):
            leg_tau = s2.leg_tau
        elif s2.feet is not None:
            leg_tau = s2.feet.leg_tau
        legs = leg_tau.shape[0] == t2.size
        for name in names:
            if name in STAGE2_CRUTCH:
                second[name] = (False, STAGE2_CRUTCH[name])
            elif legs:
                second[name] = (True, STAGE2_LEG[name])
    out, n1 = [], m.t.size
    for both in (True, False):  # those with a stage 2 part, then those without
        rows = [i for i, n in enumerate(names) if (n in second) == both]
        if not rows:
            continue
        t, stages = m.t, ("stage1",)
        if both and t2 is not None:
            t, stages = np.concatenate([m.t, t2]), ("stage1", "stage2")
        stage = np.ones(t.size, dtype=int)
        stage[n1:] = 2
        tables = [np.empty((len(rows), t.size)) for _ in stage1]  # filled row block by block
        cols = [joints[i] for i in rows]  # the rows' joints
        for tab, x, c in zip(tables, stage1, (rows, cols, cols), strict=True):
            _columns_into(x, np.array(c), tab)
        if both and s2 is not None:
            leg, col = (np.array(x) for x in zip(*(second[names[i]] for i in rows), strict=True))
            _second_into(s2.tau4, s2.tau5, s2.f6, s2.qd, s2.qdd, leg_tau, leg, col, n1, *tables)
        out.append(Group(tuple(names[i] for i in rows), t, stage, stages, *tables))
    return out


def series(
    s1: Stage1Result, s2: Stage2Result | None, lumbar: bool = False, ankle: bool = False
) -> dict[str, Series]:
    """``groups``' series by actuator, in ``DRIVE_NAMES`` order (the actuators on the same
    samples share ``t`` and ``stage``)."""
    out = {n: s for g in groups(s1, s2, lumbar, ankle) for n, s in g.series().items()}
    return {n: out[n] for n in DRIVE_NAMES if n in out}


@dataclass(frozen=True)
class ActuatorSizing:
    """The needs of one actuator and, with a drive, the verdicts (see the module docstring);
    ``stage_work`` its W+ in each stage of ``series.stages`` [J]."""

    name: str
    series: Series
    peak: float
    peak_t: float
    rms: float
    peak_speed: float
    peak_speed_t: float
    peak_power: float
    peak_power_t: float
    positive_work: float
    negative_work: float
    stage_work: tuple[float, ...]
    energy: float
    regeneration: float
    efficiency: float | None
    drive: Drive | None
    bound_source: str
    fits: bool | None
    limits: list[Reason]
    not_checked: list[str]
    candidates: list[dict[str, Any]] = field(default_factory=list)
    lightest: str | None = None
    gear_ratio_range: list[float] | None = None

    def to_dict(self, arrays: bool = True) -> dict[str, Any]:
        s = self.series
        out = {
            "peak": self.peak,
            "peak_t": self.peak_t,
            "rms": self.rms,
            "peak_speed": self.peak_speed,
            "peak_speed_t": self.peak_speed_t,
            "peak_power_W": self.peak_power,
            "peak_power_t": self.peak_power_t,
            "positive_work_J": self.positive_work,
            "negative_work_J": self.negative_work,
            "energy_J": self.energy,
            "regeneration_J": self.regeneration,
            "efficiency": self.efficiency,
            "drive": None if self.drive is None else _drive_dict(self.drive),
            "fits": self.fits,
            "limits": [r.to_dict() for r in self.limits],
            "not_checked": self.not_checked,
            "bound_source": self.bound_source,
            "stages": list(s.stages),
            "candidates": self.candidates,
            "lightest": self.lightest,
            "gear_ratio_range": self.gear_ratio_range,
        }
        if arrays:
            out["operating_points"] = {"t": s.t, "speed": s.omega, "torque": s.tau}
        return out


def _drive_dict(d: Drive) -> dict[str, float | None]:
    return {k: getattr(d, k) for k in Drive.__dataclass_fields__}


def _unit(name: str) -> tuple[str, str]:
    return ("N", "m/s") if name in LINEAR_ACTUATORS else ("N·m", "rad/s")


def _stage_at(s: Series, k: int) -> str:
    return f"stage {int(s.stage[k])}"


@njit(cache=True)
def _first_over(x: np.ndarray, y: np.ndarray | None, lim: float) -> int:
    """The first sample where |x| (|x·y| with ``y``) exceeds ``lim``, 0 if none (the argmax of
    the array version's comparison). Compiled (numba): no array formed."""
    for i in range(x.size):
        v = abs(x[i]) if y is None else abs(x[i] * y[i])
        if v > lim:
            return i
    return 0


def _checks(name: str, a: dict[str, Any], d: Drive, s: Series) -> tuple[list[Reason], list[str]]:
    """The drive's ratings against the needs ``a``: the failing ones and those not rated."""
    tu, su = _unit(name)
    failed, unrated = [], []

    def first_over(x: np.ndarray, lim: float, y: np.ndarray | None = None) -> int:
        return int(_first_over(x, y, lim * (1 + REL)))

    if d.peak is None:
        unrated.append("peak")
    elif a["peak"] > d.peak * (1 + REL):
        k = first_over(s.tau, d.peak)
        failed.append(
            reason(
                "drive_peak_torque",
                f"{name} needs {a['peak']:.4g} {tu} at t = {a['peak_t']:.3f} s "
                f"({_stage_at(s, a['peak_k'])}; above the drive's peak from "
                f"t = {s.t[k]:.3f} s, {_stage_at(s, k)}), its drive's peak is {d.peak:.4g} {tu} "
                f"(drives.{name}.peak)",
                f"The {name} drive is too weak: it needs {a['peak']:.4g} {tu}, it gives "
                f"{d.peak:.4g} {tu}.",
            )
        )
    if d.continuous is None:
        unrated.append("continuous")
    elif a["rms"] > d.continuous * (1 + REL):
        failed.append(
            reason(
                "drive_continuous_torque",
                f"{name} needs {a['rms']:.4g} {tu} RMS over the step (t = {s.t[0]:.3f}–"
                f"{s.t[-1]:.3f} s, {' + '.join(s.stages)}), its drive's continuous rating is "
                f"{d.continuous:.4g} {tu} (drives.{name}.continuous)",
            )
        )
    for rating, need, x, y, code, unit in (  # the series x (times y: the power)
        ("max_speed", "peak_speed", s.omega, None, "drive_speed", su),
        ("max_power", "peak_power", s.tau, s.omega, "drive_power", "W"),
    ):
        lim = getattr(d, rating)
        if lim is None:
            unrated.append(rating)
        elif a[need] > lim * (1 + REL):
            k = first_over(x, lim, y)
            failed.append(
                reason(
                    code,
                    f"{name} needs {a[need]:.4g} {unit} at t = {a[need + '_t']:.3f} s "
                    f"(first above the rating at t = {s.t[k]:.3f} s, {_stage_at(s, k)}), its "
                    f"drive's {rating} is {lim:.4g} {unit} (drives.{name}.{rating})",
                )
            )
    return failed, unrated


@njit(cache=True)
def _block(x: np.ndarray, lo: int, n: int) -> float:
    """numpy's pairwise sum of x[lo : lo + n], n ≤ 128: below 8 terms one by one from −0.0,
    else eight interleaved partial sums joined as a tree, then the remainder one by one."""
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += x[i]
        return res
    r0, r1, r2, r3, r4, r5, r6, r7 = x[lo : lo + 8]
    i = 8
    while i < n - n % 8:
        j = lo + i
        r0, r1, r2, r3 = r0 + x[j], r1 + x[j + 1], r2 + x[j + 2], r3 + x[j + 3]
        r4, r5, r6, r7 = r4 + x[j + 4], r5 + x[j + 5], r6 + x[j + 6], r7 + x[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += x[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise(x: np.ndarray, lo: int, n: int, todo: np.ndarray, vals: np.ndarray) -> float:
    """numpy's pairwise sum of x[lo : lo + n] (``np.sum``'s grouping): above 128 terms the sum
    of the two halves, the first a multiple of 8 long, down to ``_block``s — without recursion
    (numba's cache does not load it): ``todo`` (2, D) int and ``vals`` (D,) hold the halves
    pending (start, length; length −1: join the last two sums) and the sums formed (D = 64
    serves any length)."""
    if n <= 128:
        return _block(x, lo, n)
    todo[0, 0], todo[1, 0], top, nv = lo, n, 1, 0
    while top:
        top -= 1
        at, m = todo[0, top], todo[1, top]
        if m < 0:  # both halves summed: join them
            nv -= 1
            vals[nv - 1] = vals[nv - 1] + vals[nv]
        elif m <= 128:
            vals[nv] = _block(x, at, m)
            nv += 1
        else:  # the halves' sums, then their join
            m2 = m // 2
            m2 -= m2 % 8
            todo[1, top] = -1
            todo[0, top + 1], todo[1, top + 1] = at + m2, m - m2
            todo[0, top + 2], todo[1, top + 2] = at, m2
            top += 3
    return vals[0]


@njit(cache=True, error_model="numpy")
def _needs(
    t: np.ndarray, tau: np.ndarray, om: np.ndarray, stage: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``needs``' arithmetic on the rows of τ, ω (A, N) on the samples t (N,) in the stages
    ``stage`` (N,): the samples of the peak |τ|, |ω|, |P| and the peaks (3, A) (the first
    extreme, a NaN first), 2·∫ max(P, 0) of each stage (S, A) (``segment_work``'s segments
    halved and summed), W+ and ∫ P (A,) summed stage by stage from 0.0, and ∫ τ² (A,) (``rms``'s
    trapezoid). Compiled (numba): per row a pass over the segments (no state carried from one to
    the next), one for the peaks and the sums, instead of ~40 array operations, in their
    arithmetic and numpy's summation (``_pairwise`` from 0.0; ``np.maximum`` the later value on
    a tie)."""
    A, N = tau.shape
    cuts = [0]
    for i in range(N - 1):
        if stage[i + 1] != stage[i]:
            cuts.append(i + 1)
    cuts.append(N)
    S = len(cuts) - 1
    at, peak = np.zeros((3, A), np.int64), np.empty((3, A))
    w_stage, w_pos, w_net, sq_int = np.empty((S, A)), np.zeros(A), np.zeros(A), np.empty(A)
    pos, net, sq = np.empty(max(N - 1, 0)), np.empty(max(N - 1, 0)), np.empty(max(N - 1, 0))
    todo, vals = np.empty((2, 64), np.int64), np.empty(64)  # ``_pairwise``'s
    steps = np.empty(max(N - 1, 0))
    for i in range(N - 1):
        steps[i] = t[i + 1] - t[i]
    for r in range(A):
        for i in range(N - 1):  # the segments' terms: no state carried from one to the next
            dt = steps[i]
            ta, tb, oa, ob = tau[r, i], tau[r, i + 1], om[r, i], om[r, i + 1]
            a, b = ta * oa, tb * ob
            pos[i], net[i] = _segment(a, b) * dt, (b + a) * dt
            sq[i] = 0.5 * (tb * tb + ta * ta) * dt
        b0, b1, b2 = abs(tau[r, 0]), abs(om[r, 0]), abs(tau[r, 0] * om[r, 0])  # the peaks
        k0 = k1 = k2 = 0  # and their samples: the first largest, a first NaN for good
        for i in range(1, N):
            v0, v1, v2 = abs(tau[r, i]), abs(om[r, i]), abs(tau[r, i] * om[r, i])
            if v0 > b0 or (v0 != v0 and b0 == b0):
                b0, k0 = v0, i
            if v1 > b1 or (v1 != v1 and b1 == b1):
                b1, k1 = v1, i
            if v2 > b2 or (v2 != v2 and b2 == b2):
                b2, k2 = v2, i
        at[0, r], at[1, r], at[2, r] = k0, k1, k2
        peak[0, r], peak[1, r], peak[2, r] = b0, b1, b2
        for k in range(S):
            lo, n = cuts[k], cuts[k + 1] - 1 - cuts[k]
            w_stage[k, r] = 0.5 * (0.0 + _pairwise(pos, lo, n, todo, vals))
            w_pos[r] += w_stage[k, r]
            w_net[r] += 0.5 * (0.0 + _pairwise(net, lo, n, todo, vals))
        sq_int[r] = 0.0 + _pairwise(sq, 0, N - 1, todo, vals)
    return at, peak, w_stage, w_pos, w_net, sq_int


#: ``needs``' figures of each actuator, in order.
NEEDS = (
    "peak",
    "peak_k",
    "peak_t",
    "rms",
    "peak_speed",
    "peak_speed_t",
    "peak_power",
    "peak_power_t",
    "positive_work",
    "negative_work",
    "stage_work",
)


def needs(g: Group) -> dict[str, dict[str, Any]]:
    """Peak |τ| (with its sample ``peak_k``), RMS τ, peak |ω|, peak |P| (with their times), W±
    of each actuator of the group ``g`` (computed together, ``_needs``), and W+ of each stage
    (``stage_work``, ``g.stages`` order). W± are summed stage by stage (the stages meet at one
    shared instant): a stage without power (the held legs of stage 2) adds exactly 0, so an
    actuator's work does not depend on whether its stage-2 torques were computed
    (``engine.results.PARTS``)."""
    t = g.t
    at, peaks, w_stage, w_pos, w_net, sq_int = _needs(t, g.tau, g.omega, g.stage)
    peak, peak_speed, peak_power = peaks.tolist()
    peak_k = at[0].tolist()
    peak_t, peak_speed_t, peak_power_t = t[at].tolist()
    root, w_plus = np.sqrt(sq_int / (t[-1] - t[0])).tolist(), w_pos.tolist()
    w_minus = [min(0.0, w) for w in (w_net - w_pos).tolist()]  # ∫p − W+
    per_stage = list(zip(*w_stage.tolist(), strict=True))
    cols = (peak, peak_k, peak_t, root, peak_speed, peak_speed_t, peak_power, peak_power_t)
    rows = zip(*cols, w_plus, w_minus, per_stage, strict=True)
    return {n: dict(zip(NEEDS, row, strict=True)) for n, row in zip(g.names, rows, strict=True)}


#: A candidate's margins: (name, the catalogue figure, the need it is rated against).
MARGINS = (
    ("peak_margin", "peak", "peak"),
    ("rms_margin", "continuous", "rms"),
    ("speed_margin", "max_speed", "peak_speed"),
    ("power_margin", "max_power", "peak_power"),
)


#: ``_kind_table``'s rows by kind, with the catalogue they were formed from.
_KIND_TABLES: dict[bool, tuple[Catalogue, list[tuple[str, float | None, tuple]]]] = {}


def _kind_table(linear: bool) -> list[tuple[str, float | None, tuple]]:
    """The catalogue's drives of one kind (linear or rotary), each as its id, its mass and its
    rating of each figure of ``MARGINS`` (None: not rated): formed once per catalogue
    (``load_catalogue`` reads the shipped one once)."""
    cat = load_catalogue()
    hit = _KIND_TABLES.get(linear)
    if hit is None or hit[0] is not cat:
        kind = [e for e in cat.entries.values() if e.kind == ("linear" if linear else "rotary")]
        rows = [(e.id, e.mass, tuple(_figure(e.figures[f]) for _, f, _ in MARGINS)) for e in kind]
        hit = _KIND_TABLES[linear] = (cat, rows)
    return hit[1]


#: ``candidates``' margin keys and the needs they divide, in ``MARGINS`` order.
_MARGIN_KEYS = tuple(m for m, _, _ in MARGINS)
_NEED_KEYS = tuple(k for _, _, k in MARGINS)


def _figure(x: float | None) -> float | None:
    return None if x is None else float(x)


def candidates(
    all_needs: dict[str, dict[str, Any]],
) -> dict[str, tuple[list[dict[str, Any]], str | None]]:
    """Per actuator of ``all_needs`` (``needs``): the catalogue's drives of its kind that meet
    every rated need, with their margins rating/need − 1 (None: not rated; inf for no need),
    and the lightest of them with a known mass (the first of the lightest). A handful of
    numbers each: plain floats, the margin of each rating formed in the loop over the kind's
    drives (a drive stops at its first failing margin)."""
    out = {}
    keys = _MARGIN_KEYS
    kinds = (_kind_table(False), _kind_table(True))
    floor = -REL
    for name, a in all_needs.items():
        need = tuple(a[k] for k in _NEED_KEYS)
        found, light, light_mass = [], None, math.inf
        for e_id, mass, ratings in kinds[name in LINEAR_ACTUATORS]:
            row: dict[str, Any] = {"id": e_id}
            for key, rating, x in zip(keys, ratings, need, strict=True):
                if rating is None:
                    row[key] = None
                    continue
                margin = rating / x - 1 if x > 0 else math.inf
                if not margin >= floor:
                    break
                row[key] = margin
            else:
                found.append(row)
                if mass is not None and (light is None or mass < light_mass):
                    light, light_mass = e_id, mass
        out[name] = (found, light)
    return out


def gear_ratio_range(d: Drive, a: dict[str, Any], s: Series) -> list[float] | None:
    """The gear ratios N at which the drive's motor meets the step (N-DR6): the output ratings
    scale as peak, continuous ∝ N and max_speed ∝ 1/N from the drive's own ``gear_ratio`` N0,
    the reflected inertia as N² (the torque need changes by (N² − N0²)·J_m·q̈; the trajectory
    itself is kept). None without a gear ratio or when no N fits."""
    n0 = d.gear_ratio
    if n0 is None or (d.peak is None and d.continuous is None and d.max_speed is None):
        return None
    jm = d.rotor_inertia or 0.0
    if jm == 0.0:
        lo = max(
            [0.0]
            + ([n0 * a["peak"] / d.peak] if d.peak else [])
            + ([n0 * a["rms"] / d.continuous] if d.continuous else [])
        )
        hi = n0 * d.max_speed / a["peak_speed"] if d.max_speed and a["peak_speed"] > 0 else math.inf
        return [lo, hi] if lo <= hi else None
    grid = n0 * np.geomspace(0.05, 20.0, 801)
    tau = s.tau[None, :] + (grid[:, None] ** 2 - n0**2) * jm * s.qdd[None, :]
    ok = np.ones(grid.size, dtype=bool)
    if d.peak:
        ok &= np.abs(tau).max(axis=1) <= d.peak * grid / n0
    if d.continuous:
        ok &= rms(s.t, tau) <= d.continuous * grid / n0
    if d.max_speed:
        ok &= a["peak_speed"] <= d.max_speed * n0 / grid
    return [float(grid[ok].min()), float(grid[ok].max())] if ok.any() else None


@dataclass(frozen=True)
class Sizing:
    """The step's sizing: ``actuators`` by name, the energy drawn per step ``per_step_J`` [J]
    (Σ E, no regeneration) and what regeneration would return ``regeneration_J``,
    ``Wh_per_km`` and ``Wh_per_100m`` from the step length ``gait.d``, ``stages`` covered,
    ``stage2_trajectory``: ``"limits"`` (under the drives' limits), ``"bounds"`` (none exists
    under them: the plan's demand with the scenario's own bounds, not executable, N-DR3) or
    None; ``drives_ok`` None without drives, else whether every driven actuator fits."""

    actuators: dict[str, ActuatorSizing]
    per_step_J: float
    regeneration_J: float
    step_length_m: float
    stages: tuple[str, ...]
    stage2_trajectory: str | None
    stage2_executable: bool
    drives_ok: bool | None

    @property
    def Wh_per_km(self) -> float:
        return self.per_step_J / 3600.0 * 1000.0 / self.step_length_m

    @property
    def first_limit(self) -> Reason | None:
        """The first failing drive check, in ``DRIVE_NAMES`` order."""
        return next((r for a in self.actuators.values() for r in a.limits), None)

    def to_dict(self, arrays: bool = True) -> dict[str, Any]:
        return {
            "actuators": {k: a.to_dict(arrays) for k, a in self.actuators.items()},
            "per_step_J": self.per_step_J,
            "regeneration_J": self.regeneration_J,
            "Wh_per_km": self.Wh_per_km,
            "Wh_per_100m": self.Wh_per_km / 10.0,
            "step_length_m": self.step_length_m,
            "stages": list(self.stages),
            "stage2_trajectory": self.stage2_trajectory,
            "stage2_executable": self.stage2_executable,
            "drives_ok": self.drives_ok,
        }


def size_step(
    sc: Scenario,
    lim: Limits,
    s1: Stage1Result,
    s2: Stage2Result | DemandMotion | None,
    scope: str | None,
) -> Sizing:
    """Sizing of every actuator (module docstring) over stage 1 and the stage-2 trajectory
    ``s2`` (``scope`` as ``Sizing.stage2_trajectory``), with the drives ``lim.drives``."""
    chosen = lim.drives
    out = {}
    joints = sc.joints
    tables = groups(s1, s2, joints.lumbar.kind == "actuated", joints.ankles.kind == "actuated")
    all_needs = {n: a for g in tables for n, a in needs(g).items()}
    all_series = {n: s for g in tables for n, s in g.series().items()}
    fitting = candidates(all_needs)
    for name in (n for n in DRIVE_NAMES if n in all_series):  # DRIVE_NAMES order
        s, a = all_series[name], all_needs[name]
        d = chosen.get(name)
        eta = d.efficiency if d is not None else None
        e = 1.0 if eta is None else eta
        failed, unrated = _checks(name, a, d, s) if d is not None else ([], [])
        cands, light = fitting[name]
        out[name] = _frozen(
            ActuatorSizing,
            name=name,
            series=s,
            peak=a["peak"],
            peak_t=a["peak_t"],
            rms=a["rms"],
            peak_speed=a["peak_speed"],
            peak_speed_t=a["peak_speed_t"],
            peak_power=a["peak_power"],
            peak_power_t=a["peak_power_t"],
            positive_work=a["positive_work"],
            negative_work=a["negative_work"],
            stage_work=a["stage_work"],
            energy=a["positive_work"] / e,
            regeneration=-a["negative_work"] * e,
            efficiency=eta,
            drive=d,
            bound_source=lim.source[name],
            fits=None if d is None else not failed,
            limits=failed,
            not_checked=unrated,
            candidates=cands,
            lightest=light,
            gear_ratio_range=None if d is None else gear_ratio_range(d, a, s),
        )
    stages = ("stage1", "stage2") if s2 is not None and s2.has_trajectory else ("stage1",)
    ok = None if not chosen else all(out[n].fits for n in chosen)
    return Sizing(
        actuators=out,
        per_step_J=sum(a.energy for a in out.values()),
        regeneration_J=sum(a.regeneration for a in out.values()),
        step_length_m=sc.gait.d,
        stages=stages,
        stage2_trajectory=scope,
        stage2_executable=bool(s2 is not None and s2.executable and scope == "limits"),
        drives_ok=ok,
    )
