"""Crutch lift-off at the start of stage 2 checked with a real MuJoCo tip–ground contact.

At the stage-2 start pose (legs and pelvis frozen at the stage-1 final pose, θ4, θ5, d6 from
it, q̇ = 0) a constant (τ5, f6) is applied with τ4 = 0 for a short window. The tip sphere
touches the ground plane (friction μ = ``friction.mu_crutch``, elliptic cone, stiff
solref/solimp, ``engine.export``). A point *separates* when, at the end of the window, the
tip has risen by more than ``rise_tol`` and the contact has pushed at no step of the window's
second half (a chattering, sliding tip hops up to ~3e-5 m at dt = 1e-5 s between contact
impulses; a separated tip has no contact force at all). MuJoCo's instantaneous normal force at
t = 0 (``mj_forward``) is recorded too.

The engine's permissible region (eq. 32, A20) is an intersection of half-planes
a·τ5 + b·f6 + c ≤ 0, given as dicts ``{"mode", "a", "b", "c"}``; inside it the engine
predicts separation. Distances are measured in bound-normalised coordinates
(τ5/tau5_max, f6/f6_max): signed, negative inside the region, exact (nearest point of the
polygon, not clipped to the bound box).

Beside eq. (32) the engine has a Coulomb mode-consistency map (``engine.region.ContactModes``,
MODEL.md N13): the tip must separate where no contact mode is consistent. Its separating set
is the complement of a union of convex polygons (one per mode), and
``consistency_distance`` measures the same signed distance to its boundary (negative where
the map predicts separation).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from ..params import Scenario
from ..region import Inequality, clip_polygon
from ..stage1 import stage1_motion
from .mj import dynamics_terms, load, set_state, site_jacobian
from .report import Check, Report

JOINTS = ("theta4", "theta5", "d6")
#: Contact experiment settings (see docs/verification.md).
TIMESTEP = 1e-5
WINDOW = 0.005
#: A separating tip must rise this much in the window [m] (an upward acceleration ≳ 1.6 m/s²).
#: Fast sliding in MuJoCo's soft convex contact makes the tip chatter/hover by up to ~3e-5 m
#: (dt-dependent) without leaving the ground; those hops end in contact impulses, which the
#: second test (no pushing contact in the window's second half) catches.
RISE_TOL = 2e-5
#: The band (bound-normalised) around either lift-off boundary within which MuJoCo may
#: disagree: ``BAND_FACTOR`` × ``detector_resolution``, at least ``LIFTOFF_BAND``. For the
#: paper's scenario the resolution is 0.0024, so the band is 0.01.
LIFTOFF_BAND = 0.01
BAND_FACTOR = 4.0


@dataclass(frozen=True)
class LiftoffExperiment:
    """MuJoCo's answer at G points: ``tau5``, ``f6`` (G,); ``separated`` (G,) bool;
    ``normal_force0`` (G,) [N] at t = 0; ``rise`` (G,) tip height change at the window's end
    [m]; ``slide`` (G,) tip x change [m]; ``normal_force_end`` (G,) [N]; ``contact_steps``
    (G,) steps of the window's second half at which the contact pushed."""

    tau5: np.ndarray
    f6: np.ndarray
    separated: np.ndarray
    normal_force0: np.ndarray
    rise: np.ndarray
    slide: np.ndarray
    normal_force_end: np.ndarray
    contact_steps: np.ndarray | None = None


def _pushing(data: mujoco.MjData) -> bool:
    """Whether a contact carried a positive normal force in the last step (the normal is the
    first constraint row of each contact)."""
    return data.ncon > 0 and bool(np.any(data.efc_force[data.contact.efc_address[: data.ncon]] > 0))


def _normal_force(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    out = np.zeros(6)
    total = 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, out)
        total += out[0]  # normal component, contact frame
    return total


def liftoff_experiment(
    sc: Scenario,
    tau5: np.ndarray,
    f6: np.ndarray,
    *,
    legs: np.ndarray | None = None,
    pose: np.ndarray | None = None,
    window: float = WINDOW,
    timestep: float = TIMESTEP,
    rise_tol: float = RISE_TOL,
) -> LiftoffExperiment:
    """Apply each (τ5[i], f6[i]) from rest for ``window`` s (``implicitfast``, ``timestep``).

    ``legs`` (θ1l, θ2l, θ3l) and ``pose`` (θ4, θ5, d6) default to the stage-1 final pose.
    Separation: rise > ``rise_tol``, no pushing contact in the second half of the window and
    none at its end (module doc)."""
    tau5 = np.atleast_1d(np.asarray(tau5, dtype=float))
    f6 = np.atleast_1d(np.asarray(f6, dtype=float))
    if tau5.shape != f6.shape or tau5.ndim != 1:
        raise ValueError(f"tau5 and f6 must be equal 1-D arrays, got {tau5.shape} and {f6.shape}")
    if legs is None or pose is None:
        qf = stage1_motion(sc).q[-1]
        legs = qf[:3] if legs is None else legs
        pose = qf[3:6] if pose is None else pose
    model, data = load(
        sc, frozen_legs=np.asarray(legs, dtype=float), timestep=timestep, integrator="implicitfast"
    )
    a5, a6 = model.actuator("tau5").id, model.actuator("f6").id
    sid = model.site("crutch_tip").id
    steps = max(1, int(round(window / timestep)))
    G = len(tau5)
    sep = np.zeros(G, dtype=bool)
    fn0, rise, slide, fn1 = (np.zeros(G) for _ in range(4))
    pushes = np.zeros(G, dtype=int)
    half = steps // 2
    for i in range(G):
        mujoco.mj_resetData(model, data)
        set_state(model, data, np.asarray(pose, dtype=float), np.zeros(3), JOINTS)
        data.ctrl[a5], data.ctrl[a6] = tau5[i], f6[i]
        mujoco.mj_forward(model, data)
        fn0[i] = _normal_force(model, data)
        x0, z0 = data.site_xpos[sid][[0, 2]]
        for _ in range(half):
            mujoco.mj_step(model, data)
        for _ in range(steps - half):
            mujoco.mj_step(model, data)
            pushes[i] += _pushing(data)
        mujoco.mj_forward(model, data)
        x1, z1 = data.site_xpos[sid][[0, 2]]
        fn1[i] = _normal_force(model, data)
        rise[i], slide[i] = z1 - z0, x1 - x0
        sep[i] = rise[i] > rise_tol and fn1[i] <= 0.0 and pushes[i] == 0
    return LiftoffExperiment(tau5, f6, sep, fn0, rise, slide, fn1, pushes)


def detector_resolution(
    sc: Scenario,
    *,
    legs: np.ndarray | None = None,
    pose: np.ndarray | None = None,
    window: float = WINDOW,
    rise_tol: float = RISE_TOL,
) -> float:
    """Bound-normalised distance from the line a_n(τ5, f6) = 0 at which ``liftoff_experiment``
    first sees a separation: a_min / |∇a_n|, with a_min = 2·rise_tol/window² (1.6 m/s²) and
    a_n = W_n M⁻¹ (E u − C − G) the tip's normal acceleration without contact at rest, from
    MuJoCo's own M, C + G and tip Jacobian (stage-2 model) and ∇ in (τ5/tau5_max, f6/f6_max).
    Where a contact mode is consistent (the paper's scenario: a_n ≤ 0, MODEL.md N13) the tip
    stays down, so this is the detector's blind band on the separating side."""
    if legs is None or pose is None:
        qf = stage1_motion(sc).q[-1]
        legs = qf[:3] if legs is None else legs
        pose = qf[3:6] if pose is None else pose
    model, data = load(sc, frozen_legs=np.asarray(legs, dtype=float))
    pose = np.asarray(pose, dtype=float)[None]
    M, _, _ = dynamics_terms(model, data, pose, np.zeros_like(pose), JOINTS)
    _, W = site_jacobian(model, data, pose, "crutch_tip", JOINTS)
    grad = np.linalg.solve(M[0], np.eye(3)[:, 1:]).T @ W[0, 1]  # ∂a_n/∂(τ5, f6)
    grad = grad * np.array([sc.bounds.tau5_max, sc.bounds.f6_max])
    return float(2 * rise_tol / window**2 / np.linalg.norm(grad))


def liftoff_band(sc: Scenario, **kw: Any) -> float:
    """max(``LIFTOFF_BAND``, ``BAND_FACTOR`` × ``detector_resolution(sc, **kw)``)."""
    return max(LIFTOFF_BAND, BAND_FACTOR * detector_resolution(sc, **kw))


def _affine_row(f: tuple[np.ndarray, float], sign: float, scale: np.ndarray) -> np.ndarray:
    """``sign``·f(u) ≤ 0 for u = scale·x as a row (a, b, c) in normalised coordinates x."""
    k, k0 = f
    return sign * np.array([k[0] * scale[0], k[1] * scale[1], k0], dtype=float)


def mode_halfplanes(modes: Any, scale: tuple[float, float] = (1.0, 1.0)) -> dict[str, np.ndarray]:
    """Each contact mode's Coulomb-consistent set as half-planes (m, 3), rows (a, b, c) with
    a·x + b·y + c ≤ 0 in (τ5/scale[0], f6/scale[1]) (the closure of
    ``ContactModes.consistent``): stick λn ≥ 0, ±λt − μλn ≤ 0; slip σ λn ≥ 0, σ·a_t ≥ 0."""
    sc = np.asarray(scale, dtype=float)
    mu = float(modes.mu)
    lt, ln = modes.stick_lt, modes.stick_ln
    out = {
        "stick": np.array(
            [
                _affine_row(ln, -1.0, sc),
                _affine_row((lt[0] - mu * ln[0], lt[1] - mu * ln[1]), 1.0, sc),
                _affine_row((-lt[0] - mu * ln[0], -lt[1] - mu * ln[1]), 1.0, sc),
            ]
        )
    }
    for sigma, name in ((1.0, "slip+"), (-1.0, "slip-")):
        if sigma in modes.slip_ln:
            out[name] = np.array(
                [
                    _affine_row(modes.slip_ln[sigma], -1.0, sc),
                    _affine_row(modes.slip_at[sigma], -sigma, sc),
                ]
            )
    return out


def _union_boundary(sets: list[np.ndarray], extent: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Segments (A, B) of the boundary of the union of the convex sets {x : H x ≤ 0} (rows
    of ``sets``), each first clipped to the square |x|, |y| ≤ ``extent``. Every polygon edge
    is split where another set's line crosses it; a piece is kept unless both sides of its
    midpoint lie in the union (a seam between two modes, e.g. stick | slip at |λt| = μλn)."""
    box = np.array([[1, 0, -extent], [-1, 0, -extent], [0, 1, -extent], [0, -1, -extent]], float)
    sets = [np.vstack([H, box]) for H in sets]
    polys = []
    for H in sets:
        P = np.array([[-extent, -extent], [extent, -extent], [extent, extent], [-extent, extent]])
        for row in H:
            P = clip_polygon(P, Inequality("row", *map(float, row)))
        polys.append(P)
    eps = 1e-9 * extent

    def in_union(x: np.ndarray) -> bool:
        return any(
            bool(np.all(H[:, :2] @ x + H[:, 2] <= 0))
            for H, P in zip(sets, polys, strict=True)
            if len(P)
        )

    lines = np.vstack(sets)
    pieces = []
    for P in polys:
        if len(P) < 3:
            continue
        for i in range(len(P)):
            A, B = P[i], P[(i + 1) % len(P)]
            d = B - A
            length = float(np.hypot(*d))
            if length <= eps:
                continue
            hA, hB = lines[:, :2] @ A + lines[:, 2], lines[:, :2] @ B + lines[:, 2]
            cross = (hA * hB < 0) & (np.abs(hA - hB) > 0)
            ts = np.unique(np.concatenate([[0.0, 1.0], hA[cross] / (hA[cross] - hB[cross])]))
            nrm = np.array([-d[1], d[0]]) / length
            for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
                if (t1 - t0) * length <= eps:
                    continue
                m = A + 0.5 * (t0 + t1) * d
                if not (in_union(m + 1e3 * eps * nrm) and in_union(m - 1e3 * eps * nrm)):
                    pieces.append((A + t0 * d, A + t1 * d))
    return pieces


def consistency_distance(
    modes: Any,
    tau5: np.ndarray,
    f6: np.ndarray,
    scale: tuple[float, float] = (1.0, 1.0),
    *,
    extent: float = 10.0,
) -> np.ndarray:
    """Signed Euclidean distance (G,) of the points to the boundary of the mode-consistency
    map's separating set (where no contact mode of ``modes``, an
    ``engine.region.ContactModes``, is consistent), in coordinates (τ5/scale[0], f6/scale[1]):
    negative where the map predicts separation. Exact for the union of the modes' convex
    sets within |x|, |y| ≤ ``extent`` (the square's own edges count as boundary, so
    distances are capped near ``extent`` − |x|)."""
    sets = list(mode_halfplanes(modes, scale).values())
    pieces = _union_boundary(sets, extent)
    P = np.stack(
        [np.asarray(tau5, dtype=float) / scale[0], np.asarray(f6, dtype=float) / scale[1]], axis=-1
    )
    if not pieces:
        dist = np.full(len(P), np.inf)
    else:
        A = np.array([a for a, _ in pieces])
        D = np.array([b for _, b in pieces]) - A
        rel = P[:, None, :] - A[None]
        t = np.clip(np.einsum("gkc,kc->gk", rel, D) / np.einsum("kc,kc->k", D, D), 0.0, 1.0)
        dist = np.linalg.norm(rel - t[..., None] * D[None], axis=-1).min(axis=1)
    sep = np.asarray(modes.separates(P[:, 0] * scale[0], P[:, 1] * scale[1]), dtype=bool)
    return np.where(sep, -dist, dist)


def _field(ineq: Any, key: str) -> Any:
    return ineq[key] if isinstance(ineq, Mapping) else getattr(ineq, key)


def _as_halfplanes(inequalities: Sequence[Any]) -> tuple[list[str], np.ndarray]:
    """Rows (a, b, c) of dicts ``{mode, a, b, c}`` or objects with those attributes
    (``engine.region.Inequality``)."""
    if len(inequalities) == 0:
        raise ValueError("inequalities: need at least one {mode, a, b, c}")
    modes, rows = [], []
    for k, ineq in enumerate(inequalities):
        try:
            rows.append(
                [float(_field(ineq, "a")), float(_field(ineq, "b")), float(_field(ineq, "c"))]
            )
        except (KeyError, AttributeError, TypeError, ValueError) as exc:
            raise ValueError(f"inequalities[{k}] must have numeric a, b, c; got {ineq!r}") from exc
        try:
            modes.append(str(_field(ineq, "mode")))
        except (KeyError, AttributeError):
            modes.append(str(k))
    return modes, np.array(rows)


def region_distance(
    inequalities: Sequence[Any],
    tau5: np.ndarray,
    f6: np.ndarray,
    scale: tuple[float, float] = (1.0, 1.0),
) -> np.ndarray:
    """Signed Euclidean distance (G,) of the points to the boundary of the region
    {u : a·τ5 + b·f6 + c ≤ 0 for all rows}, in coordinates (τ5/scale[0], f6/scale[1]):
    negative inside, +inf outside an empty region. Exact for a convex polygon (possibly
    unbounded): inside, the nearest line; outside, the nearest feasible line projection or
    vertex."""
    _, H = _as_halfplanes(inequalities)
    A = H[:, :2] * np.asarray(scale, dtype=float)  # rows in normalised coordinates
    norm = np.linalg.norm(A, axis=1)
    if np.any(norm == 0):
        raise ValueError("inequalities: a row with a = b = 0 has no boundary")
    A, c = A / norm[:, None], H[:, 2] / norm
    P = np.stack(
        [np.asarray(tau5, dtype=float) / scale[0], np.asarray(f6, dtype=float) / scale[1]], axis=-1
    )
    s = P @ A.T + c  # signed distances to each line (G, m)
    out = s.max(axis=1)
    feas_tol = 1e-12

    def feasible(x: np.ndarray) -> bool:
        return bool(np.all(A @ x + c <= feas_tol))

    verts = []
    for i, j in itertools.combinations(range(len(A)), 2):
        Mij = A[[i, j]]
        if abs(np.linalg.det(Mij)) > 1e-14:
            v = np.linalg.solve(Mij, -c[[i, j]])
            if feasible(v):
                verts.append(v)
    for g in np.flatnonzero(out > 0):
        p = P[g]
        cands = [np.linalg.norm(p - v) for v in verts]
        for i in range(len(A)):
            foot = p - s[g, i] * A[i]
            if feasible(foot):
                cands.append(abs(s[g, i]))
        out[g] = min(cands) if cands else np.inf
    return out


@dataclass(frozen=True)
class LiftoffComparison:
    """Engine vs MuJoCo at G grid points. ``predicted``/``observed`` (G,) bool (separation by
    the eq. (32) region / by MuJoCo); ``distance`` (G,) signed bound-normalised distance to the
    region's boundary (negative inside); ``agreement`` the fraction of equal answers;
    ``disagreements`` one dict per differing point; ``experiment`` MuJoCo's raw data;
    ``report`` a summary. With the engine's ``ContactModes``: ``consistency`` (G,) bool
    (no mode consistent: the map predicts separation), ``consistency_distance`` (G,) (negative
    where it predicts separation), ``consistency_agreement`` and
    ``consistency_disagreements`` likewise (None/() without modes)."""

    predicted: np.ndarray
    observed: np.ndarray
    distance: np.ndarray
    agreement: float
    disagreements: tuple[dict[str, float], ...]
    experiment: LiftoffExperiment
    report: Report
    consistency: np.ndarray | None = None
    consistency_distance: np.ndarray | None = None
    consistency_agreement: float | None = None
    consistency_disagreements: tuple[dict[str, float], ...] = ()


def bound_grid(sc: Scenario, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The n × n grid of the bound box |τ5| ≤ tau5_max, |f6| ≤ f6_max as point lists (n²,),
    f6-major (point k = (f6 index k // n, τ5 index k % n), the layout of
    ``RegionResult.grid_separates``)."""
    b = sc.bounds
    T, F = np.meshgrid(np.linspace(-b.tau5_max, b.tau5_max, n), np.linspace(-b.f6_max, b.f6_max, n))
    return T.ravel(), F.ravel()


def _disagreements(
    tau5: np.ndarray,
    f6: np.ndarray,
    predicted: np.ndarray,
    exp: LiftoffExperiment,
    dist: np.ndarray,
    other: np.ndarray | None,
) -> tuple[dict[str, float], ...]:
    out = []
    for i in np.flatnonzero(predicted != exp.separated):
        d = {
            "tau5": float(tau5[i]),
            "f6": float(f6[i]),
            "predicted": bool(predicted[i]),
            "observed": bool(exp.separated[i]),
            "distance": float(dist[i]),
            "normal_force0": float(exp.normal_force0[i]),
            "rise": float(exp.rise[i]),
        }
        if other is not None:
            d["other_distance"] = float(other[i])
        out.append(d)
    return tuple(out)


def compare_liftoff(
    sc: Scenario,
    inequalities: Sequence[Any],
    *,
    modes: Any = None,
    tau5: np.ndarray | None = None,
    f6: np.ndarray | None = None,
    n: int = 11,
    band: float | None = None,
    **experiment: Any,
) -> LiftoffComparison:
    """Grid the bound box (``bound_grid``, n × n points, unless ``tau5``/``f6`` point lists are
    given), run ``liftoff_experiment`` and compare with the engine's eq. (32) half-planes and,
    if ``modes`` (an ``engine.region.ContactModes``) is given, with its mode-consistency map.

    Checks (informational): the disagreement fraction of each; the disagreements farther than
    ``band`` (bound-normalised) from that prediction's boundary; and points inside the eq. (32)
    region by more than ``band`` where MuJoCo's tip stays down (eq. 32 is sufficient for
    separation, so this should be 0; outside the region it may legitimately be wrong,
    MODEL.md N13). ``band`` defaults to ``liftoff_band`` (0.01 for the paper's scenario).
    In the disagreement dicts ``distance`` is to the boundary of the prediction that
    disagrees, ``other_distance`` to the other one's."""
    b = sc.bounds
    if band is None:
        keys = ("legs", "pose", "window", "rise_tol")
        band = liftoff_band(sc, **{k: v for k, v in experiment.items() if k in keys})
    scale = (b.tau5_max, b.f6_max)
    if tau5 is None or f6 is None:
        tau5, f6 = bound_grid(sc, n)
    _, H = _as_halfplanes(inequalities)
    tau5, f6 = np.asarray(tau5, dtype=float), np.asarray(f6, dtype=float)
    predicted = np.all(np.outer(tau5, H[:, 0]) + np.outer(f6, H[:, 1]) + H[:, 2] <= 0, axis=1)
    exp = liftoff_experiment(sc, tau5, f6, **experiment)
    dist = region_distance(inequalities, tau5, f6, scale)
    agree = predicted == exp.separated
    cons = cdist = None
    if modes is not None:
        cons = np.asarray(modes.separates(tau5, f6), dtype=bool)
        cdist = consistency_distance(modes, tau5, f6, scale)
    dis = _disagreements(tau5, f6, predicted, exp, dist, cdist)
    stays_down = predicted & ~exp.separated & (dist < -band)
    checks = [
        Check("eq. 32 region: disagreement fraction", float(1 - agree.mean()), 1.0, None),
        Check(
            f"eq. 32 region: disagreements beyond {band:g} of its boundary",
            float(sum(abs(d["distance"]) > band for d in dis)),
            1.0,
            None,
            relative=False,
        ),
        Check(
            f"eq. 32 region: inside by > {band:g} but MuJoCo's tip stays down",
            float(stays_down.sum()),
            1.0,
            None,
            relative=False,
        ),
    ]
    notes = [
        f"lift-off: {len(tau5)} points, {int(exp.separated.sum())} separate in MuJoCo; "
        f"eq. 32 region predicts {int(predicted.sum())}, agreement {agree.mean():.3f}"
    ]
    data: dict[str, Any] = {
        "tau5": tau5,
        "f6": f6,
        "predicted": predicted,
        "observed": exp.separated,
        "distance": dist,
    }
    cagree, cdis = None, ()
    if cons is not None and cdist is not None:
        cagree = float((cons == exp.separated).mean())
        cdis = _disagreements(tau5, f6, cons, exp, cdist, dist)
        checks += [
            Check("consistency map: disagreement fraction", 1 - cagree, 1.0, None),
            Check(
                f"consistency map: disagreements beyond {band:g} of its boundary",
                float(sum(abs(d["distance"]) > band for d in cdis)),
                1.0,
                None,
                relative=False,
            ),
        ]
        notes.append(
            f"lift-off: consistency map (no Coulomb-consistent contact mode) predicts "
            f"{int(cons.sum())}, agreement {cagree:.3f}"
        )
        data |= {"consistency": cons, "consistency_distance": cdist}
    notes.append(f"lift-off: band ±{band:.3g} (bound-normalised) around either boundary")
    data["band"] = band
    report = Report("lift-off (MuJoCo contact)", tuple(checks), tuple(notes), data)
    return LiftoffComparison(
        predicted,
        exp.separated,
        dist,
        float(agree.mean()),
        dis,
        exp,
        report,
        cons,
        cdist,
        cagree,
        cdis,
    )
