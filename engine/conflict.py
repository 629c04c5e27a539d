"""The conflict of an infeasible stage 2, drawn (issue 21 item 2, MODEL.md N20).

When no ṡ0 meets every constraint, the exact interval's ends contradict: one family of bounds
needs w0 = ṡ0² ≥ lo (e.g. ``w > 0``: the crutch lands at rest), another allows only w0 ≤ hi
(e.g. ``f6 <= f6_max``) with hi < lo. Both come from ``engine.stage2.intersect``; here they are
kept with their numbers and mapped into the phase plane (w = α·w0 + β on the path grid). The
lower end is taken off the tails of the poles a feet family can pass (``pole_tails``, MODEL.md
N24), whose sampled height is the grid's, not the body's:

* ``lower_edge``/``upper_edge`` (K,): the band edges of the two contradicting families alone
  (``engine.stage2.band``), the lower one's binding point at ``lo.s``, the upper one's at
  ``hi.s``;
* the *closest infeasible* ṡ0 = √lo: every lower bound holds (the crutch lands, moves
  forward), and among those ṡ0 it exceeds the upper bounds least (they are upper bounds on
  w0, so the excess grows with ṡ0); its w(s) crosses ``upper_edge`` at ``crossing`` (the first
  grid point where w(s) > upper_edge(s)), and its time law, τ5, f6 and feet are what fig. 11 and
  the feet panel show, marked not executable. When stage 2 has a trajectory of its own (N15:
  the legs-welded ṡ0) only the phase-plane part is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import feet as feet_mod
from .model import ChainModel
from .params import Scenario
from .stage2 import (
    Affine,
    Bound,
    Coefficients,
    GridSolution,
    Limit,
    Stage2Result,
    Stage2Setup,
    actuator_bounds,
    band,
    coefficients,
    stacked_bounds,
    time_law,
)


@dataclass(frozen=True)
class Conflict:
    """The two contradicting ends of an empty ṡ0 interval (module doc): ``lo``/``hi``
    (``Limit``) with ``sdot0_lo`` (needed, 1/s) and ``sdot0_hi`` (allowed, 1/s; None when even
    ṡ0 → 0 violates it), on the path grid ``s`` (K,) the edges and the closest infeasible w(s)
    ``w`` [1/s²], the ``crossing`` (s, w) where it leaves the upper edge, and — without a
    stage-2 trajectory — its time law ``t`` (relative), ``tau5``, ``f6`` and ``feet``."""

    sdot0: float
    sdot0_lo: float
    sdot0_hi: float | None
    lo: Limit
    hi: Limit
    s: np.ndarray
    lower_edge: np.ndarray
    upper_edge: np.ndarray
    w: np.ndarray
    crossing: tuple[float, float] | None
    t: np.ndarray | None = None
    tau5: np.ndarray | None = None
    f6: np.ndarray | None = None
    feet: feet_mod.FeetReport | None = None

    def to_dict(self, t_offset: float = 0.0) -> dict:
        """``stage2.conflict`` of the result JSON (``t`` absolute, as ``stage2.t``)."""
        return {
            "sdot0": self.sdot0,
            "sdot0_lo": self.sdot0_lo,
            "sdot0_hi": self.sdot0_hi,
            "lo": self.lo.to_dict(),
            "hi": self.hi.to_dict(),
            "s": self.s,
            "lower_edge": self.lower_edge,
            "upper_edge": self.upper_edge,
            "w": self.w,
            "crossing": list(self.crossing) if self.crossing else None,
            "t": None if self.t is None else self.t + t_offset,
            "tau5": self.tau5,
            "f6": self.f6,
            "feet": None
            if self.feet is None or self.t is None
            else self.feet.to_dict(self.t + t_offset),
        }


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _tails(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``pole_tails`` of each row of P, R (F, K): from each pole c (P changes sign between c
    and c + 1, R < 0 on both) the run of P < 0 samples along which R/P falls away from the
    crossing — back from c while R/P rises into the next sample, or on from c + 1 while it
    rises into the previous one. Compiled (numba): one walk per pole."""
    F, K = P.shape
    tail = np.zeros((F, K), dtype=np.bool_)
    for f in range(F):
        for c in range(K - 1):
            if not (P[f, c] * P[f, c + 1] < 0 and R[f, c] < 0 and R[f, c + 1] < 0):
                continue
            if P[f, c] < 0:  # the left tail ends at the crossing
                lo = hi = c
                while (
                    lo > 0
                    and P[f, lo - 1] < 0
                    and R[f, lo - 1] / P[f, lo - 1] <= R[f, lo] / P[f, lo]
                ):
                    lo -= 1
            else:  # the right tail starts after it
                lo = hi = c + 1
                while (
                    hi < K - 1
                    and P[f, hi + 1] < 0
                    and R[f, hi + 1] / P[f, hi + 1] <= R[f, hi] / P[f, hi]
                ):
                    hi += 1
            tail[f, lo : hi + 1] = True
    return tail


def pole_tails(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The samples of one family P·w0 ≤ R on the tail of a pole (MODEL.md N24): where P
    changes sign between neighbours with R < 0 on both, the lower bound R/P (P < 0) rises to
    +∞ at the crossing and the other side (P > 0, R/P < 0) fails for every ṡ0. The tail is the
    run of P < 0 samples from the crossing outwards along which R/P keeps falling: its sampled
    height says only where the grid falls (×70 between 0.1 kg trunk steps on the 2001-point
    grid), so the closest infeasible ṡ0 is taken off the rest of the family. P, R (K,) or
    (F, K), one family per row; the mask has their shape (``_tails``)."""
    shape = np.shape(P)
    P2, R2 = (np.ascontiguousarray(np.atleast_2d(a), dtype=float) for a in (P, R))
    return _tails(P2, R2).reshape(shape)


def _ends(
    bounds: list[Bound],
) -> tuple[tuple[float, Bound | None, int], tuple[float, Bound | None], bool]:
    """(largest lower bound on w0 off the pole tails, its family, its grid sample), (smallest
    upper bound, its family) — the numbers ``engine.stage2.intersect`` compares, the lower one
    without the poles' tails (``pole_tails``) — and whether leaving a tail out lowered it. The
    families of one start and length are reduced together (rows of one array); the first
    family in order keeps a tie."""
    groups: dict[tuple[int, int], list[int]] = {}
    for i, b in enumerate(bounds):
        groups.setdefault((b.start, b.P.size), []).append(i)
    ends: dict[int, tuple[float, float, int, float, bool, bool]] = {}
    for (start, _), members in groups.items():
        P = np.stack([bounds[i].P[start:] for i in members])
        R = np.stack([bounds[i].R[start:] for i in members])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = R / P
        neg, pos = P < 0, P > 0
        low = neg & ~pole_tails(P, R)
        x_low = np.where(low, x, -np.inf)
        k = np.argmax(x_low, axis=1)  # a NaN's index if any: its value then fails the test
        has_hi = pos.any(axis=1).tolist()
        # the upper end as the family's own reduction (a zero keeps the sign it gives)
        hi = [float(x[j][pos[j]].min()) if has else math.inf for j, has in enumerate(has_hi)]
        rows = zip(
            members,
            x_low[np.arange(len(members)), k].tolist(),
            k.tolist(),
            np.where(neg, x, 0.0).max(axis=1).tolist(),  # with the tails
            low.any(axis=1).tolist(),
            hi,
            has_hi,
            strict=True,
        )
        for i, lo_i, k_i, top_i, has_lo, hi_i, has in rows:
            ends[i] = (lo_i, top_i, k_i, hi_i, has_lo, has)
    lo: tuple[float, Bound | None, int] = (0.0, None, 0)
    hi: tuple[float, Bound | None] = (math.inf, None)
    top = 0.0  # the largest with the tails
    for i, b in enumerate(bounds):
        lo_i, top_i, k_i, hi_i, has_lo, has_hi = ends[i]
        top = max(top, top_i)
        if has_lo and lo_i > lo[0]:
            lo = (lo_i, b, k_i + b.start)
        if has_hi and hi_i < hi[0]:
            hi = (hi_i, b)
    return lo, hi, top > lo[0]


def _trajectory(
    sc: Scenario, setup: Stage2Setup, full: ChainModel, co: Coefficients, aff: Affine, w0: float
) -> tuple[np.ndarray, ...]:
    """Time law, τ5, f6 (eq. 25) and the feet report of the ṡ0 = √w0 (as stage 2 builds its
    own trajectory)."""
    t, s, sdot, _ = time_law(co, aff, w0, sc.sampling.rate_hz)
    p = setup.path(s, sc)
    pc = coefficients(setup.model, p)
    w = sdot**2
    with np.errstate(divide="ignore", invalid="ignore"):
        sddot = -(pc.B * w + pc.C) / pc.A  # eq. (27)
    tau = pc.a * sddot[:, None] + pc.b * w[:, None] + pc.c  # eq. (25)
    qd = p.dq * sdot[:, None]
    qdd = p.dq * sddot[:, None] + p.ddq * w[:, None]
    geo = feet_mod.geometry(sc, full, setup.q_full_final)
    wr = feet_mod.arch_wrench(setup.model, geo, p.q, p.dq, p.ddq, trig=pc.trig)
    rep = feet_mod.feet_report(
        full, geo, wr.at(sddot, w), p.q, qd, qdd, sc.bounds.leg_torque_max, ankles=sc.stage2_ankles
    )
    return t, tau[:, 1], tau[:, 2], rep


def conflict(
    sc: Scenario, setup: Stage2Setup, full: ChainModel, s2: Stage2Result, on_grid: GridSolution
) -> Conflict | None:
    """The conflict of ``s2`` when its interval is empty with two finite contradicting ends on a
    regular path; None otherwise (feasible, singular, or a constraint violated for every
    ṡ0 > 0). Under ``whole_body`` with the legs-welded interval empty too, the conflict is the
    welded one's: the plan cannot be timed even on welded legs, the feet come second. Built on
    the grid solution ``s2`` came from (``engine.stage2.stage2_solution``)."""
    feet = sc.options.stage2_contacts == "whole_body" and s2.welded.feasible
    iv = s2.interval if feet or sc.options.stage2_contacts == "legs_welded" else s2.welded
    if iv.feasible or iv.lo_limit is None or iv.hi_limit is None or iv.singular_s is not None:
        return None
    co, aff = on_grid.co, on_grid.aff
    if aff is None or aff.saddle is not None:
        return None
    fams = actuator_bounds(aff, (sc.bounds.tau5_max, sc.bounds.f6_max))
    if feet:
        fams = fams + on_grid.feet
    (lo, b_lo, k_lo), (hi, b_hi), cut = _ends(fams)
    if b_lo is None or b_hi is None or not math.isfinite(hi) or lo <= hi:
        return None
    lo_limit = iv.lo_limit
    if cut:  # the interval's lower end sat on a pole's tail: name the end drawn instead
        span = co.s[-1] - co.s[0]
        where = float((co.s[k_lo] - co.s[0]) / span)
        lo_limit = Limit(b_lo.code, b_lo.constraint, float(co.s[k_lo]), where, limit=b_lo.limit)
    lower = band(*stacked_bounds([b_lo], co.s.size), aff)[0]
    upper = band(*stacked_bounds([b_hi], co.s.size), aff)[1]
    w = np.maximum(aff.alpha * lo + aff.beta, 0.0)
    over = np.flatnonzero(w > upper)
    crossing = (float(co.s[over[0]]), float(w[over[0]])) if over.size else None
    extra: dict = {}
    if not s2.has_trajectory:
        t, tau5, f6, rep = _trajectory(sc, setup, full, co, aff, lo)
        extra = {"t": t, "tau5": tau5, "f6": f6, "feet": rep}
    return Conflict(
        sdot0=math.sqrt(lo),
        sdot0_lo=math.sqrt(lo),
        sdot0_hi=math.sqrt(hi) if hi >= 0 else None,
        lo=lo_limit,
        hi=iv.hi_limit,
        s=co.s,
        lower_edge=lower,
        upper_edge=upper,
        w=w,
        crossing=crossing,
        **extra,
    )
