"""The nearest fix (issue 21): each suggested value, applied in a separate analysis, removes its
condition (and makes the step feasible where ``whole_step`` says so), while a value 1 % of the
change short of it does not; fields with no fix report null."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.fixes import FIELD_BY_PATH, current_value, fixes_dict, nearest_fixes
from engine.params import Body, Friction, Options, Sampling, Scenario, scenario_from_dict
from engine.pipeline import analyze
from engine.results import check_conditions

#: A coarser path grid and output rate keep the searches short; every check analyses the
#: same scenario, so they agree with the search.
COARSE = Sampling(rate_hz=200.0, stage2_grid=401)
WELDED = Options(stage2_contacts="legs_welded")
#: Trunk 9 kg, legs welded: stage 2 fails (f6's bound against landing at rest), and stage 1
#: slips at the crutch and the foot.
HEAVY = Scenario(body=Body(M4=9.0), options=WELDED, sampling=COARSE)
#: Legs welded, μ_crutch 1.4: only the stance foot slips in stage 1 (needs μ 0.148).
FOOT_SLIPS = Scenario(friction=Friction(mu_crutch=1.4), options=WELDED, sampling=COARSE)


def _set(sc: Scenario, path: str, value: float) -> Scenario:
    group, name = path.split(".")
    return scenario_from_dict({group: {name: value}}, sc)


def _failing(sc: Scenario) -> dict[str, str]:
    """The failing conditions of a separate analysis, by key → reason code."""
    return {k: r.code for k, r in check_conditions(analyze(sc)).items() if r is not None}


@pytest.fixture(scope="module")
def heavy():
    calls = []

    def recording_map(fn, tasks):
        tasks = list(tasks)
        calls.append(len(tasks))
        return map(fn, tasks)

    fixes = nearest_fixes(
        HEAVY, recording_map, ["bounds.f6_max", "body.M4", "gait.td_fraction"], grid=6
    )
    return fixes, calls


def test_fixes_remove_their_condition_and_not_1_percent_short(heavy):
    fixes, _ = heavy
    found = [f for f in fixes if f.value is not None and f.condition == "f6_bound"]
    assert {f.path for f in found} == {"bounds.f6_max", "body.M4"}
    for f in found:
        assert (f.direction == "increase") == (f.path == "bounds.f6_max")
        sc = _set(HEAVY, f.path, f.value)
        a = analyze(sc)
        assert a.stage2.feasible and a.stage2.executable, f
        # independently of the verdict: the planned f6 stays within its bound
        assert np.abs(a.stage2.f6).max() <= sc.bounds.f6_max * (1 + 1e-9)
        assert a.gait_reason is not None and not f.whole_step  # stage 1 still slips
        short = f.value - 0.01 * (f.value - f.current)
        assert "stage2" in _failing(_set(HEAVY, f.path, short)), f


def test_fields_with_no_fix_report_null(heavy):
    """The double-support fraction changes neither the crutch swing's bound nor stage 1's
    slip anywhere in its range: null, as a separate analysis at both ends confirms."""
    fixes, _ = heavy
    td = [f for f in fixes if f.path == "gait.td_fraction"]
    assert {f.condition for f in td} == set(_failing(HEAVY).values())
    assert all(f.value is None and f.direction is None and not f.whole_step for f in td)
    lo, hi = FIELD_BY_PATH["gait.td_fraction"].range
    for x in (lo, hi):
        assert set(_failing(_set(HEAVY, "gait.td_fraction", x))) >= {"stage2", "crutch_slip"}


def test_searches_run_through_the_map_in_batches(heavy):
    """The grid is one map call for all fields, each bisection round one more."""
    _, calls = heavy
    assert calls[0] == 6 * 2 * 3  # grid 6, two sides, three fields
    assert 5 <= len(calls) <= 20


def test_whole_step_fix_makes_the_step_feasible():
    """With only the foot slipping, μ_foot ≥ ~0.148 fixes the whole step; less trunk lean
    stops the slip too but breaks another condition (not whole-step). 1 % of the change short
    of either, the foot still slips."""
    fixes = nearest_fixes(FOOT_SLIPS, map, ["gait.lean", "friction.mu_foot"], grid=6)
    assert [(f.path, f.direction, f.whole_step) for f in fixes] == [
        ("friction.mu_foot", "increase", True),
        ("gait.lean", "decrease", False),
    ]
    assert {f.condition for f in fixes} == {"foot_slip_stage1"}
    for f in fixes:
        a = analyze(_set(FOOT_SLIPS, f.path, f.value))
        assert check_conditions(a)["foot_slip"] is None
        assert a.stage1.mu_foot <= a.scenario.friction.mu_foot  # eq. (22) within the user's
        assert (a.gait_reason is None) == f.whole_step
        short = f.value - 0.01 * (f.value - f.current)
        assert "foot_slip" in _failing(_set(FOOT_SLIPS, f.path, short)), f
    out = fixes_dict(fixes)["fixes"][0]
    assert set(out) == {"path", "current", "value", "direction", "range", "condition", "whole_step"}


def test_a_feasible_step_has_no_fixes():
    sc = dataclasses.replace(FOOT_SLIPS, friction=Friction(mu_crutch=1.4, mu_foot=0.5))
    assert nearest_fixes(sc, map, ["gait.lean"]) == []


def test_current_value_of_an_unset_crutch_lift_is_L0():
    assert current_value(Scenario(), "gait.crutch_lift") == Scenario().body.L0
    assert current_value(Scenario(), "bounds.leg_torque_max") is None


def test_every_range_lies_inside_validation():
    """A search never proposes a value the scenario rejects: both ends of every range
    validate."""
    for f in FIELD_BY_PATH.values():
        lo, hi = f.range
        assert lo < hi
        for x in (lo, hi):
            _set(Scenario(), f.path, x)
