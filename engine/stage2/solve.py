"""Stage 2 end to end: the ṡ0 interval by the chosen method, the time law, eq. (25) efforts,
eq. (29), the feet report and the transition (``stage2_solution``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numba import njit
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from .. import explain, kinematics
from .. import feet as feet_mod
from ..drives import resolve
from ..model import ChainModel, full_model
from ..params import Sampling, Scenario
from ..reasons import Reason, reason
from ..stage1 import lumbar_spring
from . import damped
from . import reachability as reach
from .affine import Affine, _singular_reason, _singularity, time_law
from .constraints import (
    Bound,
    Constraint,
    actuator_bounds,
    actuator_constraints,
    band,
    drive_bounds,
    feet_bounds,
    feet_constraint,
    feet_constraints,
    lumbar_constraint,
    speed_constraints,
    stacked_bounds,
)
from .exact import (
    Interval,
    RowExtrema,
    _narrow,
    _timed,
    bound_extrema,
    choose_sdot0,
    exact_interval,
    interval_of,
    path_solution,
    row_extrema,
)
from .path import (
    Coefficients,
    Path,
    Stage2Setup,
    _between,
    _fractions,
    coefficients,
    path_at,
    search,
)
from .result import DemandMotion, GridSolution, Stage2Result, transition
from .shooting import shooting_interval
from .simulation import simulate_states, simulate_steps


@dataclass(frozen=True)
class Method:
    """One ``options.method``: ``welded(co, bounds, exact)`` the legs-welded ṡ0 interval from the
    exact one, ``narrow(interval, welded)`` the whole-body interval cut to what the method's
    welded interval allows."""

    welded: Callable[[Coefficients, tuple[float, float], Interval], Interval]
    narrow: Callable[[Interval, Interval], Interval]


def _shooting_welded(co: Coefficients, bounds: tuple[float, float], exact: Interval) -> Interval:
    """The paper's search on eq. (28) (a singular path keeps the exact verdict)."""
    return exact if exact.singular_s is not None else shooting_interval(co, bounds)


def _shooting_narrow(interval: Interval, welded: Interval) -> Interval:
    return _narrow(interval, welded) if interval.feasible and welded.feasible else interval


#: ``options.method`` → how the interval is found (MODEL.md, stage 2).
METHODS: dict[str, Method] = {
    "exact": Method(lambda co, bounds, exact: exact, lambda interval, welded: interval),
    "shooting": Method(_shooting_welded, _shooting_narrow),
}

#: ``options.stage2_contacts`` → the contacts' bounds on w0 beside the drives' (N15), or None
#: for the paper's legs welded to the ground (A22: the welded interval is the answer).
CONTACTS: dict[str, Callable[..., list[Bound] | None]] = {
    "legs_welded": lambda *args: None,
    "whole_body": feet_bounds,
}


#: The stage-2 coordinates (θ4, θ5, d6 order) of the actuators that can have a drive: the
#: lumbar motor (an actuated θ4 only, N-DR8) and the crutch's.
STAGE2_DRIVES = (("tau4", 0), ("tau5", 1), ("f6", 2))


def drive_speeds(sc: Scenario, path: Path) -> list[Constraint]:
    """The chosen stage-2 drives' speed limits (``speed_constraints``; none without a rated
    ``max_speed``, N-DR3)."""
    chosen = resolve(sc.drives, sc.joints.lumbar.kind, sc.joints.ankles.kind)
    limits = {
        k: (name, chosen[name].max_speed)
        for name, k in STAGE2_DRIVES
        if name in chosen and chosen[name].max_speed is not None
    }
    return speed_constraints(path, limits)


def speed_bounds(sc: Scenario, path: Path, aff: Affine | None) -> list[Bound]:
    """``drive_speeds`` as bounds on w0 along ``aff`` (eq. 27)."""
    if aff is None:
        return []
    return [b for c in drive_speeds(sc, path) for b in c.on_w0(aff)]


def stage2_analysis(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel | None = None,
    *,
    open_loop: bool = True,
    details: bool = True,
) -> Stage2Result:
    """``stage2_solution`` without its grid solution."""
    return stage2_solution(sc, setup, full, open_loop=open_loop, details=details)[0]


def stage2_solution(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel | None = None,
    *,
    open_loop: bool = True,
    details: bool = True,
    grid_of: GridSolution | None = None,
) -> tuple[Stage2Result, GridSolution]:
    """Exact (or shooting) ṡ0 interval — legs welded (A22) and, under ``whole_body``, with the
    feet's contact wrench cone (N15–N16) — the chosen time law, eq. (25) efforts, eq. (29), the
    feet report and the stage 1 → 2 transition. Neither of the two optional parts is part of any
    verdict: ``open_loop=False`` skips eq. (29)'s open-loop simulation (a check of the time law;
    ``tip_simulated``, ``theta4_simulated`` are NaN and their errors None), ``details=False``
    the arrays only the full result shows (the phase-plane band edges, ``w_chosen``, the tip
    paths ``tip_desired`` and ``tip_nominal`` unless the simulation needs the first, the
    ``transition``: empty or None), the interval limits' times ``Limit.t`` (None) and, without a
    ``bounds.leg_torque_max``, the feet report's leg torques. Also
    returns the ``GridSolution`` it built on (for ``engine.conflict``). ``grid_of``: the
    ``GridSolution`` of an earlier run on the same path, model and feet, whose path,
    coefficients, eq. (27) solution, w > 0 row and feet bounds are reused (none depends on the
    actuator bounds: only the interval and the time law are redone) and whose path and
    coefficients, linear between the
    grid's points, give the motion and efforts at the time samples (within ~1e-6 of the exact
    path's on the default 2001-point grid): the sizing's demand run (``engine.pipeline``,
    MODEL.md N-DR3)."""
    full = full or full_model(sc)
    law = TIME_LAWS[sc.options.stage2_time_law]
    topp = None
    if grid_of is None:
        grid = np.linspace(setup.plan.s0, setup.plan.sf, sc.sampling.stage2_grid)
        # a free law's TOPP grid joins the path grid's evaluation (one call of each)
        tg = np.linspace(grid[0], grid[-1], sc.sampling.topp_grid) if law is _free_law else grid[:0]
        both = setup.path(np.concatenate([grid, tg]), sc)
        raw = coefficients(setup.model, both)
        (path, co), topp = _split(both, raw, grid), _split(both, raw, tg, grid.size)
        c = sc.joints.lumbar.damping  # a damped spring's D = c·θ4′ (N-J8)
        spring = lumbar_spring(sc, path.q[:, 0], float(path.q[0, 0]))
        co = replace(co, applied=spring, damping=c * path.dq[:, 0] if c else None)
    else:
        path, co = grid_of.path, grid_of.co
    if grid_of is not None and grid_of.geo is not None:
        geo = grid_of.geo  # the feet's geometry: it depends on no bound (N-DR3)
    else:
        geo = feet_mod.geometry(sc, full, setup.q_full_final)
    kw = {"topp": topp} if law is _free_law else {}
    return law(
        sc, setup, full, geo, path, co, open_loop=open_loop, details=details, reuse=grid_of, **kw
    )


def _split(p: Path, co: Coefficients, s: np.ndarray, start: int = 0) -> tuple[Path, Coefficients]:
    """The samples ``start`` … ``start + s.size`` of a path and its coefficients, at ``s``."""
    k = slice(start, start + s.size)
    trig = None if co.trig is None else (co.trig[0][k], co.trig[1][k])
    return Path(s, p.q[k], p.dq[k], p.ddq[k]), Coefficients(s, co.a[k], co.b[k], co.c[k], trig=trig)


def _passive_law(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    *,
    open_loop: bool,
    details: bool,
    reuse: GridSolution | None = None,
) -> tuple[Stage2Result, GridSolution]:
    """Eq. (27) sets the time law (θ4 passive or a spring): the ṡ0 interval (exact along the
    affine w(s) = α w0 + β, or under a damped spring by ``damped.damped_interval``, N-J8), the
    chosen ṡ0 and its motion; ``reuse`` (``stage2_solution``'s ``grid_of``) gives eq. (27)'s
    solution and the feet bounds, and the motion from the grid (undamped only)."""
    damped_spring = co.damping is not None
    found = (
        _damped(sc, setup.model, geo, path, co, details)
        if damped_spring
        else _affine(sc, setup.model, geo, path, co, details, reuse)
    )
    opt, grid = sc.options, path.s
    interval, welded = found.interval, found.welded
    common = {
        "interval": interval,
        "welded": welded,
        "contacts": opt.stage2_contacts,
        "grid_s": grid,
        "robust": interval.robust if interval.feasible else None,
    }
    sdot0, why, scope = _chosen_sdot0(sc, interval, welded)
    feasible = scope == opt.stage2_contacts
    aff = found.law(sdot0**2) if sdot0 is not None else None
    if sdot0 is None or aff is None:
        return Stage2Result(feasible=False, reason=why, **common), found.on_grid
    w0 = sdot0**2
    t, s, sdot, duration = time_law(co, aff, w0, sc.sampling.rate_hz)
    if reuse is None or damped_spring:
        p = setup.path(s, sc)
        q4 = lumbar_spring(sc, p.q[:, 0], float(path.q[0, 0]), p.dq[:, 0] * sdot)
        pc = coefficients(setup.model, p, q4)
    else:  # the demand run: the path and eq. (25)'s coefficients from the grid (N-DR3)
        p, pc = path_at(path, co, s)
    sddot = _sddot(pc, s, sdot, aff)  # a damped spring's −c·θ̇4 inside C (N-J8)
    tau4 = pc.tau4_applied
    moved = _motion(sc, setup, full, geo, t, p, pc, sdot, sddot, tau4, open_loop, details)
    executable = feasible and scope == opt.stage2_contacts
    report = moved["feet"]
    if executable and report.leg_torque_ok is False:
        feasible = executable = False
        why = _leg_reason(sc, report)
    elif feasible:
        why = interval.reason
    return Stage2Result(
        feasible=feasible,
        reason=why,
        executable=executable,
        trajectory_scope=scope,
        sdot0=sdot0,
        duration=duration,
        **found.phase(w0, aff),
        **moved,
        **common,
    ), found.on_grid


def demand_motion(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel,
    grid_of: GridSolution,
    bounds: tuple[float, float],
    leg_torque_max: float | None,
) -> DemandMotion | None:
    """The sizing's demand run (``engine.pipeline.sizing_of``, MODEL.md N-DR3) under the
    passive time law of eq. (27) without damping, on the analysed step's grid solution
    ``grid_of``: ``stage2_solution`` of the scenario ``sc`` with the (τ5, f6) ``bounds`` in
    place of its own, no drive's speed limit, ``bounds.leg_torque_max = leg_torque_max``,
    ``details=False`` and ``open_loop=False``, reduced to what the sizing reads of it — the same
    steps, in the same arithmetic, as ``_passive_law`` with ``reuse`` and ``_motion``; of the
    feet report only the leg torques (``feet.holding_torques``), and those only with a
    ``leg_torque_max`` (the report computes them for nothing else without details). None
    when there is no trajectory."""
    path, co, geo = grid_of.path, grid_of.co, grid_of.geo
    assert co.damping is None and geo is not None
    model = setup.model
    interval, welded, aff = _demand_interval(sc, model, geo, path, co, grid_of, bounds)
    sdot0 = _chosen_sdot0(sc, interval, welded)[0]
    if sdot0 is None or aff is None:  # ``_affine``'s law is its aff at every w0
        return None
    t, s, sdot, _ = time_law(co, aff, sdot0**2, sc.sampling.rate_hz)
    if aff.singular is None:  # path_at, _sddot and _motion_terms in one call
        spring = np.zeros((0, 1)) if co.applied is None else np.reshape(co.applied, (-1, 1))
        grid = (path.q, path.dq, path.ddq, co.a, co.b, co.c)
        q, qd, qdd, tau, tau4 = _demand_terms(path.s, *grid, spring, s, sdot)
    else:
        p, pc = path_at(path, co, s)
        sddot = _sddot(pc, s, sdot, aff)
        qd, qdd, tau = _motion_terms(p.dq, p.ddq, pc.a, pc.b, pc.c, sdot, sddot)
        q, tau4 = p.q, pc.tau4_applied
    leg_tau = np.zeros((0, len(feet_mod.LEG_JOINTS)))
    if leg_torque_max is not None:
        arch = feet_mod.arch_load(model, geo, q, qd, qdd)
        leg_tau = feet_mod.holding_torques(full, geo, arch, q, qd, qdd, sc.stage2_ankles)
    return DemandMotion(t, tau4, tau[:, 1], tau[:, 2], qd, qdd, leg_tau)


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _demand_terms(
    grid: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    spring: np.ndarray,
    s: np.ndarray,
    sdot: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``demand_motion``'s motion off a regular path's grid (no saddle) at the samples s with
    the speeds ṡ (K,): the path q, q′, q″ and eq. (25)'s a, b, c (G, 3 each on ``grid``) and a
    spring's applied torque ``spring`` (G, 1; (0, 1) without: 0) linear between the grid's
    points (``path_at``), eq. (27)'s s̈ (``_eq27``) and the motion (``_motion_terms``): q, q̇, q̈,
    the efforts (K, 3 each) and the applied torque (K,). Compiled (numba): one call instead of
    ~15, in their arithmetic."""
    k = search(grid, s, False) - 1
    f = _fractions(grid, s, k)
    qs, dqs, ddqs = _between(q, k, f), _between(dq, k, f), _between(ddq, k, f)
    As, bs, cs = _between(a, k, f), _between(b, k, f), _between(c, k, f)
    if spring.shape[0]:
        tau4 = _between(spring, k, f)[:, 0].copy()
        C = cs[:, 0] - tau4
    else:
        tau4, C = np.zeros(s.size), cs[:, 0]
    sddot = _eq27(As[:, 0], bs[:, 0], C, sdot)[1]
    qd, qdd, tau = _motion_terms(dqs, ddqs, As, bs, cs, sdot, sddot)
    return qs, qd, qdd, tau, tau4


def _chosen_sdot0(
    sc: Scenario, interval: Interval, welded: Interval
) -> tuple[float | None, Reason, str | None]:
    """The ṡ0 of a passive law (A18, ``choose_sdot0``) in ``interval`` (under the contacts),
    why not, and the scope it holds in: the contacts', or, with none there under
    ``whole_body``, the legs-welded ṡ0 that shows what the plan demands (N15); None without."""
    opt = sc.options
    choice = 0.0 if opt.stage2_start == "rest" else opt.sdot0
    sdot0, why = choose_sdot0(interval, choice)
    if sdot0 is not None:
        return sdot0, why, opt.stage2_contacts
    if opt.stage2_contacts == "whole_body" and welded.feasible:
        sdot0, _ = choose_sdot0(welded, choice)
        if sdot0 is not None:
            return sdot0, why, "legs_welded"
    return None, why, None


def _sddot(pc: Coefficients, s: np.ndarray, sdot: np.ndarray, aff: Affine) -> np.ndarray:
    """Eq. (27)'s s̈ at the samples (``_eq27``); beside a saddle, where eq. (27) is 0/0, the
    law's ½ dw/ds instead."""
    w, sddot = _eq27(pc.A, pc.B, pc.C, sdot)
    if aff.singular is not None:
        sddot = 0.5 * np.gradient(w, s, edge_order=2)
    return sddot


@dataclass(frozen=True)
class _Found:
    """What a passive law's interval search hands on: the ``interval`` (under the contacts) and
    the ``welded`` one, ``law(w0)`` the solution of eq. (27) from w0 on the grid (an
    ``Affine``; None when there is none), ``phase(w0, aff)`` the phase-plane fields of the
    result (``w_lower`` …, ``P0``, ``Q0``) for the law ``aff`` = ``law(w0)`` and the
    ``on_grid`` solution (``engine.conflict``)."""

    interval: Interval
    welded: Interval
    law: Callable[[float], Affine | None]
    phase: Callable[[float, Affine], dict]
    on_grid: GridSolution


def _affine(
    sc: Scenario,
    model: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    details: bool,
    reuse: GridSolution | None = None,
    bounds: tuple[float, float] | None = None,
) -> _Found:
    """The exact interval along w = α w0 + β (or the saddle's single ṡ0), with the phase-plane
    band of its bounds; ``reuse``: eq. (27)'s solution, the w > 0 row and the feet bounds of an
    earlier run; ``bounds``: (τ5, f6) bounds in place of the scenario's, and then no drive's
    speed limit (the sizing's demand, N-DR3: the scenario's own bounds, ``demand_motion``)."""
    opt, grid = sc.options, path.s
    own_bounds = bounds is not None
    if bounds is None:
        bounds = (sc.bounds.tau5_max, sc.bounds.f6_max)
    method = METHODS[opt.method]
    reused = reuse.aff if reuse is not None else None
    sol = reused if reused is not None else path_solution(co)
    aff, act_b, speed_b, own_rows = None, [], [], None
    if isinstance(sol, Interval):  # a singular path without a saddle
        welded = sol
    else:
        aff, stall = sol, reuse.stall if reuse is not None and reused is not None else None
        act_b = actuator_bounds(aff, bounds, stall)  # the earlier run's w > 0 row (N-DR3)
        speed_b = [] if own_bounds else speed_bounds(sc, path, aff)  # the drives' (N-DR3)
        if aff.saddle is None:  # reduced once, for this interval and the one with the feet
            own_rows = bound_extrema(act_b + speed_b)
        welded = interval_of(co, aff, act_b + speed_b, rows=own_rows)
    welded = method.welded(co, bounds, welded)
    feet_b: list[Bound] = []
    feet_rows: RowExtrema | None = None
    interval = welded
    if aff is not None:
        if reuse is not None and reused is not None:  # its feet bounds (none when welded)
            extra, feet_rows = reuse.feet or None, reuse.feet_rows
        else:
            extra = CONTACTS[opt.stage2_contacts](sc, model, geo, path, co, aff)
        if extra is not None:
            feet_b = extra
            all_b = act_b + speed_b + feet_b
            rows = None
            if own_rows is not None:  # the feet's rows reduced once, kept for a rerun (N-DR3)
                if feet_rows is None:
                    feet_rows = bound_extrema(feet_b)
                rows = own_rows + feet_rows
            interval = method.narrow(interval_of(co, aff, all_b, rows=rows), welded)
        if details:  # the limits' times: only the full result's interval limits show them
            welded, interval = _timed(welded, aff, grid), _timed(interval, aff, grid)

    def phase(w0: float, aff: Affine) -> dict:
        out: dict = {"P0": aff.P[0], "Q0": aff.Q[0]}
        if not details:
            return out
        st = stacked_bounds(act_b + speed_b + feet_b, grid.size)  # the interval's bounds
        out["w_lower"], out["w_upper"] = band(*st, aff)
        n_act = len(st[0]) - len(feet_b)
        if feet_b:
            out["feet_lower"], out["feet_upper"] = band(st[0][n_act:], st[1][n_act:], aff)
        out["w_chosen"] = np.maximum(aff.alpha * w0 + aff.beta, 0.0)
        return out

    stall_rows = own_rows.head(1) if own_rows is not None and act_b else None
    on_grid = GridSolution(path, co, aff, feet_b, feet_rows, geo, act_b[:1], stall_rows)
    return _Found(interval, welded, lambda w0: aff, phase, on_grid)


def _demand_interval(
    sc: Scenario,
    model: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    reuse: GridSolution,
    bounds: tuple[float, float],
) -> tuple[Interval, Interval, Affine | None]:
    """``_affine(…, details=False, reuse, bounds)``'s interval, welded interval and law for the
    sizing's demand run, with the reductions of its rows the grid solution ``reuse`` already
    made taken from it: the w > 0 row's (``GridSolution.stall_rows``) beside the feet's, and
    the drive rows reduced from their P, R in one pass (``row_extrema``: ``bound_extrema``'s
    figures for rows from sample 0 on). ``_affine`` itself where ``reuse`` has no such
    reductions (a saddle's path, no law)."""
    aff = reuse.aff
    if aff is None or aff.saddle is not None or reuse.stall_rows is None:
        found = _affine(sc, model, geo, path, co, False, reuse, bounds)
        return found.interval, found.welded, found.law(0.0)
    method = METHODS[sc.options.method]
    drive_b, Pw, Rw = drive_bounds(aff, bounds)
    act_b = reuse.stall + drive_b  # ``actuator_bounds``' rows, no drive's speed limit
    parts = [reuse.stall_rows, row_extrema(Pw, Rw)]
    if reuse.feet:  # the feet's rows after them, joined once: the welded rows are its head
        parts.append(reuse.feet_rows if reuse.feet_rows is not None else bound_extrema(reuse.feet))
    rows = RowExtrema.join(*parts)
    own_rows = rows.head(len(act_b)) if reuse.feet else rows
    welded = method.welded(co, bounds, interval_of(co, aff, act_b, rows=own_rows))
    interval = welded
    if reuse.feet:
        interval = method.narrow(interval_of(co, aff, act_b + reuse.feet, rows=rows), welded)
    return interval, welded, aff


def _damped(
    sc: Scenario,
    model: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    details: bool,
) -> _Found:
    """A damped lumbar spring (N-J8): w(s; w0) integrated (``damped.solutions``) and the
    interval scanned and multisected (``damped.damped_interval``) under the drives' rows and,
    under ``whole_body``, the feet's; ``options.method = "shooting"`` searches eq. (28) with the
    damping for the welded interval. No phase-plane band (its edges are not w0 maps here)."""
    opt = sc.options
    bounds = (sc.bounds.tau5_max, sc.bounds.f6_max)
    on_grid = GridSolution(path, co, None, [], geo=geo)
    sing = _singularity(co)
    if sing is not None:  # no saddle construction with damping: A = 0 is singular
        bad = Interval(False, _singular_reason(co, sing), singular_s=sing)
        return _Found(bad, bad, lambda w0: None, lambda w0, aff: {}, on_grid)
    drives = actuator_constraints(co, bounds) + drive_speeds(sc, path)
    undamped, _ = exact_interval(replace(co, damping=None), bounds)
    top = 20.0 if not undamped.feasible or undamped.hi is None else max(20.0, 2 * undamped.hi)
    welded = METHODS[opt.method].welded(
        co, bounds, damped.damped_interval(co, reach.rows(drives), top)
    )
    interval = welded
    if opt.stage2_contacts == "whole_body":
        rows = reach.rows([*drives, feet_constraint(sc, model, geo, path)])
        interval = METHODS[opt.method].narrow(damped.damped_interval(co, rows, top), welded)

    def law(w0: float) -> Affine:
        w = damped.solutions(co, np.array([w0]))[0]
        zero = np.zeros_like(w)
        return Affine(zero, w, np.zeros((w.size, 2)), np.zeros((w.size, 2)), co=co)

    def phase(w0: float, aff: Affine) -> dict:
        return {"w_chosen": np.maximum(aff.beta, 0.0)} if details else {}

    return _Found(interval, welded, law, phase, on_grid)


def _leg_reason(sc: Scenario, report: feet_mod.FeetReport) -> Reason:
    peak = max(report.leg_peak[n] for n in feet_mod.HELD_JOINTS)
    limit = sc.bounds.leg_torque_max
    assert limit is not None
    return reason(
        "leg_torque_bound",
        f"holding the legs needs {peak:.4g} N·m at a knee or hip, above "
        f"bounds.leg_torque_max = {limit:.4g} N·m",
        explain.leg_torque(peak, limit),
    )


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _eq27(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, sdot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """w = ṡ² (ṡ·ṡ, numpy's square) and eq. (27)'s s̈ = −(B·w + C)/A (K,) along a time law ṡ
    (K,). Compiled (numba): one pass instead of five array operations."""
    w, sddot = np.empty(sdot.size), np.empty(sdot.size)
    for k in range(sdot.size):
        w[k] = sdot[k] * sdot[k]
        sddot[k] = -(B[k] * w[k] + C[k]) / A[k]
    return w, sddot


@njit(cache=True)
def _motion_terms(
    dq: np.ndarray,
    ddq: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    sdot: np.ndarray,
    sddot: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q̇ = q′ṡ, q̈ = q′s̈ + q″ṡ² and eq. (25)'s efforts a·s̈ + b·ṡ² + c (K, 3 each) of a time law
    ṡ, s̈ (K,) on the path's q′, q″ and coefficients a, b, c (K, 3); ṡ² as ṡ·ṡ (numpy's
    square). Compiled (numba): one pass instead of ~12 array operations, in their arithmetic."""
    K, n = dq.shape
    qd, qdd, tau = np.empty((K, n)), np.empty((K, n)), np.empty((K, n))
    for k in range(K):
        sd, sdd = sdot[k], sddot[k]
        w = sd * sd
        for j in range(n):
            qd[k, j] = dq[k, j] * sd
            qdd[k, j] = dq[k, j] * sdd + ddq[k, j] * w
            tau[k, j] = a[k, j] * sdd + b[k, j] * w + c[k, j]
    return qd, qdd, tau


def _motion(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel,
    geo: feet_mod.FeetGeometry,
    t: np.ndarray,
    p: Path,
    pc: Coefficients,
    sdot: np.ndarray,
    sddot: np.ndarray,
    tau4: np.ndarray,
    open_loop: bool,
    details: bool,
    sim: Callable[[np.ndarray], np.ndarray] | None = None,
) -> dict:
    """A time law's motion on the path ``p`` at the times ``t``: eq. (25) efforts with the
    applied lumbar torque ``tau4`` (K,) and its residual, the tip paths, eq. (29)'s open-loop
    simulation under (τ4, τ5, f6) (``sim(tau)`` the simulated q (K, 3) of the efforts ``tau``
    (K, 3) at ``t``; default eq. 29 on their cubic interpolant, ``simulate_states``: no q̈ is
    needed), the feet report and the stage 1 → 2 transition — the ``Stage2Result`` fields that
    every time law shares."""
    model = setup.model
    qd, qdd, tau = _motion_terms(p.dq, p.ddq, pc.a, pc.b, pc.c, sdot, sddot)
    tip_idx = np.array([model.index("tip")])
    tip_desired = tip_nominal = np.zeros((0, 2))
    if details and not open_loop:
        tip_desired = kinematics.positions(model, p.q, tip_idx)[:, 0]
    if details:
        nominal = np.clip(t, setup.plan.s0, setup.plan.sf)
        tip_nominal = np.stack([setup.plan.xc(nominal)[0], setup.plan.zc(nominal)[0]], axis=1)
    if open_loop:
        tau_in = tau.copy()
        tau_in[:, 0] = tau4  # what the lower-back joint applies (0 when passive)
        if sim is not None:
            sim_q = sim(tau_in)
        else:
            sim_q = simulate_states(model, t, CubicSpline(t, tau_in), p.q[0], qd[0])[:, :3]
        both = kinematics.positions(model, np.concatenate([p.q, np.nan_to_num(sim_q)]), tip_idx)
        tip_desired, tip_sim = np.split(both[:, 0], 2)  # planned and simulated, one evaluation
        err = np.hypot(*(tip_sim - tip_desired).T)
        tip_error = float(np.nanmax(err)) if np.isfinite(err).all() else float("inf")
        theta4_error: float | None = float(np.abs(sim_q[:, 0] - p.q[:, 0]).max())
    else:
        sim_q, tip_sim = np.full_like(p.q, np.nan), np.full_like(tip_desired, np.nan)
        tip_error = theta4_error = None
    legs = details or sc.bounds.leg_torque_max is not None  # the leg torques: shown or checked
    report = feet_mod.feet_report(
        full,
        geo,
        feet_mod.arch_load(model, geo, p.q, qd, qdd, trig=pc.trig),
        p.q,
        qd,
        qdd,
        sc.bounds.leg_torque_max,
        legs=legs,
        ankles=sc.stage2_ankles,
    )
    jump = None
    if details and setup.qd_full_final is not None:
        after = np.zeros(9)
        after[3:6] = qd[0]
        tip_v = kinematics.velocities(model, p.q[-1], qd[-1], tip_idx)[0, 0]
        jump = transition(full, setup.q_full_final, setup.qd_full_final, after, tip_v)
    return {
        "t": t,
        "s": p.s,
        "sdot": sdot,
        "sddot": sddot,
        "q": p.q,
        "qd": qd,
        "qdd": qdd,
        "tau4": tau4,
        "tau4_residual": tau[:, 0] - tau4,
        "tau5": tau[:, 1],
        "f6": tau[:, 2],
        "tip_desired": tip_desired,
        "tip_nominal": tip_nominal,
        "tip_simulated": tip_sim,
        "theta4_simulated": sim_q[:, 0],
        "tip_error_max": tip_error,
        "theta4_error_max": theta4_error,
        "feet": report,
        "transition": jump,
    }


def _free_law(
    sc: Scenario,
    setup: Stage2Setup,
    full: ChainModel,
    geo: feet_mod.FeetGeometry,
    path: Path,
    co: Coefficients,
    *,
    open_loop: bool,
    details: bool,
    reuse: GridSolution | None = None,
    topp: tuple[Path, Coefficients] | None = None,
) -> tuple[Stage2Result, GridSolution]:
    """θ4 actuated (N-J5): the time law is free. The minimum swing time from rest to rest
    (TOPP-RA on ``sampling.topp_grid`` points, ``engine.stage2.reachability``), then the law —
    ``rest_to_rest`` over T_crutch or ``time_optimal`` — checked against every constraint on
    the full path grid. ``reuse`` adds nothing here (the path and coefficients it shares come in
    as ``path`` and ``co``): the reachability pass depends on the bounds and is redone.
    ``topp``: the path and its coefficients on the TOPP grid, if already evaluated."""
    opt, model = sc.options, setup.model
    grid = path.s

    if topp is None:
        tg = np.linspace(grid[0], grid[-1], sc.sampling.topp_grid)
        tp = setup.path(tg, sc)
        topp = tp, coefficients(model, tp)
    tp, tco = topp
    tg = tp.s
    # the feet on both grids at once (their rule's cost is mostly per call)
    feet = (
        feet_constraints(sc, model, geo, [tp, path]) if opt.stage2_contacts == "whole_body" else []
    )

    def constraints(c: Coefficients, p: Path, on: int) -> list[Constraint]:
        out = actuator_constraints(c, (sc.bounds.tau5_max, sc.bounds.f6_max))
        out.append(lumbar_constraint(c, float(sc.joints.lumbar.torque_max or 0.0)))
        out += feet[on : on + 1]  # on: 0 the TOPP grid, 1 the full grid
        return out + drive_speeds(sc, p)  # the drives' speed limits (N-DR3)

    t_rows = reach.rows(constraints(tco, tp, 0))
    seg = reach.segments(tg, t_rows)
    lo, hi, empty = reach.controllable_sets(tg, t_rows, seg)
    min_duration = None
    if empty is None and lo[0] <= 0.0:
        x_opt, u_opt = reach.time_optimal(tg, t_rows, hi, seg)
        min_duration = reach.duration(tg, x_opt)
    on_grid = GridSolution(path, co, None, [], geo=geo)
    law = opt.stage2_time_law
    common = {"contacts": opt.stage2_contacts, "grid_s": grid, "time_law": law}
    common["min_duration_s"] = min_duration
    if law == "time_optimal" and min_duration is None:
        where = tg[empty] if empty is not None else tg[0]
        why = reason(
            "swing_infeasible",
            f"no crutch swing from rest to rest meets every constraint: the controllable set "
            f"is empty from s = {where:.4f} s back to the start",
        )
        return Stage2Result(False, why, _no_interval(why), _no_interval(why), **common), on_grid
    sim = None  # the cubic law's efforts are smooth: eq. (29) on their interpolant
    if law == "rest_to_rest":
        t, s, sdot, sddot = _cubic_law(grid[0], grid[-1], sc.gait.T_crutch, sc.sampling.rate_hz)
        x_g, u_g = _cubic_on_path(grid, sc.gait.T_crutch)
        p = setup.path(s, sc)
        pc = coefficients(model, p)
    else:
        t, s, sdot, sddot = _segments_law(tg, x_opt, u_opt, sc.sampling.rate_hz)
        sim, p, pc = _segments_simulation(sc, setup, tg, x_opt, u_opt, t, s)
        k = np.clip(np.searchsorted(tg, grid, side="right") - 1, 0, tg.size - 2)
        u_g = u_opt[k]
        x_g = x_opt[k] + 2.0 * u_g * (grid - tg[k])
    g_rows = reach.rows(constraints(co, path, 1))
    excess = reach.violations(g_rows, u_g, x_g)
    scale = np.abs(g_rows.gamma).max(axis=0) + 1e-300
    rel = excess / scale  # (K, R): > 0 violated, relative to each row's largest bound term
    stall = [i for i, row in enumerate(g_rows.rows) if row.code == "crutch_stalls"]
    rel[np.ix_([0, -1], stall)] = -np.inf  # a swing from rest to rest: w = 0 at both ends
    j = int(np.argmax(rel.max(axis=0)))
    k_bad = int(np.argmax(rel[:, j]))
    worst = float(rel[k_bad, j])
    tol = TOPP_TOLERANCE if law == "time_optimal" else 1e-9
    feasible = worst <= tol
    duration = float(t[-1])
    if feasible:
        why = reason("feasible", f"feasible: a {law} swing of {duration:.3f} s")
    elif law == "rest_to_rest" and min_duration is not None and duration < min_duration:
        why = reason(
            "swing_too_fast",
            f"a rest-to-rest swing of {duration:.3f} s (gait.crutch_fraction × T_c) is faster "
            f"than the fastest one every constraint allows, {min_duration:.3f} s",
        )
    else:
        row = g_rows.rows[j]
        frac = (grid[k_bad] - grid[0]) / (grid[-1] - grid[0])
        code = row.code if row.code != "crutch_stalls" else "swing_infeasible"
        none = "; no rest-to-rest swing of any duration meets every constraint"
        why = reason(
            code,
            f"the {law} swing of {duration:.3f} s violates {row.constraint} at "
            f"s = {grid[k_bad]:.4f} s ({100 * frac:.0f} % of the path) by {worst:.3g} of its "
            f"bound{none if min_duration is None else ''}",
        )
    tau4 = pc.a[:, 0] * sddot + pc.b[:, 0] * sdot**2 + pc.c[:, 0]  # the motor's, eq. (25)
    moved = _motion(sc, setup, full, geo, t, p, pc, sdot, sddot, tau4, open_loop, details, sim)
    report = moved["feet"]
    if feasible and report.leg_torque_ok is False:
        feasible, why = False, _leg_reason(sc, report)
    iv = _no_interval(why, feasible)
    return Stage2Result(
        feasible=feasible,
        reason=why,
        interval=iv,
        welded=iv,
        executable=feasible,
        trajectory_scope=opt.stage2_contacts,
        sdot0=0.0,
        duration=duration,
        law_slack=tol - worst,  # ≥ 0 exactly when every row holds within the tolerance
        **moved,
        **common,
    ), on_grid


#: The time-optimal law rides its constraints; interpolated from the TOPP-RA grid onto the full
#: grid it may exceed a row by this fraction of the row's largest bound term (N-J5).
TOPP_TOLERANCE = 1e-3


def _no_interval(why: Reason, feasible: bool = False) -> Interval:
    """The ṡ0 "interval" of a free time law: it starts from rest, ṡ0 = 0 (N-J5)."""
    if feasible:
        return Interval(True, why, 0.0, 0.0, robust=True, w_lo=0.0, w_hi=0.0)
    return Interval(False, why)


def _cubic_law(
    s0: float, sf: float, T: float, rate_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rest to rest over T (N-J4): s = s0 + L(3τ² − 2τ³), τ = t/T — ṡ = 0 at both ends and
    s̈(0) = 6L/T² > 0, so lift-off at t0 is the actuators' decision."""
    n = min(max(int(round(T * rate_hz)) + 1, Sampling.MIN_SAMPLES), Sampling.MAX_SAMPLES)
    t = np.linspace(0.0, T, n)
    tau, L = t / T, sf - s0
    s = s0 + L * (3 * tau**2 - 2 * tau**3)
    return t, np.clip(s, s0, sf), 6 * L / T * (tau - tau**2), 6 * L / T**2 * (1 - 2 * tau)


def _cubic_on_path(grid: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """The cubic law's x = ṡ², u = s̈ at the path samples ``grid`` (τ(s) inverted on a fine
    table of the monotone cubic)."""
    tau = np.linspace(0.0, 1.0, 20001)
    L = grid[-1] - grid[0]
    frac = (grid - grid[0]) / L
    tau_s = np.interp(frac, 3 * tau**2 - 2 * tau**3, tau)
    return (6 * L / T * (tau_s - tau_s**2)) ** 2, 6 * L / T**2 * (1 - 2 * tau_s)


def _segment_times(s: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ṡ_k = √x_k (K,) and the times t_k (K,) at which a law with u constant on each grid
    segment reaches the samples ``s`` (exact for x linear in s between them)."""
    r = np.sqrt(np.maximum(x, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(r[1:] + r[:-1] > 0, 2 * np.diff(s) / (r[1:] + r[:-1]), 0.0)
    return r, np.concatenate([[0.0], np.cumsum(dt)])


def _on_segments(
    s: np.ndarray, r: np.ndarray, u: np.ndarray, k: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s, ṡ, s̈ at the times h after the start of segments k: s = s_k + ṡ_k h + ½u_k h²."""
    sd = np.maximum(r[k] + u[k] * h, 0.0)
    return np.clip(s[k] + r[k] * h + 0.5 * u[k] * h**2, s[0], s[-1]), sd, u[k]


def _segments_law(
    s: np.ndarray, x: np.ndarray, u: np.ndarray, rate_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """s(t), ṡ, s̈ at ``rate_hz`` of a law with u constant on each grid segment: there
    s = s_k + ṡ_k τ + ½u_k τ² exactly (τ the time since s_k)."""
    r, tk = _segment_times(s, x)
    n = min(max(int(round(tk[-1] * rate_hz)) + 1, Sampling.MIN_SAMPLES), Sampling.MAX_SAMPLES)
    t = np.linspace(0.0, tk[-1], n)
    k = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, s.size - 2)
    return (t, *_on_segments(s, r, u, k, t - tk[k]))


def _segments_simulation(
    sc: Scenario,
    setup: Stage2Setup,
    s: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    t: np.ndarray,
    s_out: np.ndarray,
) -> tuple[Callable[[np.ndarray], np.ndarray], Path, Coefficients]:
    """Eq. (29) for the law with u constant on each segment of the grid ``s`` (the time-optimal
    law, N-J5), q at the output times ``t``: its efforts jump wherever u does, so the simulation
    steps from segment end to segment end (a long segment in equal steps of at most two output
    intervals) with the law's exact efforts at every stage time (``simulate_steps``), instead
    of an interpolant of the samples that an adaptive integrator would resolve jump by jump, and
    q at ``t`` is the cubic Hermite interpolant of the nodes' (q, q̇) (MODEL.md N-J9). The
    returned callable ignores the sampled efforts it is handed (they are these at ``t``). The
    path and its coefficients at the output samples ``s_out`` come back with it: one path
    evaluation serves both."""
    r, tk = _segment_times(s, x)
    h_max = 2.0 * (t[-1] - t[0]) / max(t.size - 1, 1)
    parts = np.maximum(np.ceil(np.diff(tk) / h_max).astype(int), 1)
    k = np.repeat(np.arange(tk.size - 1), parts)
    first = np.repeat(np.cumsum(parts) - parts, parts)
    frac = (np.arange(k.size) - first) / parts[k]  # each step's start within its segment
    h = np.diff(tk)[k] / parts[k]
    off = (frac * np.diff(tk)[k])[:, None] + h[:, None] * np.array([0.0, 0.5, 1.0])
    sv, sd, sdd = _on_segments(s, r, u, np.repeat(k, 3), off.ravel())
    # a step's end is the next one's start; the output samples join the same evaluation
    at, back = np.unique(np.concatenate([sv, s_out]), return_inverse=True)
    back, out = back[: sv.size], back[sv.size :]
    p = setup.path(at, sc)
    pc = coefficients(setup.model, p)
    p_out = Path(s_out, p.q[out], p.dq[out], p.ddq[out])
    pc_out = Coefficients(s_out, pc.a[out], pc.b[out], pc.c[out])
    a, b, c = pc.a[back], pc.b[back], pc.c[back]
    tau = a * sdd[:, None] + b * (sd**2)[:, None] + c  # eq. (25), all three efforts
    nodes = np.concatenate([tk[k] + off[:, 0], tk[-1:]])

    def sim(_tau: np.ndarray) -> np.ndarray:
        x0 = np.concatenate([p.q[back[0]], p.dq[back[0]] * sd[0]])
        states = simulate_steps(setup.model, nodes, tau.reshape(-1, 3, 3), x0)
        q, qd = states[:, :3], states[:, 3:]
        return CubicHermiteSpline(nodes, q, qd)(np.clip(t, nodes[0], nodes[-1]))

    return sim, p_out, pc_out


#: ``options.stage2_time_law`` → how stage 2 is timed (N-J4).
TIME_LAWS: dict[str, Callable[..., tuple[Stage2Result, GridSolution]]] = {
    "passive": _passive_law,
    "rest_to_rest": _free_law,
    "time_optimal": _free_law,
}
