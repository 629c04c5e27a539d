"""Drives (issue 28, MODEL.md N-DR1–N-DR6): parameters and presets, one limit per actuator,
the armature term, and the sizing checked against independent recomputations."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from engine_checks import trapz_positive

from engine import dynamics
from engine.catalogue import load_catalogue
from engine.drives import limits, resolve
from engine.errors import ParameterError
from engine.model import full_model
from engine.params import ACTUATOR_NAMES, Drive, Scenario, scenario_from_dict
from engine.pipeline import analyze
from engine.presets import lumbar_actuator
from engine.sizing import (
    Group,
    _columns_into,
    _first_over,
    _second_into,
    column_work,
    needs,
    positive_work,
    rms,
    segment_work,
)
from engine.stage1 import ACTUATED

FAST = {"sampling": {"rate_hz": 500.0, "stage2_grid": 1001}}
#: The plan's demand sized when no trajectory exists under the drives (N-DR3) takes its path and
#: efforts linear between the stage-2 grid's points: within (Δs)²/8·|τ″| of the exact ones,
#: measured 3.3e-6 relative (τ5, f6 peaks) on FAST's 1001 points, 1.0e-6 on the default 2001.
DEMAND_REL = 2e-5


def _sc(drives: dict, **groups) -> Scenario:
    return scenario_from_dict({**FAST, **groups, "drives": drives})


@pytest.fixture(scope="module")
def paper():
    return analyze(scenario_from_dict(FAST))


# ---- parameters ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("drive", "field", "match"),
    [
        ({"peak": -1.0}, "drives.tau5.peak", "positive"),
        ({"peak": math.inf}, "drives.tau5.peak", "finite"),
        ({"continuous": 0.0}, "drives.tau5.continuous", "positive"),
        ({"max_speed": -2.0}, "drives.tau5.max_speed", "positive"),
        ({"max_power": math.nan}, "drives.tau5.max_power", "finite"),
        ({"gear_ratio": 0.0}, "drives.tau5.gear_ratio", "positive"),
        ({"efficiency": 0.0}, "drives.tau5.efficiency", r"\(0.0, 1.0\]"),
        ({"efficiency": 1.2}, "drives.tau5.efficiency", r"\(0.0, 1.0\]"),
        ({"rotor_inertia": -1e-5}, "drives.tau5.rotor_inertia", "negative"),
    ],
)
def test_bad_ratings_name_the_field(drive: dict, field: str, match: str) -> None:
    with pytest.raises(ParameterError, match=match) as err:
        _sc({"preset": "custom", "tau5": drive})
    assert err.value.field == field


def test_unknown_preset_lists_the_known_ones_and_none_refuses_fields() -> None:
    with pytest.raises(ParameterError) as err:
        _sc({"preset": "harmonic"})
    assert err.value.field == "drives.preset"
    for name in load_catalogue().preset_names():
        assert name in err.value.reason
    with pytest.raises(ParameterError, match="custom"):
        _sc({"tau5": {"peak": 100.0}})


def test_a_preset_takes_the_catalogue_figures_and_given_fields_override_them() -> None:
    cat = load_catalogue()
    sc = _sc({"preset": "myactuator-x8-120", "tau5": {"peak": 150.0}})
    chosen = resolve(sc.drives)
    no_motor = {"tau4", "tau1l"}  # the paper concept: no lumbar or stance-ankle motor
    assert set(chosen) == set(cat.presets["myactuator-x8-120"].drives) - no_motor
    entry = cat.entries["myactuator-x8-120"].figures
    assert chosen["tau5"].peak == 150.0 and chosen["tau5"].continuous == entry["continuous"]
    assert chosen["tau3l"] == Drive(**entry)
    lim = limits(sc)
    assert lim.scenario.bounds.tau5_max == 150.0 and lim.source["tau5"] == "drives.tau5.peak"
    assert lim.source["f6"] == "bounds.f6_max" and lim.scenario.bounds.f6_max == 2700.0
    assert lim.scenario.bounds.leg_torque_max == entry["peak"]


def test_under_none_nothing_changes(paper) -> None:
    """The paper's scope: no armature, the bounds as given, no drive verdict, drives_ok null."""
    sc = scenario_from_dict(FAST)
    assert full_model(sc).armature is None and limits(sc).scenario is sc
    s = paper.to_dict()["summary"]
    assert s["drives_ok"] is None and s["gait_reason"]["code"] == "crutch_slip_stage1"
    assert all(
        a["fits"] is None and not a["limits"] for a in paper.sizing.to_dict()["actuators"].values()
    )


def test_drives_rated_at_the_paper_bounds_reproduce_the_paper_bit_for_bit(paper) -> None:
    """A custom τ5/f6 drive whose peaks are the paper's bounds: the same interval and
    trajectory to the last bit (the bounds are replaced, not added to)."""
    a = analyze(_sc({"preset": "custom", "tau5": {"peak": 4100.0}, "f6": {"peak": 2700.0}}))
    assert a.sizing.actuators["tau5"].bound_source == "drives.tau5.peak"
    for name in ("tau5", "f6", "sdot", "t"):
        np.testing.assert_array_equal(getattr(a.stage2, name), getattr(paper.stage2, name))
    assert a.stage2.interval.lo == paper.stage2.interval.lo
    assert a.stage2.interval.hi == paper.stage2.interval.hi
    assert a.sizing.drives_ok is True


# ---- armature ------------------------------------------------------------------------------


def test_armature_adds_N2_Jm_qdd_and_to_the_mass_matrix() -> None:
    """ID with armature − ID without = N²·J_m ⊙ q̈ at the driven joints, and FD(ID(q̈)) = q̈
    with the armature (the mass matrix carries it too)."""
    drives = {"preset": "custom"}
    arm = {}
    for k, name in enumerate(ACTUATOR_NAMES):
        drives[name] = {"gear_ratio": 50.0 + 10 * k, "rotor_inertia": 1e-4 * (k + 1)}
        arm[ACTUATED[k]] = (50.0 + 10 * k) ** 2 * 1e-4 * (k + 1)
    sc, base = _sc(drives), scenario_from_dict(FAST)
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1, 1, (5, 9)) for _ in range(3))
    q[:, 5] = 0.5 + 0.3 * q[:, 5]
    m, m0 = full_model(sc), full_model(base)
    diff = dynamics.inverse_dynamics(m, q, qd, qdd) - dynamics.inverse_dynamics(m0, q, qd, qdd)
    expected = np.zeros(9)
    for j, a in arm.items():
        expected[j] = a
    np.testing.assert_allclose(diff, qdd * expected, rtol=1e-12, atol=1e-12)
    tau = dynamics.inverse_dynamics(m, q, qd, qdd)
    np.testing.assert_allclose(dynamics.forward_dynamics(m, q, qd, tau), qdd, atol=1e-10)


# ---- sizing --------------------------------------------------------------------------------


def test_power_and_work_equal_an_independent_recomputation_from_the_result(paper) -> None:
    """From the result's own arrays: stage1.tau/qd, stage2.tau5/f6/qd (and t), P = τω per
    stage, W± by the trapezoid with a tolerance from the grid, peak |P| and |ω| exactly."""
    r = paper.to_dict(arrays=True)
    s1, s2, sz = r["stage1"], r["stage2"], r["sizing"]["actuators"]
    joint = {"tau5": (4, "tau5", 1), "f6": (5, "f6", 2)}
    for name, (j, key, k) in joint.items():
        parts = [(s1["t"], s1["tau"][:, j] * s1["qd"][:, j]), (s2["t"], s2[key] * s2["qd"][:, k])]
        pos = [trapz_positive(t, p) for t, p in parts]
        neg = [trapz_positive(t, -p) for t, p in parts]
        a = sz[name]
        assert a["positive_work_J"] == pytest.approx(
            sum(w for w, _ in pos), abs=sum(e for _, e in pos)
        )
        assert -a["negative_work_J"] == pytest.approx(
            sum(w for w, _ in neg), abs=sum(e for _, e in neg)
        )
        assert a["peak_power_W"] == max(float(np.abs(p).max()) for _, p in parts)
        speed = max(np.abs(s1["qd"][:, j]).max(), np.abs(s2["qd"][:, k]).max())
        assert a["peak_speed"] == speed
        assert a["energy_J"] == a["positive_work_J"]  # η = 1 without a rated drive
    # the crutch swing dominates: hundreds of W and tens of J, not a rounding residue
    assert sz["tau5"]["peak_power_W"] > 500 and sz["f6"]["positive_work_J"] > 5
    per_step = sum(a["energy_J"] for a in sz.values())
    assert r["sizing"]["per_step_J"] == pytest.approx(per_step, rel=1e-12)
    assert r["sizing"]["Wh_per_km"] == pytest.approx(per_step / 3600 / 0.27 * 1000, rel=1e-12)


def test_each_stages_work_is_its_own_samples_positive_work(paper) -> None:
    """``stage_work``: W+ of each stage over that stage's samples alone (the trapezoid of the
    clipped τω with its bound at zero crossings, ``trapz_positive``), the stages adding up to
    the step's W+; the held legs do no work in stage 2 (ω = 0: exactly 0); the cycle's stage-1
    energy is the stage-1 sum (η = 1 without drives)."""
    sz = paper.sizing
    for name, a in sz.actuators.items():
        s = a.series
        assert len(a.stage_work) == len(s.stages) == 2, name
        for k, w in enumerate(a.stage_work):
            on = s.stage == k + 1
            want, err = trapz_positive(s.t[on], s.tau[on] * s.omega[on])
            assert w == pytest.approx(want, abs=err), (name, k)
        assert sum(a.stage_work) == pytest.approx(a.positive_work, rel=1e-12, abs=1e-12), name
    for name in ("tau2l", "tau3l", "tau3r", "tau2r", "tau1r"):
        assert sz.actuators[name].stage_work[1] == 0.0
    assert sz.actuators["tau5"].stage_work[1] > 5.0  # the crutch swing: not a rounding residue
    e1 = sum(a.stage_work[0] for a in sz.actuators.values())
    assert paper.cycle.energy.stage_J[0] == pytest.approx(e1, rel=1e-12)


def test_the_cycles_stage_1_energy_divides_the_lumbar_motors_work_by_its_drives_efficiency() -> (
    None
):
    """The lumbar preset under ``myactuator-x15-450``: stage 1's energy is each actuator's
    stage-1 W+ over its own drive's η, τ4's included (its hip drive at the lumbar joint, N-DR8);
    τ4 does positive work in stage 1 here, so an η of 1 in its place shows."""
    sc = scenario_from_dict({"drives": {"preset": "myactuator-x15-450"}}, lumbar_actuator())
    a = analyze(sc)
    chosen = resolve(sc.drives, "actuated")
    assert chosen["tau4"].efficiency < 1.0 and a.sizing.actuators["tau4"].stage_work[0] > 0.01
    want = sum(
        w.stage_work[0] / (chosen[n].efficiency if n in chosen and chosen[n].efficiency else 1.0)
        for n, w in a.sizing.actuators.items()
    )
    assert a.cycle.energy.stage_J[0] == pytest.approx(want, rel=1e-12)


def test_exact_positive_work_of_a_line_through_zero() -> None:
    """p from −1 to 3 over 1 s: ∫ max(p, 0) = ½·(3/4)·3 = 1.125 (the trapezoid of the clipped
    samples gives 1.5)."""
    assert positive_work(np.array([0.0, 1.0]), np.array([-1.0, 3.0])) == pytest.approx(1.125)


def _segment_work_by_arrays(dt: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``segment_work`` as array operations: the compiled kernel's reference."""
    pos, up = np.maximum(p, 0.0), p > 0
    seg = pos[..., 1:] + pos[..., :-1]
    a, b = p[..., :-1], p[..., 1:]
    cross = up[..., 1:] != up[..., :-1]
    if cross.any():
        ac, bc = a[cross], b[cross]
        hi, lo = np.maximum(ac, bc), np.minimum(ac, bc)
        seg[cross] = np.where(hi > lo, hi * hi / np.where(hi > lo, hi - lo, 1.0), 0.0)
    return seg * dt


def _rows(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Random rows with zeros, signed zeros, ties and zero crossings."""
    x = rng.choice([-2.0, 2.0, 0.5], size=shape) * rng.normal(size=shape)
    x[rng.random(shape) < 0.1] = 0.0
    x[rng.random(shape) < 0.05] = -0.0
    x[1] = np.round(x[1])  # ties of the peak
    x[2, :3] = -0.0
    return x


@pytest.mark.parametrize("seed", range(4))
def test_segment_work_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """``segment_work`` (the compiled ``_segments``) against the array version on rows (C and
    Fortran order, as the cycle's stage-3 powers come) and on one row, in the same memory
    order; ``positive_work`` (numpy's sum over it) bit for bit too."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 1200))
    t = np.cumsum(rng.uniform(1e-4, 1e-2, n))
    p = _rows(rng, (6, n))
    p[3, rng.integers(n, size=2)] = np.nan
    for x in (p, np.asfortranarray(p), p.T.copy().T, p[4]):
        got, want = segment_work(np.diff(t), x), _segment_work_by_arrays(np.diff(t), x)
        assert got.strides == want.strides and got.tobytes("A") == want.tobytes("A")
        work = 0.5 * np.sum(want, axis=-1)
        assert np.asarray(positive_work(t, x)).tobytes() == np.asarray(work).tobytes()


@pytest.mark.parametrize("seed", range(4))
def test_column_work_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """``column_work`` (the compiled ``_column_work``) against the array version's positive
    work of the powers τ·q̇ of the chosen columns, transposed as the cycle's stage-3 powers
    came (numpy's sum over the rows of a Fortran-ordered array), with the torques a C array
    and, as stage 3's come, columns of a wider one."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 1200))
    t = np.cumsum(rng.uniform(1e-4, 1e-2, n))
    tau, qd = _rows(rng, (n, 6)), _rows(rng, (n, 10))
    tau[rng.integers(n, size=2), 3] = np.nan
    qd[:, 0] = -0.0
    cols = (1, 2, 4, 5, 6, 0)
    wide = np.full((n, 11), np.nan)
    wide[:, 2:8] = tau
    for x in (tau, wide[:, 2:8]):
        p = (x * qd[:, list(cols)]).T
        want = 0.5 * np.sum(_segment_work_by_arrays(np.diff(t), p), axis=-1)
        assert column_work(t, x, qd, cols).tobytes() == want.tobytes()


@pytest.mark.parametrize("seed", range(4))
def test_first_over_kernel_is_the_array_version(seed: int) -> None:
    """The first sample above a rating (``sizing._first_over``): the array version's argmax
    of |x| > lim (of |x·y| for the power), 0 where none is, NaN never above."""
    rng = np.random.default_rng(seed)
    x, y, _ = _rows(rng, (3, 300))
    x[rng.integers(300, size=3)] = np.nan
    for lim in (0.0, 0.5, 1.0, 3.0, 1e9):
        assert _first_over(x, None, lim) == np.argmax(np.abs(x) > lim)
        assert _first_over(x, y, lim) == np.argmax(np.abs(x * y) > lim)


def test_columns_into_is_the_transposed_gather() -> None:
    """``sizing._columns_into``: stage 1's columns as table rows, as ``x[:, cols].T``."""
    rng = np.random.default_rng(0)
    x = _rows(rng, (50, 9))
    tab = np.full((4, 60), np.nan)
    _columns_into(x, np.array([3, 0, 8, 3]), tab)
    assert tab[:, :50].tobytes() == np.ascontiguousarray(x[:, [3, 0, 8, 3]].T).tobytes()
    assert np.isnan(tab[:, 50:]).all()


def test_second_into_is_the_row_copies() -> None:
    """``sizing._second_into``: stage 2's samples after stage 1's in the table rows, as the
    rows' copies of the efforts, the coordinates' q̇, q̈ (a crutch row) or a leg torque column
    and zeros (a held leg), bit for bit (NaN and signed zeros kept)."""
    rng = np.random.default_rng(1)
    k, n1 = 40, 7
    tau4, tau5, f6 = _rows(rng, (3, k))
    qd, qdd, leg_tau = _rows(rng, (k, 3)), _rows(rng, (k, 3)), _rows(rng, (k, 6))
    qd[3, 1], leg_tau[5, 2] = np.nan, np.nan
    leg, cols = np.array([False, True, False, True, False]), np.array([1, 2, 2, 5, 0])
    tabs = [np.full((5, n1 + k), 7.0) for _ in range(3)]
    _second_into(tau4, tau5, f6, qd, qdd, leg_tau, leg, cols, n1, *tabs)
    want = [np.full((5, n1 + k), 7.0) for _ in range(3)]
    efforts, zero = (tau4, tau5, f6), np.zeros(k)
    for r, (held, c) in enumerate(zip(leg, cols, strict=True)):
        rows = (leg_tau[:, c], zero, zero) if held else (efforts[c], qd[:, c], qdd[:, c])
        for tab, x in zip(want, rows, strict=True):
            tab[r, n1:] = x
    for got, w in zip(tabs, want, strict=True):
        assert got.tobytes() == w.tobytes()


def _needs_by_arrays(g: Group) -> dict:
    """``needs`` as array operations (``segment_work``, ``rms``, numpy's sums and argmax): the
    compiled kernel's reference."""
    t, tau, om = g.t, g.tau, g.omega
    p, dt = tau * om, np.diff(t)
    pos, net = _segment_work_by_arrays(dt, p), (p[:, 1:] + p[:, :-1]) * dt
    cuts = np.flatnonzero(np.diff(g.stage)) + 1
    w_stage, w_pos, w_net = [], np.zeros(len(g.names)), np.zeros(len(g.names))
    for lo, hi in zip([0, *cuts], [*cuts, t.size], strict=True):
        w_stage.append(0.5 * np.sum(pos[:, lo : hi - 1], axis=-1))
        w_pos += w_stage[-1]
        w_net += 0.5 * np.sum(net[:, lo : hi - 1], axis=-1)
    rows = np.arange(len(g.names))
    at = [np.abs(x).argmax(axis=1) for x in (tau, om, p)]
    peaks = [np.abs(x[rows, k]) for x, k in zip((tau, om, p), at, strict=True)]
    return {
        "at": np.array(at),
        "peaks": np.array(peaks),
        "times": t[np.array(at)],
        "rms": rms(t, tau, dt),
        "w_pos": w_pos,
        "w_minus": np.array([min(0.0, w) for w in (w_net - w_pos).tolist()]),
        "w_stage": np.array(w_stage),
    }


@pytest.mark.parametrize("seed", range(6))
def test_needs_kernel_is_the_array_version_bit_for_bit(seed: int) -> None:
    """``needs`` (the compiled ``_needs``) against the array version on random rows with zeros,
    signed zeros, NaN, zero crossings and ties, one to three stages of 1–1500 samples: every
    figure bit for bit (numpy's pairwise sums, the first extreme, the first NaN)."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 1500, size=rng.integers(1, 4))
    sizes[0] += 1
    n = int(sizes.sum())
    t = np.cumsum(rng.uniform(1e-4, 1e-2, n))
    stage = np.repeat(np.arange(1, sizes.size + 1), sizes)
    tau, om = _rows(rng, (9, n)), _rows(rng, (9, n))
    tau[3, rng.integers(n)] = np.nan
    om[4, rng.integers(n, size=2)] = np.nan
    tau[5] = 0.0
    om[6, 0] = np.nan
    names = tuple(f"a{i}" for i in range(9))
    g = Group(names, t, stage, ("stage1",), tau, om, np.zeros_like(tau))
    got, want = needs(g), _needs_by_arrays(g)
    cols = {k: np.array([[got[n][k]] for n in names])[:, 0] for k in got[names[0]]}
    for key, have in (
        ("at", np.array([cols["peak_k"]])),
        ("peaks", np.array([cols["peak"], cols["peak_speed"], cols["peak_power"]])),
        ("times", np.array([cols["peak_t"], cols["peak_speed_t"], cols["peak_power_t"]])),
        ("rms", cols["rms"]),
        ("w_pos", cols["positive_work"]),
        ("w_minus", cols["negative_work"]),
        ("w_stage", cols["stage_work"].T),
    ):
        ref = want[key][:1] if key == "at" else want[key]
        assert have.tobytes() == np.asarray(ref, dtype=have.dtype).tobytes(), key


def test_efficiency_scales_energy_and_regeneration(paper) -> None:
    a = analyze(_sc({"preset": "custom", "tau5": {"peak": 4100.0, "efficiency": 0.8}}))
    s, p = a.sizing.actuators["tau5"], paper.sizing.actuators["tau5"]
    assert s.energy == pytest.approx(p.positive_work / 0.8, rel=1e-12)
    assert s.regeneration == pytest.approx(-p.negative_work * 0.8, rel=1e-12)


@pytest.mark.parametrize("factor", [0.99, 1.01])
def test_a_drive_just_below_the_need_fails_and_just_above_passes(paper, factor: float) -> None:
    """τ5's need on the paper's step (its stage-2 peak): a drive 1 % below fails with
    drive_peak_torque naming tau5, the stage and the time of the peak; 1 % above fits."""
    need = float(np.abs(paper.stage2.tau5).max())
    k = int(np.argmax(np.abs(paper.stage2.tau5)))
    t_peak = float(paper.stage2.t[k] + paper.stage1.motion.t[-1])
    a = analyze(_sc({"preset": "custom", "tau5": {"peak": factor * need}}))
    sz = a.sizing.actuators["tau5"]
    # 1 % below, the need is the plan's demand, its path linear between the grid's points
    assert sz.peak == pytest.approx(need, rel=DEMAND_REL if factor < 1 else 1e-12)
    if factor < 1:
        assert a.sizing.drives_ok is False and [r.code for r in sz.limits] == ["drive_peak_torque"]
        detail = sz.limits[0].detail
        assert detail.startswith("tau5 needs") and f"t = {t_peak:.3f} s" in detail
        assert "stage 2" in detail
        assert a.sizing.stage2_trajectory == "bounds"  # none exists under the weaker drive
        assert a.gait_reason.code == "crutch_slip_stage1"
        assert a.to_dict()["summary"]["drives_ok"] is False
    else:
        assert a.sizing.drives_ok is True and sz.fits is True and not sz.limits
        assert a.sizing.stage2_trajectory == "limits"


def test_a_failing_peak_names_the_stage_of_the_torque_peak_not_of_the_speed_peak(paper) -> None:
    """τ2l (the stance hip) peaks in torque while stage 2 holds the legs and in speed in stage 1:
    a drive 1 % below its need names stage 2 and the time of the torque peak."""
    s = paper.sizing.actuators["tau2l"].series
    kt, ko = int(np.argmax(np.abs(s.tau))), int(np.argmax(np.abs(s.omega)))
    assert (s.stage[kt], s.stage[ko]) == (2, 1)
    need = float(np.abs(s.tau[kt]))
    a = analyze(_sc({"preset": "custom", "tau2l": {"peak": 0.99 * need}}))
    sz = a.sizing.actuators["tau2l"]
    assert [r.code for r in sz.limits] == ["drive_peak_torque"]
    k = int(np.argmax(np.abs(sz.series.tau)))
    assert sz.series.stage[k] == 2
    assert f"at t = {sz.series.t[k]:.3f} s (stage 2;" in sz.limits[0].detail


def test_speed_and_continuous_checks_fail_by_name(paper) -> None:
    s = paper.sizing.actuators["f6"]
    a = analyze(
        _sc(
            {
                "preset": "custom",
                "f6": {
                    "peak": 2700.0,
                    "max_speed": 0.99 * s.peak_speed,
                    "continuous": 0.99 * s.rms,
                    "max_power": 1.01 * s.peak_power,
                },
            }
        )
    )
    codes = [r.code for r in a.sizing.actuators["f6"].limits]
    assert codes == ["drive_continuous_torque", "drive_speed"]
    assert "m/s" in a.sizing.actuators["f6"].limits[1].detail


def _weak_presets() -> list[str]:
    """The catalogue presets whose τ5 drive is rated below the paper's τ5 need (313 N·m, N-DR4)."""
    cat = load_catalogue()
    return [
        p.id
        for p in cat.presets.values()
        if "tau5" in p.drives and cat.entries[p.drives["tau5"]].figures["peak"] < 300.0
    ]


@pytest.mark.parametrize("preset", _weak_presets())
def test_done_when_a_realistic_preset_fails_tau5_and_keeps_the_first_condition(
    paper, preset: str
) -> None:
    """The paper's default under a catalogue preset weaker than τ5's need (its stage-2 peak
    under the paper's bounds, from the stage-2 arrays): drives_ok false, drive_peak_torque in
    tau5's limits with the need, and the first failing condition still the crutch slipping in
    stage 1."""
    need = float(np.abs(paper.stage2.tau5).max())
    a = analyze(_sc({"preset": preset}))
    d = a.to_dict()
    assert d["summary"]["drives_ok"] is False
    assert d["summary"]["gait_reason"]["code"] == "crutch_slip_stage1"
    tau5 = d["sizing"]["actuators"]["tau5"]
    assert tau5["drive"]["peak"] < need
    assert "drive_peak_torque" in [r["code"] for r in tau5["limits"]]
    assert tau5["peak"] == pytest.approx(need, rel=DEMAND_REL)
    assert tau5["bound_source"] == "drives.tau5.peak"
    unrated = [k for k in ("continuous", "max_speed", "max_power") if tau5["drive"][k] is None]
    assert tau5["not_checked"] == unrated
    assert d["sizing"]["actuators"]["f6"]["bound_source"] == "bounds.f6_max"
    assert a.stage2.reason.code != "feasible"  # stage 2 runs on the drive's limit


def test_done_when_under_none_every_verdict_is_todays(paper, monkeypatch) -> None:
    """Under drives.preset "none" the summary — every verdict, interval and reason — is the
    one the analysis gives without any sizing at all (engine.pipeline.sizing_of left out), for
    the paper's step and the lumbar concept; only the sizing's own keys differ."""
    from engine import pipeline
    from engine.params import scenario_to_dict
    from engine.presets import lumbar_actuator

    lumbar = scenario_from_dict(
        {
            **scenario_to_dict(lumbar_actuator()),
            **FAST,
            "sampling": {**FAST["sampling"], "topp_grid": 151},
        }
    )
    own = ("timing_ms", "drives_ok", "energy_per_step_J")
    with_sizing = [paper, analyze(lumbar)]
    monkeypatch.setattr(pipeline, "sizing_of", lambda *args: None)
    without = [analyze(scenario_from_dict(FAST)), analyze(lumbar)]
    for a, b in zip(with_sizing, without, strict=True):
        sa, sb = a.to_dict()["summary"], b.to_dict()["summary"]
        assert sa["drives_ok"] is None and sa["energy_per_step_J"] > 0
        assert {k: v for k, v in sa.items() if k not in own} == {
            k: v for k, v in sb.items() if k not in own
        }
        assert a.bounds_applied is a.scenario  # the bounds as given: no drive replaced one


def test_candidates_margins_are_the_catalogue_over_the_need(paper) -> None:
    cat = load_catalogue()
    for name, s in paper.sizing.actuators.items():
        ids = {c["id"] for c in s.candidates}
        for e in cat.entries.values():
            if e.kind != ("linear" if name == "f6" else "rotary"):
                assert e.id not in ids
                continue
            f = e.figures
            ok = f["peak"] >= s.peak and (f["max_speed"] is None or f["max_speed"] >= s.peak_speed)
            ok = ok and (f["continuous"] is None or f["continuous"] >= s.rms)
            assert (e.id in ids) == ok, (name, e.id)
        for c in s.candidates:
            assert c["peak_margin"] == pytest.approx(
                cat.entries[c["id"]].figures["peak"] / s.peak - 1
            )


def test_candidates_follow_the_catalogue_they_are_drawn_from(monkeypatch) -> None:
    """The rating tables are formed once per catalogue: a different catalogue (here the shipped
    one without its strongest rotary drive) gives its own candidates, and the shipped one again
    gives the shipped candidates."""
    from engine import sizing

    cat = load_catalogue()
    need = {"tau5": {"peak": 1.0, "rms": 0.0, "peak_speed": 0.0, "peak_power": 0.0}}
    shipped = {c["id"] for c in sizing.candidates(need)["tau5"][0]}
    strongest = max(shipped, key=lambda i: cat.entries[i].figures["peak"])
    fewer = dataclasses.replace(
        cat, entries={k: e for k, e in cat.entries.items() if k != strongest}
    )
    monkeypatch.setattr(sizing, "load_catalogue", lambda: fewer)
    assert {c["id"] for c in sizing.candidates(need)["tau5"][0]} == shipped - {strongest}
    monkeypatch.setattr(sizing, "load_catalogue", lambda: cat)
    assert {c["id"] for c in sizing.candidates(need)["tau5"][0]} == shipped


def test_gear_ratio_range_ends_meet_the_step_exactly() -> None:
    """At the range's low end the rescaled peak (or continuous) equals the need, at its high end
    the rescaled speed limit does (J_m unknown: closed form)."""
    a = analyze(_sc({"preset": "myactuator-x15-450"}))
    s = a.sizing.actuators["tau5"]
    d = s.drive
    lo, hi = s.gear_ratio_range
    n0 = d.gear_ratio
    assert max(s.peak / (d.peak * lo / n0), s.rms / (d.continuous * lo / n0)) == pytest.approx(1)
    assert s.peak_speed / (d.max_speed * n0 / hi) == pytest.approx(1)
    assert lo < n0 < hi  # the X15-450 fits τ5 at its own ratio


def test_speed_limit_bounds_the_interval_and_the_trajectory_meets_it() -> None:
    """|θ̇5| = |θ5′|·ṡ ≤ max_speed enters stage 2's interval (legs welded, the paper's scope):
    at sdot0 = "highest" with the speed limit binding, the upper end is drive_speed and the
    trajectory's peak speed reaches the limit from below (to the resampling of the time law);
    a limit 10 % under the lowest swing's speed leaves no interval, and the sizing names the
    speed on the plan's demand."""
    welded = {"options": {"stage2_contacts": "legs_welded"}}
    base = analyze(scenario_from_dict({**FAST, **welded}))
    speed = float(np.abs(base.stage2.qd[:, 1]).max())
    top = {"options": {"stage2_contacts": "legs_welded", "sdot0": "highest"}}
    a = analyze(_sc({"preset": "custom", "tau5": {"max_speed": 1.5 * speed}}, **top))
    assert a.stage2.interval.hi_limit.code == "drive_speed"
    assert a.stage2.interval.hi < analyze(scenario_from_dict({**FAST, **top})).stage2.interval.hi
    peak = float(np.abs(a.stage2.qd[:, 1]).max())
    assert 1.5 * speed * (1 - 1e-2) < peak <= 1.5 * speed * (1 + 1e-9)
    b = analyze(_sc({"preset": "custom", "tau5": {"max_speed": 0.9 * speed}}, **welded))
    assert not b.stage2.feasible and b.stage2.reason.code == "drive_speed"
    assert b.sizing.stage2_trajectory == "bounds" and b.sizing.drives_ok is False
    assert [r.code for r in b.sizing.actuators["tau5"].limits] == ["drive_speed"]
