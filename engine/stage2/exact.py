"""The exact ṡ0 interval: the intersection of the ``Bound`` on w0 along the path grid
(``intersect``), a single ṡ0 through a saddle (``point_interval``), what sets each end
(``Limit``) and the choice of ṡ0 inside it (A18, ``choose_sdot0``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .. import explain
from ..reasons import FEASIBLE, Reason, reason
from .affine import Affine, _singular_reason, _singularity, affine_solution, saddle_solution
from .constraints import Bound, actuator_bounds, stacked_bounds
from .path import Coefficients


@dataclass(frozen=True)
class Limit:
    """What sets one end of the ṡ0 interval: the reason ``code`` (``engine.reasons``), the
    ``constraint`` in symbols (e.g. ``"tau5 <= tau5_max"``, ``"w > 0"``, ``"rear Fz >= 0"``),
    where it binds — path parameter ``s`` [s], fraction ``where`` of the path [0, 1] — and when:
    ``t`` [s] into the swing along the time law of this end's ṡ0 (None if that is not finite);
    ``limit`` the bound's value (e.g. f6_max [N]) for the plain text, None when it has none."""

    code: str
    constraint: str
    s: float
    where: float
    t: float | None = None
    limit: float | None = None

    @property
    def reason(self) -> Reason:
        when = f", {self.t:.3f} s into the swing" if self.t is not None else ""
        return reason(
            self.code,
            f"{self.constraint} binds at s = {self.s:.4f} s ({100 * self.where:.0f} % of the "
            f"path{when})",
            explain.limit(self),
        )

    def to_dict(self) -> dict:
        return {
            **self.reason.to_dict(),
            "constraint": self.constraint,
            "s": self.s,
            "where": self.where,
            "t": self.t,
        }


@dataclass(frozen=True)
class Interval:
    """Feasible ṡ0 interval [lo, hi] (1/s) or empty (``lo``/``hi`` None) with the ``reason``;
    ``robust`` is False when the interval is a single point (a saddle of eq. 27). ``w_lo``,
    ``w_hi``: the largest lower and the smallest upper bound on w0 = ṡ0² [1/s²] that the
    constraints give, also when they cross (empty interval; ``w_hi`` may be ±inf) — the
    designer's margin measures the band with them (MODEL.md N-D1). ``shortfall`` [-], when a
    constraint fails for every w0 (``w_hi`` = −inf: it does not depend on w0 where it fails,
    e.g. past a saddle, where w is fixed): its worst violation over the median size of that
    constraint along the path, so that the margin still ranks such plans (N-J1)."""

    feasible: bool
    reason: Reason
    lo: float | None = None
    hi: float | None = None
    lo_limit: Limit | None = None
    hi_limit: Limit | None = None
    singular_s: float | None = None
    robust: bool = True
    w_lo: float | None = None
    w_hi: float | None = None
    shortfall: float | None = None


@dataclass(frozen=True)
class RowExtrema:
    """Each row of ``stacked_bounds`` (a bound along the path) reduced over the samples: the
    smallest upper bound on w0 ``ub`` (inf: none) at sample ``ub_k``, the largest lower bound
    ``lb`` (−inf: none) at ``lb_k``, the first sample ``fail_k`` where the row fails for every w0
    (P = 0, R < 0; −1: nowhere) and the ``Interval.shortfall`` of the first failing row (None:
    no row fails). ``a + b``: the rows of a, then b's (``intersect`` of the bounds a + b)."""

    ub: np.ndarray
    ub_k: np.ndarray
    lb: np.ndarray
    lb_k: np.ndarray
    fail_k: np.ndarray
    shortfall: float | None

    def head(self, n: int) -> RowExtrema:
        """The first n rows' (their ``shortfall`` only if one of them fails)."""
        fail_k = self.fail_k[:n]
        shortfall = self.shortfall if (fail_k >= 0).any() else None
        return RowExtrema(self.ub[:n], self.ub_k[:n], self.lb[:n], self.lb_k[:n], fail_k, shortfall)

    def __add__(self, other: RowExtrema) -> RowExtrema:
        return RowExtrema.join(self, other)

    @staticmethod
    def join(*parts: RowExtrema) -> RowExtrema:
        """The rows of each of ``parts`` in turn: ``parts[0] + parts[1] + …`` in one step (the
        first failing part's ``shortfall``, else the last's)."""

        def cat(name: str) -> np.ndarray:
            return np.concatenate([getattr(p, name) for p in parts])

        first = next((p.shortfall for p in parts if (p.fail_k >= 0).any()), parts[-1].shortfall)
        return RowExtrema(*(cat(n) for n in ("ub", "ub_k", "lb", "lb_k", "fail_k")), first)


@njit(cache=True)
def _extrema(P: np.ndarray, R: np.ndarray, start: int) -> tuple[float, int, float, int, int]:
    """One row's reductions of P·w0 ≤ R (K,) from sample ``start`` on (the samples before it
    hold for every w0, as ``stacked_bounds`` writes them): the smallest R/P over P > 0 (∞
    elsewhere) and the largest over P < 0 (−∞ elsewhere) with their samples as numpy's
    argmin/argmax give them (the first extreme, the first NaN if any; sample 0 where every
    value is ∓∞), the first sample with P = 0, R < 0 (−1: none)."""
    u, lo, nan_u, nan_l = np.inf, -np.inf, False, False
    ub_k, lb_k, fail_k = 0, 0, -1
    for k in range(start, P.size):
        p = P[k]  # a NaN P bounds nothing (R/P is NaN, but neither side takes it)
        if p > 0:
            if not nan_u:  # a NaN R/P is the minimum for good
                v = R[k] / p
                if v < u:
                    u, ub_k = v, k
                elif v != v:
                    u, ub_k, nan_u = v, k, True
        elif p < 0:
            if not nan_l:
                v = R[k] / p
                if v > lo:
                    lo, lb_k = v, k
                elif v != v:
                    lo, lb_k, nan_l = v, k, True
        elif p == 0 and fail_k < 0 and R[k] < 0:
            fail_k = k
    return u, ub_k, lo, lb_k, fail_k


@njit(cache=True)
def _row_extrema(
    P: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``row_extrema``'s reductions per row (``_extrema``). Compiled (numba): one pass over
    (B, K)."""
    B = P.shape[0]
    ub, lb = np.empty(B), np.empty(B)
    ub_k, lb_k, fail_k = np.zeros(B, np.int64), np.zeros(B, np.int64), np.zeros(B, np.int64)
    for r in range(B):
        ub[r], ub_k[r], lb[r], lb_k[r], fail_k[r] = _extrema(P[r], R[r], 0)
    return ub, ub_k, lb, lb_k, fail_k


def _shortfall(P: np.ndarray, R: np.ndarray) -> float:
    """``Interval.shortfall`` of a failing row P, R: its worst violation over its median size
    (the samples a bound skips are 0 and left out)."""
    fails = (P == 0) & (R < 0)
    size = float(np.median(np.abs(R[R != 0])))
    return -float(R[fails].min()) / size


def row_extrema(P: np.ndarray, R: np.ndarray) -> RowExtrema:
    """``RowExtrema`` of the bounds P·w0 ≤ R (B, K) (``stacked_bounds``; ``_row_extrema``)."""
    P, R = np.ascontiguousarray(P, dtype=float), np.ascontiguousarray(R, dtype=float)
    ub, ub_k, lb, lb_k, fail_k = _row_extrema(P, R)
    shortfall = None
    if (fail_k >= 0).any():  # the first failing constraint's worst violation over its median
        row = int(np.argmax(fail_k >= 0))
        shortfall = _shortfall(P[row], R[row])
    return RowExtrema(ub, ub_k, lb, lb_k, fail_k, shortfall)


def bound_extrema(bounds: list[Bound]) -> RowExtrema:
    """``row_extrema(*stacked_bounds(bounds, K))`` from each bound's own P, R (``_extrema``
    from its ``start``), without stacking them."""
    cols = list(zip(*(_extrema(b.P, b.R, b.start) for b in bounds), strict=True)) or [()] * 5
    kinds = (float, np.int64, float, np.int64, np.int64)
    ub, ub_k, lb, lb_k, fail_k = (np.array(x, dtype=k) for x, k in zip(cols, kinds, strict=True))
    shortfall = None
    if (fail_k >= 0).any():
        b = bounds[int(np.argmax(fail_k >= 0))]
        shortfall = _shortfall(b.P[b.start :], b.R[b.start :])
    return RowExtrema(ub, ub_k, lb, lb_k, fail_k, shortfall)


@njit(cache=True)
def _binding(ub: np.ndarray, lb: np.ndarray, fail_k: np.ndarray) -> tuple[int, int, int]:
    """``intersect``'s rows (B ≥ 1 of a ``RowExtrema``): the first that fails for every w0
    (−1: none), the smallest upper bound's and the largest lower bound's (numpy's argmin and
    argmax: the first extreme, the first NaN if any). Compiled (numba): one call instead of
    five array operations."""
    failing = -1
    for j in range(fail_k.size):
        if fail_k[j] >= 0:
            failing = j
            break
    return failing, _first_extreme(ub, False), _first_extreme(lb, True)


@njit(cache=True)
def _first_extreme(x: np.ndarray, largest: bool) -> int:
    """numpy's argmax (``largest``) or argmin of x (n ≥ 1): the first extreme, the first NaN
    if any."""
    best, at = x[0], 0
    for j in range(1, x.size):
        if best != best:
            break
        v = x[j]
        if (v > best if largest else v < best) or v != v:
            best, at = v, j
    return at


def intersect(
    bounds: list[Bound],
    s: np.ndarray,
    skip: tuple[int, ...] = (),
    stacked: tuple[np.ndarray, np.ndarray] | None = None,
    rows: RowExtrema | None = None,
) -> Interval:
    """The exact ṡ0 interval of a set of ``Bound`` on the path grid ``s`` (K,): each sample's
    P·w0 ≤ R is an upper (P > 0) or a lower (P < 0) bound on w0, or holds or fails for all w0
    (P = 0); samples ``skip`` are left out (``stacked``: ``stacked_bounds(bounds, K, skip)`` if
    already formed, ``rows``: its ``row_extrema`` if already reduced). The limits name the
    binding constraint and where (``t`` is filled in later): the first in the bounds' order,
    then along the path."""
    span = s[-1] - s[0]
    lo: tuple[float, Bound | None, int] = (0.0, None, 0)
    hi: tuple[float, Bound | None, int] = (math.inf, None, len(s) - 1)
    shortfall = None
    if bounds:
        if rows is None:
            rows = row_extrema(
                *(stacked if stacked is not None else stacked_bounds(bounds, s.size, skip))
            )
        shortfall = rows.shortfall
        failing, j_ub, j = _binding(rows.ub, rows.lb, rows.fail_k)
        if failing >= 0:
            hi = (-math.inf, bounds[failing], int(rows.fail_k[failing]))
        elif math.isfinite(rows.ub[j_ub]):
            hi = (float(rows.ub[j_ub]), bounds[j_ub], int(rows.ub_k[j_ub]))
        if rows.lb[j] > 0:
            lo = (float(rows.lb[j]), bounds[j], int(rows.lb_k[j]))

    def limit(x: tuple[float, Bound | None, int]) -> Limit:
        b, k = x[1], x[2]
        if b is None:
            code, name = (
                ("sdot0_positive", "sdot0 > 0") if x[0] == 0 else ("no_upper_limit", "none")
            )
        else:
            code, name = b.code, b.constraint
        value = b.limit if b is not None else None
        return Limit(code, name, float(s[k]), float((s[k] - s[0]) / span), limit=value)

    lo_l, hi_l = limit(lo), limit(hi)
    raw = {"w_lo": lo[0], "w_hi": hi[0], "shortfall": shortfall}
    if lo[0] < hi[0] and math.isfinite(hi[0]):
        return Interval(
            True, FEASIBLE, math.sqrt(max(lo[0], 0.0)), math.sqrt(hi[0]), lo_l, hi_l, **raw
        )
    where = "at s = {:.4f} s ({:.0f} % of the path)"
    at_hi = where.format(hi_l.s, 100 * hi_l.where)
    at_lo = where.format(lo_l.s, 100 * lo_l.where)
    if not math.isfinite(hi[0]) and hi[0] > 0:
        why = reason("no_upper_limit", "no upper bound on sdot0")
    elif hi[0] < 0:
        why = reason(
            hi_l.code,
            f"no feasible sdot0: {hi_l.constraint} is violated {at_hi} for every sdot0 > 0",
            explain.always_broken(hi_l),
        )
    else:
        # The constraint that excludes the last ṡ0: a feet/leg one if one end is (the welded
        # interval's constraints are the paper's), else the upper end (e.g. a too small bound).
        code = (
            lo_l.code
            if lo_l.code.startswith("feet") and not hi_l.code.startswith("feet")
            else hi_l.code
        )
        need, allow = math.sqrt(max(lo[0], 0.0)), math.sqrt(max(hi[0], 0.0))
        why = reason(
            code,
            f"no feasible sdot0: {lo_l.constraint} {at_lo} needs sdot0 >= {need:.4g} 1/s but "
            f"{hi_l.constraint} {at_hi} needs sdot0 <= {allow:.4g} 1/s",
            explain.conflict(lo_l, need, hi_l, allow),
        )
    return Interval(False, why, lo_limit=lo_l, hi_limit=hi_l, **raw)


def exact_interval(
    co: Coefficients, bounds: tuple[float, float], extra: list[Bound] | None = None
) -> tuple[Interval, Affine | None]:
    """The exact feasible ṡ0 interval under |τ5| ≤ bound, |f6| ≤ bound, w > 0 on [s0, s_f)
    and the ``extra`` bounds (e.g. the feet's, ``feet_bounds``); a saddle gives a single ṡ0."""
    sol = path_solution(co)
    if isinstance(sol, Interval):
        return sol, None
    return interval_of(co, sol, actuator_bounds(sol, bounds) + list(extra or ())), sol


def path_solution(co: Coefficients) -> Affine | Interval:
    """Eq. (27)'s solution w = α·w0 + β on the path (through the saddle of a singular path),
    or, on a singular path without a saddle, the infeasible interval that says so."""
    sing = _singularity(co)
    if sing is None:
        return affine_solution(co)
    saddle = saddle_solution(co, sing)
    if saddle is None:
        return Interval(False, _singular_reason(co, sing), singular_s=sing)
    return saddle


def interval_of(
    co: Coefficients,
    aff: Affine,
    bounds: list[Bound],
    stacked: tuple[np.ndarray, np.ndarray] | None = None,
    rows: RowExtrema | None = None,
) -> Interval:
    """``intersect`` for a regular path (``stacked``, ``rows`` as there), ``point_interval``
    through a saddle (``aff.singular``)."""
    if aff.saddle is None:
        return intersect(bounds, co.s, stacked=stacked, rows=rows)
    return point_interval(co, aff, bounds)


#: Fraction of the path on either side of a saddle where its constraints are not evaluated.
SADDLE_BAND = 0.02


def point_interval(co: Coefficients, aff: Affine, bounds: list[Bound]) -> Interval:
    """The single ṡ0 = √w0 through a saddle: feasible (not robust) if it meets every bound."""
    assert aff.singular is not None and aff.saddle is not None
    sing, w0 = aff.saddle
    # The quadrature of the singular integrand B/A (α ~ |σ|^(−2B/A′)) is inexact next to s*
    # (w within ~8 % at the nearest points of a 1000-point grid, ~0.5 % at 2 % of the path):
    # the constraints are not evaluated within SADDLE_BAND of the path around s*.
    span = co.s[-1] - co.s[0]
    band = np.flatnonzero(np.abs(co.s - sing) <= SADDLE_BAND * span)
    iv = intersect(bounds, co.s, skip=tuple(band.tolist()))
    frac = (sing - co.s[0]) / (co.s[-1] - co.s[0])
    here = Limit("feasible_not_robust", "saddle of eq. (27)", sing, frac)
    if w0 < 0:  # the one solution through the saddle would need ṡ0² < 0: no ṡ0 reaches it
        why = reason(
            "singular_time_scaling",
            f"the only solution of eq. (27) through the saddle at s = {sing:.4f} s "
            f"({100 * frac:.0f} % of the path) needs sdot0² = {w0:.4g} 1/s² < 0: no crutch "
            "swing from any sdot0 passes it",
            explain.singular(frac),
        )
        w_lo = max(iv.w_lo, 0.0) if iv.w_lo is not None else 0.0
        return Interval(False, why, singular_s=sing, robust=False, w_lo=w_lo, w_hi=w0)
    v = math.sqrt(w0)
    if iv.lo is not None and iv.hi is not None and iv.lo**2 <= w0 <= iv.hi**2:
        why = reason(
            "feasible_not_robust",
            f"feasible only at sdot0 = {v:.6g} 1/s (not robust): the path passes the singular "
            f"point s = {sing:.4f} s ({100 * frac:.0f} % of the path), a saddle of eq. (27)",
            explain.single_speed(v),
        )
        return Interval(True, why, v, v, here, here, sing, False, w0, w0)
    if iv.feasible:
        lim = iv.lo_limit if iv.lo is not None and w0 < iv.lo**2 else iv.hi_limit
        assert lim is not None
        why = reason(
            lim.code,
            f"the only sdot0 through the saddle at s = {sing:.4f} s, "
            f"{v:.6g} 1/s, violates {lim.constraint} at s = {lim.s:.4f} s",
            explain.saddle_broken(v, lim),
        )
    else:
        why = iv.reason
    return Interval(
        False,
        why,
        lo_limit=iv.lo_limit,
        hi_limit=iv.hi_limit,
        singular_s=sing,
        robust=False,  # the saddle fixes w0: it is a lower and an upper bound at once
        w_lo=max(iv.w_lo, w0) if iv.w_lo is not None else w0,
        w_hi=min(iv.w_hi, w0) if iv.w_hi is not None else w0,
        shortfall=iv.shortfall,
    )


def _timed(iv: Interval, aff: Affine | None, s: np.ndarray) -> Interval:
    """The interval with each limit's ``t``: its time into the swing at that end's ṡ0."""
    if aff is None:
        return iv

    def at(lim: Limit | None, v: float | None) -> Limit | None:
        if lim is None or v is None or not math.isfinite(v):
            return lim
        r = np.sqrt(np.maximum(aff.alpha * v * v + aff.beta, 0.0))
        with np.errstate(divide="ignore"):
            tg = np.concatenate([[0.0], np.cumsum(2 * np.diff(s) / (r[1:] + r[:-1]))])
        t = float(np.interp(lim.s, s, tg))
        return dataclasses.replace(lim, t=t if math.isfinite(t) else None)

    lo_v = iv.lo if iv.lo is not None else None
    hi_v = iv.hi if iv.hi is not None else None
    return dataclasses.replace(iv, lo_limit=at(iv.lo_limit, lo_v), hi_limit=at(iv.hi_limit, hi_v))


def _narrow(iv: Interval, other: Interval) -> Interval:
    """``iv`` cut to ``other``'s [lo, hi] (the shooting search under whole_body)."""
    assert iv.lo is not None and iv.hi is not None and other.lo is not None
    assert other.hi is not None
    lo_l = iv.lo_limit if iv.lo >= other.lo else other.lo_limit
    hi_l = iv.hi_limit if iv.hi <= other.hi else other.hi_limit
    lo, hi = max(iv.lo, other.lo), min(iv.hi, other.hi)
    if lo > hi:
        return Interval(
            False,
            reason(
                "no_feasible_sdot0",
                f"the shooting interval [{other.lo:.4g}, {other.hi:.4g}] 1/s "
                f"misses the feet's [{iv.lo:.4g}, {iv.hi:.4g}] 1/s",
            ),
            lo_limit=lo_l,
            hi_limit=hi_l,
            w_lo=lo * lo,
            w_hi=hi * hi,
        )
    return dataclasses.replace(
        iv, lo=lo, hi=hi, lo_limit=lo_l, hi_limit=hi_l, w_lo=lo * lo, w_hi=hi * hi
    )


def choose_sdot0(interval: Interval, choice: str | float) -> tuple[float | None, Reason]:
    """ṡ0 from ``lowest`` / ``mid`` / ``highest`` / a number inside the interval (A18); ``0.0``
    is the start from rest (``options.stage2_start = "rest"``, N18)."""
    if not interval.feasible:
        return None, interval.reason
    lo, hi = interval.lo, interval.hi
    assert lo is not None and hi is not None
    if not interval.robust:
        return lo, interval.reason
    if choice == "lowest":
        open_end = (
            interval.lo_limit is not None
            and interval.lo_limit.code == "crutch_stalls"
            and interval.lo_limit.where < 1.0
        )
        # w = 0 inside the path would stall the crutch: stay a hair above an open lower end.
        return (lo + 1e-6 * (hi - lo) if open_end or lo == 0 else lo), FEASIBLE
    if choice == "mid":
        return 0.5 * (lo + hi), FEASIBLE
    if choice == "highest":
        return hi, FEASIBLE
    v = float(choice)
    if v == 0.0:
        if lo == 0.0:
            return 0.0, FEASIBLE
        return None, reason(
            "start_from_rest_infeasible",
            f"a start from rest (sdot0 = 0) is outside the feasible [{lo:.4g}, {hi:.4g}] 1/s: "
            f"{interval.lo_limit.constraint if interval.lo_limit else 'the lower end'} needs more",
            explain.from_rest(lo, interval.lo_limit),
        )
    if not lo <= v <= hi:
        return None, reason(
            "sdot0_outside_interval",
            f"requested sdot0 = {v:.4g} 1/s is outside the feasible [{lo:.4g}, {hi:.4g}]",
            explain.outside(v, lo, hi),
        )
    return v, FEASIBLE
