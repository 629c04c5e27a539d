"""Forward kinematics of a ``ChainModel``: positions, Jacobians and the J̇q̇ term, batched.

Shapes: q, qd (N, n); positions (N, P, 2); Jacobians (N, P, 2, n); bias accelerations (N, P, 2)
with columns (x, z). ``points`` selects rows by index (default: all points).

Every point is p = p_base + Σ_k ℓ_k e(φ_k) with e(φ) = (sin φ, cos φ), φ = A q + φ0 and
ℓ_k = L_k + D_k·d6 (see ``model``). The planar sums are written out per component, with
n(φ) = de/dφ = (cos φ, −sin φ) and φ̇ = A q̇, φ̈ = A q̈:

    p       = Σ_k ℓ_k e_k
    ṗ       = Σ_k ℓ_k φ̇_k n_k + D_k ḋ6 e_k
    p̈       = Σ_k ℓ_k (φ̈_k n_k − φ̇_k² e_k) + D_k (d̈6 e_k + 2 ḋ6 φ̇_k n_k)
    ∂p/∂q_i = Σ_k ℓ_k n_k A_ki  (+ Σ_k D_k e_k for i = d6)

D is non-zero only on the k directions that d6 stretches (the crutch, ``stretched``). Writing
ℓ_k = L_k + D_k d6 splits each sum into one over the K directions with the constant L and one
over the k stretched directions with the constant D: every point quantity is a product

    [X | Y] (N, K + k) · [L | D_k]ᵀ (K + k, P),

with X, Y the direction terms of that quantity (``direction_terms``). sin φ and cos φ are the
expensive part; ``direction_trig(model, q)`` computes them once so that several calls at the same
q can share them (the ``trig=`` argument).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numba import njit

from .model import ChainModel, memo

Trig = tuple[np.ndarray, np.ndarray]


def as_samples(name: str, x: np.ndarray, n: int) -> np.ndarray:
    """``x`` as a float array (N, n); one sample (n,) becomes (1, n). Raises naming ``name``."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}) or ({n},), got {np.shape(x)}")
    return a


def direction_trig(model: ChainModel, q: np.ndarray) -> Trig:
    """(sin φ, cos φ) of the link directions φ = A q + φ0, each (N, K)."""
    phi = as_samples("q", q, model.ndof) @ model.A.T + model.phi0
    return np.sin(phi), np.cos(phi)


def held_trig(model: ChainModel, q: np.ndarray, moving: tuple[int, ...]) -> Trig:
    """``direction_trig`` of samples q (N, n) that only the coordinates ``moving`` change (the
    legs held still, A22): φ = A q + φ0 as there, then sin, cos of each direction that none of
    ``moving`` turns (A's columns ``moving`` zero on its row) evaluated once, from the first
    sample, when every sample's φ there has the first's bits (else at every sample), and the
    others' at every sample: bit for bit ``direction_trig``'s (the element-wise sin, cos)."""
    phi = as_samples("q", q, model.ndof) @ model.A.T + model.phi0
    held, turned = memo(model, ("held", moving), lambda: held_directions(model, moving))
    fixed = phi[:, held]
    if not fixed.size or not (fixed.view(np.int64) == fixed[:1].view(np.int64)).all():
        return np.sin(phi), np.cos(phi)
    out = []
    for f in (np.sin, np.cos):
        x = np.empty_like(phi)
        x[:, held], x[:, turned] = f(fixed[0]), f(phi[:, turned])
        out.append(x)
    return out[0], out[1]


def held_directions(model: ChainModel, moving: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The directions (rows of A) none of the coordinates ``moving`` turns, and the others."""
    turned = model.A[:, list(moving)].any(axis=1)
    return np.flatnonzero(~turned), np.flatnonzero(turned)


def stretched(model: ChainModel) -> np.ndarray:
    """Indices of the directions whose length terms d6 changes (non-zero columns of D), (k,)."""
    if model.prismatic < 0:
        return np.arange(0)
    return memo(model, "stretched", lambda: np.flatnonzero(model.D.any(axis=0)))


def _key(points) -> tuple[int, ...] | None:
    return None if points is None else tuple(np.atleast_1d(points).tolist())


def lengths(model: ChainModel, points: np.ndarray | None = None) -> np.ndarray:
    """[L | D_k] of the selected points (P, K + k): the constant coefficients of every point
    quantity in the direction terms (module docstring); read-only."""
    idx = slice(None) if points is None else points
    return memo(
        model,
        ("lengths", _key(points)),
        lambda: np.hstack([model.L[idx], model.D[idx][:, stretched(model)]]),
    )


#: ``direction_terms``' orders → ``_terms``' codes.
_ORDERS = {"p": 0, "v": 1, "a": 2, "b": 3}


@njit(cache=True)
def _terms(
    order: int,
    s: np.ndarray,
    c: np.ndarray,
    w: np.ndarray,
    wd: np.ndarray,
    d6: np.ndarray,
    v1: np.ndarray,
    a1: np.ndarray,
    k: np.ndarray,
    X: np.ndarray,
    Z: np.ndarray,
) -> None:
    """``direction_terms``' arithmetic per sample and direction into ``X``, ``Z`` (N, K + k):
    sin/cos ``s``, ``c`` (N, K), φ̇ ``w`` and φ̈ ``wd`` (N, K, where the order needs them), d6,
    ḋ6, d̈6 (N,) and the stretched directions ``k``. Compiled (numba): one pass instead of ~20
    array operations, in their arithmetic (a missing term as 0.0, as the array version adds
    it)."""
    N, K = s.shape
    m = k.size
    for n in range(N):
        for j in range(K):
            if order == 0:
                X[n, j], Z[n, j] = s[n, j], c[n, j]
            elif order == 1:
                X[n, j], Z[n, j] = w[n, j] * c[n, j], -w[n, j] * s[n, j]
            else:
                w2 = w[n, j] * w[n, j]
                if order == 2:
                    X[n, j] = wd[n, j] * c[n, j] - w2 * s[n, j]
                    Z[n, j] = -wd[n, j] * s[n, j] - w2 * c[n, j]
                else:
                    X[n, j], Z[n, j] = -w2 * s[n, j], -w2 * c[n, j]
        for i in range(m):
            j = k[i]
            yx = yz = 0.0
            if order == 1:
                yx, yz = v1[n] * s[n, j], v1[n] * c[n, j]
            elif order > 1:
                acc = a1[n] if order == 2 else 0.0
                two = 2 * v1[n] * w[n, j]
                yx = acc * s[n, j] + two * c[n, j]
                yz = acc * c[n, j] - two * s[n, j]
            X[n, K + i] = d6[n] * X[n, j] + yx
            Z[n, K + i] = d6[n] * Z[n, j] + yz


def direction_terms(
    model: ChainModel,
    q: np.ndarray,
    trig: Trig,
    order: str,
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """x and z direction terms [X | Y] (N, K + k) of the point positions (``order="p"``),
    velocities ("v"), accelerations ("a") or bias accelerations ("b", q̈ = 0): the point
    quantity is [X | Y] · LD_jᵀ (module docstring). q, qd, qdd (N, n) arrays; ``trig`` from
    ``direction_trig(model, q)``. Per direction (``_terms``), with φ̇ = A q̇, φ̈ = A q̈:

        p: X = (s, c);  v: X = φ̇ (c, −s);  a: X = φ̈ (c, −s) − φ̇² (s, c);  b: X = −φ̇² (s, c),

    and on the stretched directions Y = d6 X + (0 | ḋ6 (s, c) | d̈6 (s, c) + 2ḋ6 φ̇ (c, −s)).
    The terms of "p" are column-ordered when ``trig`` is (a restriction to some points' directions,
    ``_prepare``), as the array version's were: the products with them keep their rounding."""
    return _orders_terms(model, q, trig, (order,), qd, qdd)[0]


def _orders_terms(
    model: ChainModel,
    q: np.ndarray,
    trig: Trig,
    orders: tuple[str, ...],
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``direction_terms`` of each of ``orders``, sharing φ̇ = A q̇, φ̈ = A q̈ and the stretched
    columns (each product formed once, as each order's own call formed it)."""
    s, c = (np.asarray(x, dtype=float) for x in trig)
    k = stretched(model)
    none, unused = np.zeros(0), np.zeros((0, 0))  # what an order does not read
    rates = any(o != "p" for o in orders)
    w = np.ascontiguousarray(qd @ model.A.T) if rates else unused  # φ̇ (N, K)
    wd = np.ascontiguousarray(qdd @ model.A.T) if "a" in orders else unused  # φ̈
    d6 = v1 = a1 = none
    if k.size:
        d6 = np.ascontiguousarray(q[:, model.prismatic], dtype=float)
        if rates:
            v1 = np.ascontiguousarray(qd[:, model.prismatic], dtype=float)
        if "a" in orders:
            a1 = np.ascontiguousarray(qdd[:, model.prismatic], dtype=float)
    out = []
    for order in orders:
        fortran = order == "p" and s.flags.f_contiguous and not s.flags.c_contiguous
        X, Z = (
            np.empty((s.shape[0], s.shape[1] + k.size), order="F" if fortran else "C") for _ in "xz"
        )
        read = order != "p"
        _terms(
            _ORDERS[order],
            s,
            c,
            w if read else unused,
            wd if order == "a" else unused,
            d6,
            v1 if read else none,
            a1 if order == "a" else none,
            k,
            X,
            Z,
        )
        out.append((X, Z))
    return out


def _points(
    model: ChainModel, terms: tuple[np.ndarray, np.ndarray], points, base: bool = False
) -> np.ndarray:
    """Σ over directions for the selected points: (N, P, 2)."""
    LD = lengths(model, points).T  # (K + k, P)
    out = np.empty((terms[0].shape[0], LD.shape[1], 2))
    out[..., 0], out[..., 1] = terms[0] @ LD, terms[1] @ LD
    if base:
        out += model.base
    return out


def _prepare(model: ChainModel, q: np.ndarray, trig: Trig | None, points=None):
    """Samples, the model restricted to the selected points and the directions they use, and
    sin/cos of those directions. A single point touches only the links between it and the base
    (the shoulder 4 of the 9 directions, the tip 5), so its sums are that much shorter."""
    q = as_samples("q", q, model.ndof)
    if points is not None:
        model, used = memo(model, ("subset", _key(points)), lambda: _subset(model, points))
        if trig is not None:
            trig = (trig[0][:, used], trig[1][:, used])
    return model, q, direction_trig(model, q) if trig is None else trig


def _subset(model: ChainModel, points) -> tuple[ChainModel, np.ndarray]:
    """The model of the selected points alone and the directions they use (``_prepare``)."""
    idx = np.atleast_1d(np.arange(len(model.point_names))[points])
    L, D = model.L[idx], model.D[idx]
    used = np.flatnonzero(L.any(axis=0) | D.any(axis=0)) if L.any() or D.any() else np.zeros(1, int)
    sub = dataclasses.replace(
        model,
        point_names=tuple(model.point_names[i] for i in idx),
        A=model.A[used],
        phi0=model.phi0[used],
        L=L[:, used],
        D=D[:, used],
        mass=model.mass[idx],
        inertia=model.inertia[idx],
        body_dir=np.full(idx.size, -1),
    )
    return sub, used


def positions(
    model: ChainModel, q: np.ndarray, points: np.ndarray | None = None, *, trig: Trig | None = None
) -> np.ndarray:
    """p(q) = p_base + Σ_k ℓ_k e(φ_k) for the selected points, (N, P, 2)."""
    model, q, t = _prepare(model, q, trig, points)
    return _points(model, direction_terms(model, q, t, "p"), None, base=True)


def velocities(
    model: ChainModel,
    q: np.ndarray,
    qd: np.ndarray,
    points: np.ndarray | None = None,
    *,
    trig: Trig | None = None,
) -> np.ndarray:
    """ṗ = J q̇, (N, P, 2)."""
    model, q, t = _prepare(model, q, trig, points)
    qd = as_samples("qd", qd, model.ndof)
    return _points(model, direction_terms(model, q, t, "v", qd), None)


def accelerations(
    model: ChainModel,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    points: np.ndarray | None = None,
    *,
    trig: Trig | None = None,
) -> np.ndarray:
    """p̈ = J q̈ + J̇ q̇, (N, P, 2)."""
    model, q, t = _prepare(model, q, trig, points)
    qd = as_samples("qd", qd, model.ndof)
    qdd = as_samples("qdd", qdd, model.ndof)
    return _points(model, direction_terms(model, q, t, "a", qd, qdd), None)


def bias_accelerations(
    model: ChainModel,
    q: np.ndarray,
    qd: np.ndarray,
    points: np.ndarray | None = None,
    *,
    trig: Trig | None = None,
) -> np.ndarray:
    """J̇q̇ = Σ_k (2 ℓ̇_k φ̇_k n_k − ℓ_k φ̇_k² e_k): the point acceleration when q̈ = 0, (N, P, 2)."""
    model, q, t = _prepare(model, q, trig, points)
    qd = as_samples("qd", qd, model.ndof)
    return _points(model, direction_terms(model, q, t, "b", qd), None)


def motion_of_points(
    model: ChainModel,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    points: np.ndarray | None = None,
    *,
    trig: Trig | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities and accelerations (p, ṗ, p̈), each (N, P, 2), sharing sin/cos and
    the direction rates (``_orders_terms``)."""
    model, q, t = _prepare(model, q, trig, points)
    qd = as_samples("qd", qd, model.ndof)
    qdd = as_samples("qdd", qdd, model.ndof)
    p, v, a = _orders_terms(model, q, t, ("p", "v", "a"), qd, qdd)
    return _points(model, p, None, base=True), _points(model, v, None), _points(model, a, None)


@njit(cache=True)
def _length_terms(
    L: np.ndarray, D: np.ndarray, d6: np.ndarray, s: np.ndarray, c: np.ndarray, out: np.ndarray
) -> None:
    """``jacobians``' ℓ_k n_k into ``out`` (N, P, 2, K): ℓ = L + D·d6 (``d6`` (N,); empty: ℓ = L),
    n = (cos, −sin). Compiled (numba): one pass instead of four array operations."""
    N, P, _, K = out.shape
    for n in range(N):
        for pt in range(P):
            for j in range(K):
                lk = L[pt, j] + D[pt, j] * d6[n] if d6.size else L[pt, j]
                out[n, pt, 0, j] = lk * c[n, j]
                out[n, pt, 1, j] = lk * -s[n, j]


def jacobians(
    model: ChainModel, q: np.ndarray, points: np.ndarray | None = None, *, trig: Trig | None = None
) -> np.ndarray:
    """∂p/∂q = Σ_k (D_k e_k δ_{i,d6} + ℓ_k n_k A_ki), (N, P, 2, n). Eq. (14)'s W is the tip row."""
    model, q, (s, c) = _prepare(model, q, trig, points)
    L, D = model.L, model.D
    k = stretched(model)
    d6 = np.ascontiguousarray(q[:, model.prismatic], dtype=float) if k.size else np.zeros(0)
    N, P, K = q.shape[0], L.shape[0], L.shape[1]
    # (N, P, 2, K) of ℓ_k n_k, then one product with A (K, n).
    terms = np.empty((N, P, 2, K))
    _length_terms(
        *(np.ascontiguousarray(x, dtype=float) for x in (L, D)),
        d6,
        *(np.ascontiguousarray(x, dtype=float) for x in (s, c)),
        terms,
    )
    J = (terms.reshape(-1, K) @ model.A).reshape(N, P, 2, model.ndof)
    if k.size:
        Dk = D[:, k].T  # (k, P)
        J[:, :, 0, model.prismatic] += s[:, k] @ Dk
        J[:, :, 1, model.prismatic] += c[:, k] @ Dk
    return J


def generalised_forces(
    model: ChainModel,
    q: np.ndarray,
    forces: np.ndarray,
    points: np.ndarray | None = None,
    *,
    trig: Trig | None = None,
) -> np.ndarray:
    """Σ_p J_p(q)ᵀ f_p: the generalised force of point forces ``forces`` (N, P, 2) applied at the
    selected points (virtual work), (N, n), without forming the Jacobians."""
    _, q, t = _prepare(model, q, trig)
    LD = lengths(model, points)  # (P, K + k)
    sums = (np.ascontiguousarray(forces[..., 0]) @ LD, np.ascontiguousarray(forces[..., 1]) @ LD)
    return direction_forces(model, q, sums, trig=t)


@njit(cache=True)
def _force_terms(
    s: np.ndarray, c: np.ndarray, Fx: np.ndarray, Fz: np.ndarray, d6: np.ndarray, k: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``direction_forces``' per-direction terms: n_k · Σ_p ℓ_pk f_p (N, K) (x: ``Fx``, z:
    ``Fz``, each (N, K + k), with ℓ = L + d6·D on the stretched directions ``k``) and the d6
    row Σ_k e_k · Σ_p D_pk f_p (N,), summed from 0.0 in the directions' order as numpy sums
    fewer than eight terms. Compiled (numba): one pass instead of ~12 array operations and two
    copies."""
    N, K = s.shape
    M, extra = np.empty((N, K)), np.zeros(N)
    for n in range(N):
        for j in range(K):
            M[n, j] = c[n, j] * Fx[n, j] - s[n, j] * Fz[n, j]
        for i in range(k.size):
            j = k[i]
            lx = Fx[n, j] + d6[n] * Fx[n, K + i]
            lz = Fz[n, j] + d6[n] * Fz[n, K + i]
            M[n, j] = c[n, j] * lx - s[n, j] * lz
            e = s[n, j] * Fx[n, K + i] + c[n, j] * Fz[n, K + i]
            extra[n] += e
    return M, extra


def direction_forces(
    model: ChainModel,
    q: np.ndarray,
    sums: tuple[np.ndarray, np.ndarray],
    *,
    trig: Trig | None = None,
) -> np.ndarray:
    """Generalised forces from the per-direction force sums: given F = Σ_p f_p [L_p | D_p,k]
    (x and z, each (N, K + k)) for point forces f_p, returns Σ_p J_pᵀ f_p (N, n):

        Σ_k A_kᵀ n_k · Σ_p ℓ_pk f_p  +  e_d6 Σ_{k stretched} e_k · Σ_p D_pk f_p,

    with Σ_p ℓ_pk f_p = F_L + d6 F_D on the stretched directions."""
    _, q, (s, c) = _prepare(model, q, trig)
    k = stretched(model)
    d6 = np.ascontiguousarray(q[:, model.prismatic]) if k.size else np.zeros(0)
    M, extra = _force_terms(
        *(np.ascontiguousarray(x, dtype=float) for x in (s, c, *sums)), d6.astype(float), k
    )
    out = M @ model.A
    if k.size:
        out[:, model.prismatic] += extra
    return out


def link_angles(model: ChainModel, q: np.ndarray) -> np.ndarray:
    """Absolute direction angles φ_k = A q + φ0 [rad], (N, K)."""
    return as_samples("q", q, model.ndof) @ model.A.T + model.phi0
