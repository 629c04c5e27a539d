"""Stage 1 (eqs. 19–22) against MuJoCo: eq. (21) solved with MuJoCo's own M, C + G and tip
Jacobian must give the engine's 7 efforts and Λ to 1e-6 of each quantity's peak."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from engine.errors import ParameterError, ReachabilityError
from engine.params import Body, Crutch, Gait, Sampling, Scenario
from engine.stage1 import ACTUATOR_NAMES, stage1_analysis

pytest.importorskip("mujoco")

from engine.verify import TOL_STAGE1, format_table, simulate_stage1, verify_stage1  # noqa: E402

EFFORTS = (*ACTUATOR_NAMES, "lambda_t", "lambda_n")


def test_default_scenario_agrees():
    report = verify_stage1(Scenario())
    assert report.passed, format_table(report)
    for name in EFFORTS:
        assert report.check(name).error < TOL_STAGE1
    # In practice the two codes agree to round-off.
    assert max(report.check(n).error for n in EFFORTS) < 1e-12


def test_wrong_engine_mass_is_caught():
    sc = Scenario(sampling=Sampling(rate_hz=200.0))
    wrong = dataclasses.replace(sc, body=dataclasses.replace(sc.body, M4=6.0))
    report = verify_stage1(sc, engine_scenario=wrong)
    assert not report.passed
    failed = {c.name for c in report.failures}
    assert {"lambda_n", "f6", "M", "G"} <= failed
    assert "FAILED" in format_table(report)


def test_a_given_result_is_used():
    sc = Scenario(sampling=Sampling(rate_hz=200.0))
    res = stage1_analysis(sc)
    bad = dataclasses.replace(res, actuators=res.actuators * (1 + 1e-5))
    assert verify_stage1(sc, res).passed
    assert not verify_stage1(sc, bad).passed


scenarios = st.builds(
    lambda body, crutch, gait: Scenario(
        body=body, crutch=crutch, gait=gait, sampling=Sampling(rate_hz=100.0)
    ),
    body=st.builds(
        Body,
        L1=st.floats(0.36, 0.46),
        L2=st.floats(0.36, 0.46),
        L3=st.floats(0.06, 0.15),
        L4=st.floats(0.3, 0.5),
        M1=st.floats(1.5, 5.0),
        M2=st.floats(2.0, 7.0),
        M3=st.floats(3.0, 10.0),
        M4=st.floats(3.0, 10.0),
        motor_masses=st.lists(st.floats(0.0, 0.6), min_size=9, max_size=9).map(tuple),
        com_fractions=st.lists(st.floats(0.3, 0.7), min_size=7, max_size=7).map(tuple),
    ),
    crutch=st.builds(
        Crutch,
        L5=st.floats(0.4, 0.6),
        L6=st.floats(0.8, 1.2),
        M5=st.floats(1.0, 6.0),
        M6=st.floats(1.0, 6.0),
    ),
    gait=st.builds(
        Gait, d=st.floats(0.2, 0.32), td_fraction=st.floats(0.1, 0.3), H_ao=st.floats(0.12, 0.2)
    ),
)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios)
def test_random_scenarios_agree(sc):
    try:
        res = stage1_analysis(sc)
    except (ReachabilityError, ParameterError):
        assume(False)
    report = verify_stage1(sc, res)
    assert report.passed, format_table(report)


def test_forward_simulation_tracks_the_plan_at_first():
    """Open loop the plan is unstable (drift ∝ e^{≈30 t}), but over the first 100 ms MuJoCo,
    driven by the engine's efforts with the tip held, stays on the plan and on Λ."""
    report = simulate_stage1(Scenario(), horizon=0.1, drift_tol=1e-6)
    assert report.passed, format_table(report)
    assert report.check("sim lambda_n (first 100 ms)").error < 1e-3
    assert report.check("sim tip off its ground point").max_abs < 1e-6
    assert np.isfinite(report.data["growth_rate"])
