"""One free internal force per sample: the shared redundancy rule (MODEL.md N-S3.6).

A constrained inverse dynamics with more unknowns than equations (stage 3: six actuators and
five contact multipliers in ten equations; a stage 1 with an extra actuator) reads, per sample,

    Ẽ x = h,   Ẽ = [Sᵀ  Jᵀ] (N, r, p),   x = [τ; λ] (p,),   h = M q̈ + B + G (r,)     (20)

with a one-dimensional null space: x(z) = x0 + z·n, z one unknown the equations leave free
(its value itself, e.g. a flat foot's moment), n the null vector. Every condition the
contacts and the drives must meet is a linear inequality in x, G x + g ≥ 0, hence affine in z.
The rule:

1. ``hard`` conditions (actuator bounds) give the interval of admissible z;
2. inside it, z maximises the smallest ``soft`` margin (unilateral contact, Coulomb's cone at
   every contact, a flat foot's pressure centre on its sole; each scaled to newtons) — a
   one-dimensional max–min of affine functions, solved exactly (its optimum lies at an end of
   the interval or where two margins cross);
3. z is smoothed over a window (a moving average per contiguous segment) so that the efforts
   do not jump between samples where the optimum switches from one crossing to another, then
   clipped back into the set where every margin holds (where that set is not empty), so the
   smoothing never turns a feasible sample infeasible.

Where no z meets the hard conditions, z minimises their largest violation instead; where no z
inside them makes every soft margin non-negative, z is the max–min (the least violation). The
verdict is per sample: ``feasible`` when some admissible z makes every margin non-negative.

Shapes: N samples, p unknowns, m soft and k hard conditions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Conditions:
    """Linear conditions G x + g ≥ 0 on the unknowns: one set of rows per segment ``G``
    (S, m, p), the set of each sample ``segment`` (N,) (ints in [0, S)), ``g`` (N, m) and a
    name per row ``names`` (m,). Rows shared by S segments, not copied per sample: a
    (N, m, p) array cost stage 3 more than its whole max–min (docs/performance.md)."""

    G: np.ndarray
    g: np.ndarray
    names: tuple[str, ...]
    segment: np.ndarray

    def along(
        self, x0: np.ndarray, n: np.ndarray, samples: slice = slice(None)
    ) -> tuple[np.ndarray, np.ndarray]:
        """The conditions on the line x0 + z·n (each (K, p), the ``samples`` of the N): offset
        a (K, m) and slope b (K, m) of a + b z."""
        if len(self.G) == 1:  # one set of rows: no masks (their copies cost what the product does)
            G = self.G[0]
            return x0 @ G.T + self.g[samples], n @ G.T
        seg = self.segment[samples]
        a, b = np.empty(seg.shape + self.g.shape[1:]), np.empty(seg.shape + self.g.shape[1:])
        counts = np.bincount(seg, minlength=len(self.G))
        for s, G in enumerate(self.G):
            # x0[seg == s] and n[seg == s] as the masks copied them (``_take_rows``), each
            # product by numpy, its rows back in their samples (``_put_rows``)
            rows_x0, rows_n = (np.empty((counts[s], x0.shape[1])) for _ in range(2))
            _take_rows(seg, s, x0, rows_x0)
            _take_rows(seg, s, n, rows_n)
            _put_rows(seg, s, rows_x0 @ G.T, a)
            _put_rows(seg, s, rows_n @ G.T, b)
        return a + self.g[samples], b


@njit(cache=True)
def _take_rows(seg: np.ndarray, s: int, x: np.ndarray, out: np.ndarray) -> None:
    """out = x[seg == s] (the rows in their order, C-ordered as a mask's copy). Compiled
    (numba): a boolean mask's gather cost ~12 µs a call on stage 3's samples."""
    k = 0
    for i in range(seg.size):
        if seg[i] == s:
            for j in range(out.shape[1]):
                out[k, j] = x[i, j]
            k += 1


@njit(cache=True)
def _put_rows(seg: np.ndarray, s: int, y: np.ndarray, out: np.ndarray) -> None:
    """out[seg == s] = y (``_take_rows``' inverse)."""
    k = 0
    for i in range(seg.size):
        if seg[i] == s:
            for j in range(out.shape[1]):
                out[i, j] = y[k, j]
            k += 1


@dataclass(frozen=True)
class Resolution:
    """The resolved unknowns and why: ``x`` (N, p); ``z`` (N,) the free coordinate along ``n``
    (N, p) from ``x0``; ``margin`` (N,) the smallest soft margin at ``z`` [N]; ``binding``
    (N,) the index of that margin; ``admissible`` (N,) some z meets every hard condition;
    ``feasible`` (N,) some admissible z also meets every soft one; ``hard_min`` (N,) the
    smallest hard margin at ``z``."""

    x: np.ndarray
    z: np.ndarray
    x0: np.ndarray
    n: np.ndarray
    margin: np.ndarray
    binding: np.ndarray
    admissible: np.ndarray
    feasible: np.ndarray
    hard_min: np.ndarray


def null_split(E: np.ndarray, h: np.ndarray, free: int) -> tuple[np.ndarray, np.ndarray]:
    """The solutions of E x = h (E (N, p − 1, p), h (N, p − 1)) as x0 + z·n with z the unknown
    ``free`` itself: x0 (N, p) the solution with x_free = 0 and n (N, p) the null vector with
    n_free = 1, from one batched solve with the other p − 1 columns (which must be
    invertible: the free unknown is one the equations leave undetermined). Choosing a
    physical unknown keeps z continuous along a smooth motion (no sign or scale to fix)."""
    p = E.shape[2]
    others = [i for i in range(p) if i != free]
    sol = np.linalg.solve(E[:, :, others], np.stack([h, -E[:, :, free]], axis=2))
    x0, n = np.zeros(h.shape[:1] + (p,)), np.zeros(h.shape[:1] + (p,))
    x0[:, others], n[:, others] = sol[:, :, 0], sol[:, :, 1]
    n[:, free] = 1.0
    return x0, n


@njit(cache=True)
def _passive_system(
    J: np.ndarray,
    h: np.ndarray,
    passive: np.ndarray,
    others: np.ndarray,
    free: int,
    A: np.ndarray,
    rhs: np.ndarray,
) -> None:
    """``actuated_split``'s passive rows J_pᵀ λ = h_p: the matrix on the multipliers ``others``
    into ``A`` (N, r − na, c − 1) and the right-hand sides (h_p, −J_p,free) into ``rhs``
    (N, r − na, 2), from J (N, c, r) and h (N, r), as the array version's transposed fancy
    indexing and stack copied them. Compiled (numba): one pass instead of six copies."""
    for n in range(J.shape[0]):
        for i in range(passive.size):
            p = passive[i]
            for j in range(others.size):
                A[n, i, j] = J[n, others[j], p]
            rhs[n, i, 0] = h[n, p]
            rhs[n, i, 1] = -J[n, free, p]


@njit(cache=True)
def _split_into(
    J: np.ndarray,
    h: np.ndarray,
    actuated: np.ndarray,
    others: np.ndarray,
    free: int,
    sol: np.ndarray,
    x: np.ndarray,
) -> None:
    """x = [τ; λ] (N, na + c, 2) of ``actuated_split`` (column 0 the solution with λ_free = 0,
    column 1 the null vector with λ_free = 1): λ the passive rows' solution ``sol``
    (N, c − 1, 2) on the multipliers ``others`` and (0, 1) at ``free``, then τ = (h_a, 0) −
    J_aᵀ λ, the sum over J's c rows in their order from 0.0 (as Python's ``sum`` of the rows'
    products did). Compiled (numba): numpy spent ~8 array operations a row and the
    concatenation."""
    N, c, _ = J.shape
    na = actuated.size
    for n in range(N):
        for k in range(c):
            x[n, na + k, 0] = x[n, na + k, 1] = 0.0
        for j in range(others.size):
            x[n, na + others[j], 0], x[n, na + others[j], 1] = sol[n, j, 0], sol[n, j, 1]
        x[n, na + free, 1] = 1.0
        for a in range(na):
            col = actuated[a]
            for b in range(2):
                acc = 0.0
                for k in range(c):
                    acc = acc + J[n, k, col] * x[n, na + k, b]
                x[n, a, b] = (h[n, col] if b == 0 else 0.0) - acc


def actuated_split(
    h: np.ndarray, J: np.ndarray, actuated: tuple[int, ...], free: int
) -> tuple[np.ndarray, np.ndarray]:
    """``null_split`` for the inverse dynamics h = Sᵀτ + Jᵀλ with S selecting the ``actuated``
    coordinates: x = [τ; λ], h (N, r), J (N, c, r), r − len(actuated) = c − 1 passive rows and
    the multiplier ``free`` (an index into λ) as z. The passive rows alone fix the other
    multipliers, J_pᵀ λ = h_p (a (c − 1)-square solve, as stage 1's eq. (21) by its structure),
    then τ = h_a − J_aᵀ λ (``_passive_system``, ``_split_into``; the solve by numpy)."""
    N, c, r = J.shape
    na = len(actuated)
    passive = np.array([i for i in range(r) if i not in actuated], dtype=np.int64)
    others = np.array([k for k in range(c) if k != free], dtype=np.int64)
    A, rhs = np.empty((N, passive.size, others.size)), np.empty((N, passive.size, 2))
    _passive_system(J, h, passive, others, free, A, rhs)
    # one passive row (stage 1 with one extra motor): a division
    sol = rhs / A if others.size == 1 else np.linalg.solve(A, rhs)
    x = np.empty((N, na + c, 2))
    _split_into(J, h, np.array(actuated, dtype=np.int64), others, free, sol, x)
    return x[:, :, 0], x[:, :, 1]


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's
def _roots(
    a: np.ndarray, b: np.ndarray, tol: float, up: np.ndarray, down: np.ndarray, flat: np.ndarray
) -> None:
    """``interval``'s element-wise part: each column's root −(a + tol)/b where it bounds z from
    below (b > 0; else −inf) into ``up`` and from above (b < 0; else inf) into ``down``
    (N, m), and ``flat`` (N,) whether a flat column (b = 0) fails (a < −tol), in the array
    version's arithmetic (its ``np.where`` of the roots). Compiled (numba): one pass instead
    of ten array operations; the rows' extremes stay numpy's reductions."""
    N, m = a.shape
    for n in range(N):
        bad = False
        for j in range(m):
            bj = b[n, j]
            root = -(a[n, j] + tol) / bj
            up[n, j] = root if bj > 0 else -np.inf
            down[n, j] = root if bj < 0 else np.inf
            bad = bad or (bj == 0 and a[n, j] < -tol)
        flat[n] = bad


def interval(a: np.ndarray, b: np.ndarray, tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi] (each (N,)) of the z with a + b z ≥ −tol for every column; lo > hi if empty,
    ±inf where no condition bounds that side. a, b (N, m) (``_roots``)."""
    up, down = np.empty(a.shape), np.empty(a.shape)
    flat_bad = np.empty(a.shape[0], dtype=bool)
    _roots(a, b, float(tol), up, down, flat_bad)
    lo = up.max(axis=1, initial=-np.inf)
    hi = down.min(axis=1, initial=np.inf)
    return np.where(flat_bad, np.inf, lo), np.where(flat_bad, -np.inf, hi)


@njit(cache=True, error_model="numpy")  # x/0 is ±inf or NaN, as numpy's, not an exception
def _best_pairs(
    a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per sample, the smallest crossing value v_ij = a_i + b_i z_ij over the pairs of one
    rising and one falling margin (z_ij = (a_j − a_i)/(b_i − b_j)) and its z: the first
    minimising pair in (i, j) order, each i's own minimum over j taken first as numpy's argmin
    does (a NaN wins it), inf and 0 without a pair; and whether some margin rises (b > 0) and
    some falls (b < 0) in each sample. Compiled (numba): m(m − 1)/2 pairs a sample."""
    N, m = a.shape
    v_min, z_pair = np.full(N, np.inf), np.zeros(N)
    rises, falls = np.zeros(N, dtype=np.bool_), np.zeros(N, dtype=np.bool_)
    for n in range(N):
        for j in range(m):
            rises[n] = rises[n] or b[n, j] > 0
            falls[n] = falls[n] or b[n, j] < 0
        for i in range(m - 1):
            ai, bi = a[n, i], b[n, i]
            vk, zk, seen = np.inf, 0.0, False
            for j in range(i + 1, m):
                z = (a[n, j] - ai) / (bi - b[n, j])
                v = ai + bi * z if bi * b[n, j] < 0 else np.inf
                if np.isnan(v):
                    vk, zk = v, z
                    break
                if not seen or v < vk:
                    vk, zk, seen = v, z, True
            if vk < v_min[n]:  # strict: the first minimising pair
                v_min[n], z_pair[n] = vk, zk
    return v_min, z_pair, rises, falls


def maximin(
    a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """argmax and max over z ∈ [lo, hi] of f(z) = min_i (a_i + b_i z), each (N,), exactly.

    Split the margins into rising (b > 0), falling (b < 0) and flat ones: f = min(P, Q, F)
    with P = min of the rising lines (increasing), Q = min of the falling ones (decreasing).
    max min(P, Q) is where P meets Q, and for a rising i and a falling j,
    max_z min(a_i + b_i z, a_j + b_j z) = v_ij (their crossing) ≥ that, with equality for the
    pair active there; so max f = min(F, min_ij v_ij, P(hi), Q(lo)) (the last two when the
    crossing lies outside the interval), attained at the minimising pair's crossing clipped
    into [lo, hi] (at hi with no falling margin, at lo with no rising one). An unbounded side
    that f keeps rising towards gives z = 0 clipped into the interval (the pairs:
    ``_best_pairs``)."""
    v_min, z_pair, rises, falls = _best_pairs(
        np.ascontiguousarray(a, float), np.ascontiguousarray(b, float)
    )
    has_pair = np.isfinite(v_min)
    best = np.where(has_pair, z_pair, np.where(rises, hi, lo))
    best = np.where(rises | falls, best, 0.0)
    best = np.clip(best, lo, hi)
    best = np.where(np.isfinite(best), best, np.clip(0.0, lo, hi))
    best = np.where(np.isfinite(best), best, 0.0)
    return best, (a + b * best[:, None]).min(axis=1)


@njit(cache=True)
def _window_means(z: np.ndarray, half: int, segments: np.ndarray, out: np.ndarray) -> None:
    """``moving_average``'s means into ``out`` (N,): per run of equal ``segments`` labels, the
    running sum c = [0, z0, z0 + z1, …] (``np.cumsum``'s order) and (c[hi] − c[lo])/(hi − lo)
    over the window [k − half, k + half] clipped to the run. Compiled (numba): ~12 array
    operations a run."""
    N = z.size
    c = np.empty(N + 1)
    s = 0
    while s < N:
        e = s + 1
        while e < N and segments[e] == segments[s]:
            e += 1
        m = e - s
        c[0], c[1] = 0.0, z[s]
        for k in range(1, m):
            c[k + 1] = c[k] + z[s + k]
        for k in range(m):
            lo, hi = max(k - half, 0), min(k + half + 1, m)
            out[s + k] = (c[hi] - c[lo]) / float(hi - lo)
        s = e


def moving_average(z: np.ndarray, width: int, segments: np.ndarray) -> np.ndarray:
    """Centred moving average of z (N,) over ``width`` samples (odd; ≤ 1: unchanged), within
    each run of equal ``segments`` labels (N,): the window shrinks at a segment's ends
    (``_window_means``)."""
    if width <= 1:
        return z.copy()
    out = np.empty_like(z, dtype=float)
    _window_means(np.asarray(z, dtype=float), width // 2, np.asarray(segments), out)
    return out


def resolve(
    x0: np.ndarray,
    n: np.ndarray,
    soft: Conditions,
    hard: Conditions,
    *,
    width: int = 1,
    segments: np.ndarray | None = None,
) -> Resolution:
    """The rule of the module docstring on the solutions x0 + z·n (each (N, p), from
    ``null_split`` or ``actuated_split``): ``soft`` margins maximised, ``hard`` conditions
    kept, z smoothed over ``width`` samples within each run of ``segments`` (N,) labels
    (default: one run)."""
    N = x0.shape[0]
    segments = np.zeros(N, dtype=int) if segments is None else np.asarray(segments)
    sa, sb = soft.along(x0, n)
    ha, hb = hard.along(x0, n)
    lo, hi = interval(ha, hb)
    admissible = lo <= hi
    lo_a, hi_a = lo.copy(), hi.copy()
    if not admissible.all():  # the least violation where nothing is admissible
        bad, inf = ~admissible, np.full(int((~admissible).sum()), np.inf)
        lo_a[bad] = hi_a[bad] = maximin(ha[bad], hb[bad], -inf, inf)[0]
    z_best, best = maximin(sa, sb, lo_a, hi_a)
    feasible = admissible & (best >= 0)
    # Where every margin can hold, the set of such z: the soft and hard intervals intersected.
    slo, shi = interval(sa, sb)
    flo, fhi = np.maximum(slo, lo_a), np.minimum(shi, hi_a)
    z = moving_average(z_best, width, segments)
    z = np.where(feasible, np.clip(z, flo, fhi), np.clip(z, lo_a, hi_a))
    # a sample whose smoothed value left its own optimum's set keeps the optimum
    z = np.where(np.isfinite(z), z, z_best)
    margins = sa + sb * z[:, None]
    return Resolution(
        x=x0 + z[:, None] * n,
        z=z,
        x0=x0,
        n=n,
        margin=margins.min(axis=1),
        binding=margins.argmin(axis=1),
        admissible=admissible,
        feasible=feasible,
        hard_min=(ha + hb * z[:, None]).min(axis=1, initial=np.inf),
    )
