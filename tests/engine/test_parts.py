"""The optional parts of an analysis (``engine.results.PARTS``): leaving one out changes no
verdict and no summary value; a summary leaves out exactly the keys whose parts were not
computed (``SUMMARY_NEEDS``); a sweep computes a part when a field it keeps needs it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from engine.errors import ReachabilityError
from engine.params import scenario_from_dict
from engine.pipeline import analyze
from engine.results import ALL_PARTS, PARTS, SUMMARY_NEEDS, parts_for, summary_dict
from engine.sweep import default_fields, evaluate, left_out

FAST = {"sampling": {"rate_hz": 200.0, "stage2_grid": 401}}

#: Scenarios over the regimes each part depends on: stage 1 slipping (the paper), stage 2
#: feasible (legs welded: a simulation), infeasible with a trajectory of its own (whole_body,
#: the legs-welded ṡ0, N15) and without one (a conflict with its own time law, N20), a start from
#: rest, the planned velocity in the region, a leg-torque bound.
REGIMES = {
    "paper": {},
    "legs_welded": {"options": {"stage2_contacts": "legs_welded"}},
    "trunk_9kg": {"body": {"M4": 9.0}},
    "trunk_12kg_welded": {"body": {"M4": 12.0}, "options": {"stage2_contacts": "legs_welded"}},
    "from_rest": {"options": {"stage2_start": "rest", "stage2_contacts": "legs_welded"}},
    "planned_velocity": {
        "options": {"region_velocity": "planned", "stage2_contacts": "legs_welded"}
    },
    "leg_torque": {"bounds": {"leg_torque_max": 40.0}, "friction": {"mu_crutch": 2.0}},
}


def _scenario(part: dict):
    return scenario_from_dict({**FAST, **part})


def _untimed(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "timing_ms"}


def _check_every_subset_of_parts(sc) -> dict:
    """Each part alone and none: every summary value equal to the full analysis's bit for bit
    (the same code computes it), the keys exactly those whose parts were computed."""
    full = analyze(sc)
    assert full.parts == ALL_PARTS
    want = _untimed(summary_dict(full))
    assert set(want) >= set(SUMMARY_NEEDS)
    for parts in [(), *((p,) for p in PARTS)]:
        got = _untimed(summary_dict(analyze(sc, parts=parts)))
        kept = {k: v for k, v in want.items() if SUMMARY_NEEDS.get(k, frozenset()) <= set(parts)}
        assert got == kept, parts
    return want


@pytest.mark.parametrize("name", list(REGIMES))
def test_a_summary_without_the_optional_parts_equals_the_full_one(name: str) -> None:
    want = _check_every_subset_of_parts(_scenario(REGIMES[name]))
    if name == "legs_welded":  # stage 2 runs: the simulation's tip error is a number
        assert want["stage2_feasible"] and math.isfinite(want["tip_error_max_m"])


@settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    d=st.floats(0.22, 0.32),
    m4=st.floats(3.0, 11.0),
    mu=st.floats(0.3, 2.0),
    f6_max=st.floats(500.0, 4000.0),
    contacts=st.sampled_from(["whole_body", "legs_welded"]),
)
def test_random_scenarios_leave_no_value_changed(d, m4, mu, f6_max, contacts) -> None:
    sc = _scenario(
        {
            "gait": {"d": d},
            "body": {"M4": m4},
            "friction": {"mu_crutch": mu},
            "bounds": {"f6_max": f6_max},
            "options": {"stage2_contacts": contacts},
        }
    )
    try:
        analyze(sc, parts=())
    except ReachabilityError:
        assume(False)
    _check_every_subset_of_parts(sc)


def test_the_parts_left_out_are_not_computed() -> None:
    sc = _scenario(REGIMES["paper"])  # stage 2 infeasible, timed at the legs-welded ṡ0 (N15)
    full, lean = analyze(sc), analyze(sc, parts=())
    assert full.stage2.has_trajectory
    assert full.conflict is not None and lean.conflict is None
    assert full.region.grid_separates is not None and lean.region.grid_separates is None
    assert np.isfinite(full.stage2.tip_simulated).all() and lean.stage2.tip_error_max is None
    assert full.stage2.w_upper.size and not lean.stage2.w_upper.size
    assert full.stage1.cond.size and not lean.stage1.cond.size
    assert full.stage2.feet.leg_tau.size and not lean.stage2.feet.leg_tau.size  # no bound set
    bounded = analyze(_scenario(REGIMES["leg_torque"]), parts=())
    assert bounded.stage2.feet.leg_peak  # bounds.leg_torque_max set: checked, so computed
    # what every verdict reads is there and the same
    assert lean.stage2.feet is not None and lean.region.point_modes == full.region.point_modes
    assert lean.gait_reason == full.gait_reason
    with pytest.raises(ValueError, match="missing: conflict, details, raster, simulation"):
        lean.to_dict()
    with pytest.raises(ValueError, match="unknown analysis parts: plots"):
        analyze(sc, parts=("plots",))


def test_a_sweep_point_computes_the_parts_its_fields_need() -> None:
    data = {**FAST, **REGIMES["legs_welded"]}
    full = _untimed(summary_dict(analyze(scenario_from_dict(data))))
    default = evaluate(data)
    assert (
        set(default["summary"])
        == set(default_fields())
        == set(full) - set(SUMMARY_NEEDS) | {"timing_ms"}
    )
    assert _untimed(default["summary"]) == {k: full[k] for k in full if k not in SUMMARY_NEEDS}
    asked = evaluate(data, ["tip_error_max_m", "gait_feasible", "sdot0"])
    assert asked["summary"] == {k: full[k] for k in ("tip_error_max_m", "gait_feasible", "sdot0")}
    assert parts_for(["tip_error_max_m", "mu_crutch"]) == {"simulation"}
    assert left_out(None) == {"tip_error_max_m": ["simulation"]}
    assert left_out(["tip_error_max_m"]) == {}
