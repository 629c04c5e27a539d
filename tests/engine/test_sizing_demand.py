"""The sizing's demand run (MODEL.md N-DR3): ``stage2.demand_motion``, the lean route under eq.
(27)'s law, is ``stage2_solution`` of the demand scenario bit for bit in everything the sizing
reads, and the sizing on it is the sizing on that ``Stage2Result``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine import pipeline
from engine.params import Drives, scenario_from_dict
from engine.sizing import size_step
from engine.stage2 import demand_motion, stage2_solution
from engine.stage2.exact import RowExtrema, row_extrema
from engine.stage2.solve import _affine, _demand_interval

FAST = {"sampling": {"rate_hz": 500.0, "stage2_grid": 1001}}

#: Scenarios whose stage 2 has no trajectory under the drives (the demand run sizes the step).
CASES = {
    "paper mina-v2": {"drives": {"preset": "mina-v2"}},
    "welded mina-v2": {
        "drives": {"preset": "mina-v2"},
        "options": {"stage2_contacts": "legs_welded"},
    },
    "spring mina-v2": {
        "drives": {"preset": "mina-v2"},
        "joints": {"lumbar": {"kind": "spring", "stiffness": 30.0}},
    },
    "locked ankles": {"drives": {"preset": "mina-v2"}, "options": {"stage2_ankles": "locked"}},
    # only the crutch's drive: no held actuator rated, no leg_torque_max, no leg torques
    "no legs": {"drives": {"preset": "custom", "tau5": {"peak": 40.0}}},
}


def _captured(groups: dict):
    """``sizing_of``'s arguments in the analysis of the scenario."""
    sc = scenario_from_dict({**FAST, **groups})
    got = {}
    real = pipeline.sizing_of

    def spy(*args):
        got["args"] = args
        return real(*args)

    pipeline.sizing_of = spy
    try:
        pipeline.analyze(sc, parts=())
    finally:
        pipeline.sizing_of = real
    return got["args"]


def _general(user, lim, setup, model, on_grid):
    """The demand through ``stage2_solution`` (the route of every other time law)."""
    demand = dataclasses.replace(
        lim.scenario,
        bounds=dataclasses.replace(user.bounds, leg_torque_max=lim.scenario.bounds.leg_torque_max),
        joints=user.joints,
        drives=Drives(),
    )
    return stage2_solution(demand, setup, model, open_loop=False, details=False, grid_of=on_grid)[0]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("case", list(CASES))
def test_demand_motion_is_the_demand_stage2_solution_bit_for_bit(case: str) -> None:
    user, lim, setup, model, s1, s2, on_grid = _captured(CASES[case])
    assert not s2.has_trajectory and lim.drives  # the demand run is what sizes the step
    ref = _general(user, lim, setup, model, on_grid)
    bounds = (user.bounds.tau5_max, user.bounds.f6_max)
    leg_max = lim.scenario.bounds.leg_torque_max
    got = demand_motion(lim.scenario, setup, model, on_grid, bounds, leg_max)
    assert (got is not None) == ref.has_trajectory
    if got is None:
        return
    for name in ("t", "tau4", "tau5", "f6", "qd", "qdd"):
        assert _same(getattr(got, name), getattr(ref, name)), name
    assert ref.feet is not None
    assert _same(got.leg_tau, ref.feet.leg_tau)
    assert (leg_max is None) == (got.leg_tau.shape[0] == 0)
    # the sizing on either is the same, to the last bit of every figure
    a = size_step(user, lim, s1, got, "bounds").to_dict(arrays=True)
    b = size_step(user, lim, s1, ref, "bounds").to_dict(arrays=True)
    assert repr(a) == repr(b)
    for n, x in a["actuators"].items():
        for k, v in x["operating_points"].items():
            assert _same(v, b["actuators"][n]["operating_points"][k]), (n, k)


@pytest.mark.parametrize("case", list(CASES))
def test_demand_interval_is_affine_with_the_scenarios_bounds(case: str) -> None:
    user, lim, setup, model, s1, s2, on_grid = _captured(CASES[case])
    bounds = (user.bounds.tau5_max, user.bounds.f6_max)
    sc, co, path, geo = lim.scenario, on_grid.co, on_grid.path, on_grid.geo
    assert on_grid.stall_rows is not None  # the reduction the demand takes over
    ref = _affine(sc, setup.model, geo, path, co, False, on_grid, bounds)
    got = _demand_interval(sc, setup.model, geo, path, co, on_grid, bounds)
    assert repr(got[:2]) == repr((ref.interval, ref.welded))
    assert got[2] is ref.law(0.0)


def test_row_extrema_head_keeps_a_failing_rows_shortfall() -> None:
    P = np.array([[1.0, 0.0, 2.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    R = np.array([[1.0, 1.0, 1.0], [1.0, -2.0, 1.0], [1.0, -3.0, 1.0]])
    rows = row_extrema(P, R)
    assert rows.shortfall is not None
    assert rows.head(1).shortfall is None and rows.head(2).shortfall == rows.shortfall
    joined = rows.head(1) + row_extrema(P[1:], R[1:])
    assert repr(joined) == repr(rows)


def test_row_extrema_joined_at_once_are_the_chained_sums() -> None:
    """``RowExtrema.join`` of three parts: the rows of (a + b) + c and its shortfall, that of
    the first part with a failing row (the second's here: R < 0 where P = 0 in its first row,
    the third's second row fails too), and None when no part fails."""
    P = np.array([[1.0, -1.0, 2.0], [0.0, 0.0, 1.0], [-1.0, 0.5, 0.0], [0.0, 3.0, 1.0]])
    R = np.array([[1.0, 1.0, 1.0], [1.0, -2.0, 1.0], [1.0, 2.0, 1.0], [-5.0, 1.0, 1.0]])
    a, b, c = row_extrema(P[:1], R[:1]), row_extrema(P[1:2], R[1:2]), row_extrema(P[2:], R[2:])
    assert b.shortfall is not None and c.shortfall is not None and b.shortfall != c.shortfall
    joined = RowExtrema.join(a, b, c)
    assert repr(joined) == repr((a + b) + c) == repr(row_extrema(P, R))
    assert joined.shortfall == b.shortfall and joined.ub_k.tolist() == [2, 2, 1, 1]
    assert RowExtrema.join(a, row_extrema(P[2:3], R[2:3])).shortfall is None


def test_the_sizings_records_hold_every_field_as_their_init_would() -> None:
    user, lim, setup, model, s1, s2, on_grid = _captured(CASES["paper mina-v2"])
    sized = pipeline.sizing_of(user, lim, setup, model, s1, s2, on_grid)
    for a in sized.actuators.values():
        for record in (a, a.series):
            names = [f.name for f in dataclasses.fields(record)]
            assert list(vars(record)) == names
            again = type(record)(**vars(record))
            assert repr(again) == repr(record) and again == record
            with pytest.raises(dataclasses.FrozenInstanceError):
                record.name = "x"  # type: ignore[misc]
