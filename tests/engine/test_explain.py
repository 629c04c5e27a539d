"""Plain-language reasons (issue 21): each names the bound and both numbers, and the numbers are
checked against an independent integration of eq. (28)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from engine import explain
from engine.params import Body, Options, Scenario
from engine.pipeline import analyze
from engine.stage2 import coefficients

#: Trunk mass 9 kg, legs welded (the paper's scope): f6's bound against landing at rest.
HEAVY_TRUNK = Scenario(body=Body(M4=9.0), options=Options(stage2_contacts="legs_welded"))


@pytest.fixture(scope="module")
def heavy():
    return analyze(HEAVY_TRUNK)


def _swing(a, sdot0: float) -> tuple[bool, float]:
    """Eq. (28) integrated from ṡ0 by solve_ivp on splines of eq. (25)'s coefficients (not the
    engine's quadrature): whether the crutch reaches s_f, and the largest |f6| on the way."""
    sc, setup = a.scenario, a.setup
    grid = np.linspace(setup.plan.s0, setup.plan.sf, sc.sampling.stage2_grid)
    co = coefficients(setup.model, setup.path(grid, sc))
    ca, cb, cc = (CubicSpline(co.s, x) for x in (co.a, co.b, co.c))

    def rhs(_t, x):
        A, B, C = ca(x[0])[0], cb(x[0])[0], cc(x[0])[0]
        return [x[1], -(B * x[1] ** 2 + C) / A]

    def reach(_t, x):
        return x[0] - grid[-1]

    def stall(_t, x):
        return x[1]

    reach.terminal = stall.terminal = True
    stall.direction = -1
    sol = solve_ivp(
        rhs,
        (0, 50.0),
        [grid[0], sdot0],
        events=(reach, stall),
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    tt = np.linspace(0, sol.t[-1], 4001)
    s, sd = sol.sol(tt)
    s = np.clip(s, grid[0], grid[-1])
    A, B, C = ca(s), cb(s), cc(s)
    sdd = -(B[:, 0] * sd**2 + C[:, 0]) / A[:, 0]
    f6 = A[:, 2] * sdd + B[:, 2] * sd**2 + C[:, 2]  # eq. (25), row d6
    return sol.t_events[0].size > 0, float(np.abs(f6).max())


def _numbers(text: str) -> list[float]:
    return [float(x.replace(",", "")) for x in re.findall(r"\d[\d,]*\.?\d*", text)]


def test_conflict_names_the_bound_and_both_numbers(heavy):
    """'landing at rest needs at least X /s, but the crutch motor's force limit (2,700 N)
    allows at most Y /s': X is where eq. (28) first reaches the end, Y where f6 first exceeds
    its bound, each to the last digit shown."""
    s2 = heavy.stage2
    assert not s2.feasible and s2.reason.code == "f6_bound"
    text = s2.reason.text
    m = re.fullmatch(
        r"The crutch swing cannot be timed: landing at rest needs a start speed of at least "
        r"([\d.]+) /s, but the crutch motor's force limit \(2,700 N\) allows at most "
        r"([\d.]+) /s\.",
        text,
    )
    assert m, text
    lo, hi = (float(g) for g in m.groups())
    half = 0.5 * 10.0 ** -(len(m.group(1).split(".")[1]))  # half the last digit shown
    assert hi < lo  # the conflict
    # X: a start just below X - half stalls, just above X + half lands
    assert not _swing(heavy, (lo - half) * (1 - 1e-3))[0]
    assert _swing(heavy, (lo + half) * (1 + 1e-3))[0]
    # Y: f6 stays within 2700 N below Y - half, exceeds it above Y + half
    f6_max = HEAVY_TRUNK.bounds.f6_max
    assert _swing(heavy, (hi - half) * (1 - 1e-3))[1] <= f6_max
    assert _swing(heavy, (hi + half) * (1 + 1e-3))[1] > f6_max
    assert s2.reason.detail.startswith("no feasible sdot0: w > 0")  # the technical sentence kept


def test_interval_ends_name_their_bound(heavy):
    """Each end of the welded interval says what binds, with the bound's value."""
    iv = heavy.stage2.welded
    assert iv.hi_limit is not None and iv.hi_limit.code == "f6_bound"
    assert "(2,700 N)" in iv.hi_limit.reason.text
    assert iv.lo_limit is not None and "lands" in iv.lo_limit.reason.text


def test_stage1_slip_names_both_coefficients(heavy):
    """'needs μ of at least A, and has B': A the critical μ of eq. (22), B the scenario's."""
    why = heavy.gait_reason
    assert why is not None and why.code == "crutch_slip_stage1"
    need, have = _numbers(why.text.split(":", 1)[1])
    assert need == pytest.approx(heavy.stage1.mu_crutch, abs=5e-3)
    assert have == pytest.approx(HEAVY_TRUNK.friction.mu_crutch, abs=5e-4)
    assert need > have


@pytest.mark.parametrize(
    ("x", "text"),
    [(2700.0, "2,700"), (1.297, "1.30"), (0.2878, "0.288"), (-118.3, "-118"), (24.4, "24.4")],
)
def test_sig(x: float, text: str) -> None:
    assert explain.sig(x) == text


def test_close_numbers_get_more_digits() -> None:
    """A conflict of 1.2634 against 1.2629 must not read '1.26 … 1.26'."""
    a, b = explain._pair(1.2634, 1.2629)
    assert a != b and float(a) > float(b)
