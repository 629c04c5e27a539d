"""The Plotly figure builders (app.views.figures) and the page's view data (app.views.page): valid
figures for feasible and infeasible scenarios, units on every axis, decimation, the page
payload's size and content."""

from __future__ import annotations

import json
import re

import numpy as np
import orjson
import plotly.graph_objects as go
import pytest

from app.services import CACHE, analysis_dict, resolve_scenario
from app.views import figures as F
from app.views import page as P
from app.views.figures.style import ACTUATOR_LABELS
from app.views.text import has_trajectory

#: The paper's scope (legs welded, A22): stage 2 feasible, so every panel draws a trajectory.
WELDED = {"options": {"stage2_contacts": "legs_welded"}}


@pytest.fixture(scope="module")
def paper() -> dict:
    return analysis_dict(resolve_scenario(WELDED))


@pytest.fixture(scope="module")
def infeasible() -> dict:
    r = analysis_dict(resolve_scenario({"bounds": {"tau5_max": 50, "f6_max": 50}}))
    assert not r["stage2"]["feasible"]
    return r


def _axes(fig: go.Figure) -> list:
    lay = fig.layout.to_plotly_json()
    return [lay[k] for k in lay if k.startswith(("xaxis", "yaxis"))]


@pytest.mark.parametrize("name", list(F.PANELS))
def test_every_figure_is_valid_with_units(paper, name):
    fig = F.figure(name, paper, max_points=300)
    assert isinstance(fig, go.Figure)
    assert fig.layout.title.text
    assert len(fig.data) >= 2
    titles = [a.get("title", {}).get("text", "") for a in _axes(fig)]
    titled = [t for t in titles if t]
    assert titled and all("[" in t and "]" in t for t in titled), titles
    json.loads(fig.to_json())  # serialisable


@pytest.mark.parametrize("name", list(F.PANELS))
def test_infeasible_stage2_still_draws(infeasible, name):
    fig = F.figure(name, infeasible, max_points=300)
    assert isinstance(fig, go.Figure)
    if name in ("fig11", "phase"):
        notes = " ".join(a.text for a in fig.layout.annotations)
        assert "infeasible" in notes


def test_infeasible_notes_read_as_plotly_draws_them(infeasible):
    """Why stage 2 is infeasible, in fig. 11 and the phase plane: the reason's plain ``text``
    (never its ``detail``, issue 32), ≤, ≥ and ṡ0 for <=, >= and sdot0, and two lines when
    longer than NOTE_CHARS characters, each within the ~130 characters of 13-px text a
    full-width panel holds at 1366 px (one line did not)."""
    reason = infeasible["stage2"]["reason"]
    for name in ("fig11", "phase"):
        (note,) = [
            a
            for a in F.figure(name, infeasible, max_points=300).layout.annotations
            if "infeasible" in a.text
        ]
        lines = note.text.split("<br>")
        assert len(lines) == (2 if len(note.text) > F.NOTE_CHARS else 1), lines
        assert all(len(line) <= 120 for line in lines), lines
        text = " ".join(lines)
        assert "<=" not in text and ">=" not in text and "sdot0" not in text
        assert text == F._plotly_text(f"Stage 2 infeasible: {reason['text']}")
        assert F._plotly_text(reason["detail"]) not in text


@pytest.fixture(scope="module")
def man() -> dict:
    """The patient builder's 1.75 m / 75 kg man: stage 2 is singular, nothing to swing."""
    from engine.anthropometry import Patient, patient_scenario

    return analysis_dict(patient_scenario(Patient(1.75, 75.0, "male")))


@pytest.mark.parametrize("name", list(F.PANELS))
def test_every_panel_draws_or_says_why_inside_its_frame(man, name):
    assert not man["stage2"]["feasible"] and man["stage2"]["conflict"] is None
    spec = F.spec(name, man, max_points=300)
    notes = [a for a in spec["layout"].get("annotations", []) if a.get("name") == "nothing-to-draw"]
    if spec["data"]:
        assert not notes
        return
    (note,) = notes
    assert spec["layout"]["annotations"] == [note]  # no subtitles over an empty frame
    assert spec["layout"]["shapes"][0]["type"] == "rect"  # the frame it sits in
    assert all(not v["visible"] for k, v in spec["layout"].items() if k[1:5] == "axis")
    lines = note["text"].split("<br>")
    assert all(len(line) <= F.MESSAGE_CHARS for line in lines), lines
    text = " ".join(lines)
    if name in ("fig11", "phase", "feet"):
        assert text.startswith("No crutch swing to draw.")
        assert F._plotly_text(man["stage2"]["reason"]["text"]) in text
        assert man["stage2"]["reason"]["detail"] not in text


@pytest.mark.parametrize(
    ("text", "lines"),
    [
        ("short", ["short"]),
        ("a: " + "x " * 30 + "but " + "y " * 30, ["a: " + "x " * 30, "but " + "y " * 29 + "y"]),
        ("word " * 40, None),  # no clause: at the space nearest the middle
    ],
)
def test_long_notes_break_into_two_lines(text, lines):
    got = F._two_lines(text.strip() if lines is None else text).split("<br>")
    if lines is None:
        assert len(got) == 2 and abs(len(got[0]) - len(got[1])) <= 5
    else:
        assert [g.rstrip() for g in got] == [line.rstrip() for line in lines]


def test_decimation_keeps_ends_and_bounds_points(paper):
    full = F.normal_force_spec(paper)
    thin = F.normal_force_spec(paper, max_points=100)
    t = paper["stage1"]["t"]
    assert len(full["data"][0]["x"]) == len(t)
    x = thin["data"][0]["x"]
    assert len(x) <= 100
    assert x[0] == pytest.approx(t[0]) and x[-1] == pytest.approx(t[-1])


def test_fig7_has_seven_actuators_and_toggleable_bounds(paper):
    spec = F.torque_spec(paper, 200)
    actuators = [tr for tr in spec["data"] if not tr.get("legendgroup")]
    assert len(actuators) == 7
    bounds = [tr for tr in spec["data"] if tr.get("legendgroup") in ("tb", "fb")]
    assert bounds and all(tr["visible"] == "legendonly" for tr in bounds)
    shown = F.torque_spec(paper, 200, show_bounds=True)
    assert all(tr["visible"] is True for tr in shown["data"] if tr.get("legendgroup"))
    # f6 is the d6 column of the generalised forces (eq. 19's E), drawn on its own axis.
    f6 = next(tr for tr in spec["data"] if tr["name"].startswith("f6"))
    col = paper["stage1"]["joint_names"].index("d6")
    assert f6["yaxis"] == "y2"
    assert f6["y"][0] == pytest.approx(paper["stage1"]["tau"][0][col], rel=1e-5)


def test_fig9_marks_users_and_critical_mu(paper):
    data = F.friction_spec(paper, 200)["data"]
    mu = paper["scenario"]["friction"]["mu_crutch"]
    crit = paper["stage1"]["mu_crutch"]
    user = next(tr for tr in data if tr["name"] == "μ crutch tip (yours)")
    critical = next(tr for tr in data if tr["name"].startswith("critical μ crutch"))
    assert set(user["y"]) == {mu} and f"{mu:.4g}" in " ".join(user["text"])
    assert set(critical["y"]) == {crit} and f"{crit:.4g}" in " ".join(critical["text"])
    # Names carry no numbers: a new scenario changes the data only (the page's fast path).
    other = analysis_dict(resolve_scenario({"friction": {"mu_crutch": 0.9}}))
    assert [tr["name"] for tr in F.friction_spec(other, 200)["data"]] == [tr["name"] for tr in data]


def test_bound_lines_are_one_trace_each(paper):
    b = paper["scenario"]["bounds"]
    spec = F.torque_spec(paper, 200)
    tb = next(tr for tr in spec["data"] if tr.get("legendgroup") == "tb")
    assert [y for y in tb["y"] if y is not None] == [b["tau5_max"]] * 2 + [-b["tau5_max"]] * 2
    assert tb["x"][2] is None and len(tb["x"]) == len(tb["y"]) == 5


def test_panel_structure_does_not_depend_on_the_numbers(paper):
    """What the page compares to choose its fast path: everything but data arrays, texts and
    axis ranges."""
    other = analysis_dict(resolve_scenario({"body": {"M4": 5.5}, **WELDED}))

    def structure(spec: dict) -> str:
        data = [{k: v for k, v in tr.items() if k not in ("x", "y", "text")} for tr in spec["data"]]
        lay = {
            k: {a: b for a, b in v.items() if a != "range"} if k[1:5] == "axis" else v
            for k, v in spec["layout"].items()
            if k != "meta"
        }
        return json.dumps([data, lay], sort_keys=True, default=str)

    for name, f in F.PANELS.items():
        assert structure(f(paper, 200)) == structure(f(other, 200)), name


def test_cycle_timeline_bars_are_the_stage_times_in_their_verdicts(paper):
    """Three bars side by side over [t0, t0 + T1 + T2 + T3], each as wide as its stage's time
    and in the trace of its verdict (stage 1's contacts and friction, stage 2 feasible and
    executable, stage 3's verdict); the impacts at their times."""
    spec = F.spec("cycle", paper)
    cy, sm = paper["cycle"], paper["summary"]
    bars = {tr["name"]: tr for tr in spec["data"] if tr.get("fill") == "toself"}
    verdict = {
        1: sm["contact_ok"] and sm["no_slip_crutch"] and sm["no_slip_foot"],
        2: sm["stage2_feasible"] and sm["stage2_executable"],
        3: sm["stage3_feasible"],
    }
    found = {}
    for name, tr in bars.items():
        x = [v for v in tr["x"] if v is not None]
        for k in range(0, len(x), 5):
            found[(round(x[k], 5), round(x[k + 1], 5))] = name
    t = paper["stage1"]["t"][0]
    for k, T in enumerate(cy["stage_times_s"], start=1):
        key = (round(t, 5), round(t + T, 5))
        assert found[key] == ("stage holds" if verdict[k] else "stage fails"), k
        t += T
    assert t - paper["stage1"]["t"][0] == pytest.approx(cy["step_time_s"], rel=1e-5)
    marks = next(tr for tr in spec["data"] if tr["name"] == "impacts")
    assert marks["x"] == pytest.approx([i["t"] for i in cy["impacts"]], rel=1e-5)
    assert spec["layout"]["meta"]["cursor"][0]["kind"] == "t"


def test_fig11_tip_paths_and_cursor(paper):
    spec = F.stage2_spec(paper, 150)
    names = {tr["name"] for tr in spec["data"]}
    assert {"desired (s = t)", "time-scaled", "simulated (eq. 29)"} <= names
    kinds = [c["kind"] for c in spec["layout"]["meta"]["cursor"]]
    assert kinds.count("t") == 3 and "point" in kinds


def test_fig12_region_point_and_segment(paper):
    spec = F.region_spec(paper)
    names = " ".join(tr["name"] for tr in spec["data"])
    assert "lift-off region" in names and "time-scaling point (inside)" in names
    assert "feasible-ṡ0 segment" in names


def test_phase_plane_band_and_limits(paper):
    spec = F.phase_spec(paper, 200)
    band = next(tr for tr in spec["data"] if tr.get("fill") == "tonexty")
    assert all(v is not None and np.isfinite(v) for v in band["y"])  # inf capped for display
    texts = " ".join(" ".join(tr.get("text") or []) for tr in spec["data"])
    lim = paper["stage2"]["interval_limits"]
    for end in ("lo", "hi"):  # as Plotly draws them: ≤, ≥
        assert F._plotly_text(lim[end]["constraint"]) in texts


#: The figures round to 6 significant digits (``figures._list``): a relative error ≤ 5e-6.
ROUNDED = 5e-6


def _drawn(spec: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    tr = next(tr for tr in spec["data"] if tr.get("name") == name)
    return np.array(tr["x"], dtype=float), np.array(tr["y"], dtype=float)


@pytest.mark.parametrize("end", ["lowest", "highest"])
def test_phase_plane_band_equals_the_sdot0_interval(end):
    """The band drawn is the ṡ0 interval's: the chosen w(s) from an end of the interval starts
    at that end's ṡ0², stays inside the band and touches it where the interval's limit says."""
    r = analysis_dict(resolve_scenario({"options": {**WELDED["options"], "sdot0": end}}))
    s2 = r["stage2"]
    spec = F.phase_spec(r, None)
    s, lower = _drawn(spec, "w lower")
    _, upper = _drawn(spec, "feasible band (bounds on τ5, f6; w > 0)")
    _, w = _drawn(spec, "chosen w(s) = ṡ²")
    lo, hi = s2["sdot0_interval"]
    v = lo if end == "lowest" else hi
    assert s2["sdot0"] == pytest.approx(v, rel=1e-6)
    assert w[0] == pytest.approx(v * v, rel=ROUNDED + 2e-6)
    assert np.all(w >= lower - ROUNDED * (w + lower))
    assert np.all(w <= upper + ROUNDED * (w + upper))
    gap = (w - lower) if end == "lowest" else (upper - w)
    k = int(np.argmin(gap))
    assert gap[k] <= 2 * ROUNDED * w.max()
    lim = s2["interval_limits"]["lo" if end == "lowest" else "hi"]
    assert s[k] == pytest.approx(lim["s"], abs=1.01 * (s[1] - s[0]))


def test_feet_panel_draws_the_feet_report(paper):
    """The feet panel's forces and friction ratios are ``stage2.feet``'s, sample for sample."""
    ft = paper["stage2"]["feet"]
    spec = F.feet_spec(paper, None)
    for name, y in (
        ("rear Fz", ft["rear"]["fz"]),
        ("front Fz", ft["front"]["fz"]),
        ("total Fz", ft["total_fz"]),
    ):
        t, drawn = _drawn(spec, name)
        np.testing.assert_allclose(t, ft["t"], rtol=ROUNDED, atol=1e-9)
        np.testing.assert_allclose(drawn, y, rtol=ROUNDED)
    for foot in ("rear", "front"):
        fx, fz = np.array(ft[foot]["fx"]), np.array(ft[foot]["fz"])
        _, drawn = _drawn(spec, f"{foot} |Fx|/Fz")
        pushing = fz > 0
        np.testing.assert_allclose(drawn[pushing], np.abs(fx / fz)[pushing], rtol=ROUNDED)


def test_verdicts_have_reasons(paper, infeasible):
    for r in (paper, infeasible):
        v = {x["id"]: x for x in P.verdicts(r)}
        assert set(v) == {
            "whole_step",
            "walking",
            "contact",
            "slip_crutch",
            "slip_foot",
            "stage2",
            "liftoff",
        }
        assert all(x["reason"] for x in v.values())
        assert P.verdicts(r)[0]["id"] == "whole_step"  # the strip starts with the whole step
    v = {x["id"]: x for x in P.verdicts(infeasible)}
    # the chip in plain words, the technical sentence behind its toggle (issue 32)
    why = infeasible["summary"]["stage2_reason"]
    assert v["stage2"]["ok"] is False and v["stage2"]["reason"] == why["text"]
    assert v["stage2"]["detail"] == why["detail"]
    assert v["liftoff"]["ok"] is None


def test_paper_rows_and_mobility(paper):
    rows = P.paper_rows(paper)
    assert rows[0]["paper"] == "0.2878"
    assert len(P.mobility_rows(paper)) == 3


def test_paper_row_within_bounds_is_the_engines_summary(paper, infeasible):
    """Fig. 11c's row shows ``summary.stage2_within_bounds`` (the engine's check, tested in
    tests/engine/test_pipeline.py); the page recomputes nothing: a summary saying no reads no."""

    def row(r: dict) -> dict:
        (x,) = [x for x in P.paper_rows(r) if x["quantity"].startswith("stage 2 within bounds")]
        return x

    assert paper["summary"]["stage2_within_bounds"] is True
    assert (row(paper)["ours"], row(paper)["match"]) == ("yes", True)
    assert (row(infeasible)["ours"], row(infeasible)["match"]) == ("—", None)
    outside = {**paper, "summary": {**paper["summary"], "stage2_within_bounds": False}}
    assert (row(outside)["ours"], row(outside)["match"]) == ("no", False)


@pytest.mark.parametrize("name", list(F.PANELS))
def test_figure_by_name_is_the_validated_spec(paper, name):
    spec = F.spec(name, paper, max_points=200)
    fig = F.figure(name, paper, max_points=200)
    assert [tr.name for tr in fig.data] == [tr.get("name") for tr in spec["data"]]
    for got, want in zip(fig.data, spec["data"], strict=True):
        if want.get("y") is not None:
            np.testing.assert_array_equal(np.array(got.y, dtype=float), np.array(want["y"], float))


def test_figure_options_reach_the_builder(paper):
    """``show_bounds`` reaches fig. 7's builder: its bound lines are shown, not legend-only."""
    for show, want in ((False, "legendonly"), (True, True)):
        fig = F.figure("fig7", paper, max_points=200, show_bounds=show)
        assert {tr.visible for tr in fig.data if tr.legendgroup in ("tb", "fb")} == {want}


def test_unknown_figure_names_the_known_ones(paper):
    known = ", ".join(F.PANELS)
    for build in (F.figure, F.spec):
        with pytest.raises(ValueError, match=f"unknown figure 'fig99'; known: {known}$"):
            build("fig99", paper)


def test_page_payload_is_small(paper):
    body = orjson.dumps(P.page_payload(paper, 400))
    assert len(body) < 255_000, len(body)  # vs ~1.5 MB for the full result (cycle panel: 2.4 kB)
    p = json.loads(body)
    assert set(p["panels"]) == set(F.PANELS)
    assert p["timeline"]["end"] > p["timeline"]["stage2_start"] > p["timeline"]["start"]


@pytest.mark.parametrize(
    "data", [{}, {"bounds": {"tau5_max": 50, "f6_max": 50}}, {"body": {"M4": 9.0}}]
)
def test_page_payload_from_the_array_view_is_the_same(data):
    """The page's payload is built from the result dict with numpy arrays (no Python float per
    sample): byte for byte what the list dict gives."""
    entry = CACHE.entry(resolve_scenario(data))[0]
    opt = orjson.OPT_SERIALIZE_NUMPY
    assert orjson.dumps(P.page_payload(entry.arrays, 250), option=opt) == orjson.dumps(
        P.page_payload(entry.result, 250), option=opt
    )


# ----------------------------------------------------------------------------- issue 16/21 panels

BALLAST = {  # feasible with both feet down (tests/engine/test_feet.py)
    "body": {"M3": 50.0, "M4": 3.0},
    "crutch": {"M5": 1.5, "M6": 1.5},
    "gait": {"lean": 0.1, "crutch_lift": 0.02},
}


@pytest.fixture(scope="module")
def ballast() -> dict:
    return analysis_dict(resolve_scenario(BALLAST))


@pytest.fixture(scope="module")
def defaults() -> dict:  # whole body: the trajectory at the welded ṡ0, not executable (N15)
    return analysis_dict(resolve_scenario({}))


@pytest.fixture(scope="module")
def heavy_trunk() -> dict:  # issue 21: trunk 9 kg, legs welded: the interval is empty
    return analysis_dict(resolve_scenario({"body": {"M4": 9.0}, **WELDED}))


def _trace(fig: go.Figure, name: str):
    (tr,) = [t for t in fig.data if t.name == name]
    return tr


def test_feet_panel_shows_the_feet_forces(ballast):
    """The feet panel's numbers are stage2.feet's: the total Fz is the engine's total and the
    sum of the two feet (the split conserves the force); the friction ratios are |Fx|/Fz and
    stay under the μ_foot line for this feasible scenario; the rear CoP lies on the sole."""
    fig = F.figure("feet", ballast)  # full resolution
    ft = ballast["stage2"]["feet"]
    total = np.array(_trace(fig, "total Fz").y, dtype=float)
    np.testing.assert_allclose(total, ft["total_fz"], rtol=1e-5)  # 6 significant digits
    rear = np.array(_trace(fig, "rear Fz").y, dtype=float)
    front = np.array(_trace(fig, "front Fz").y, dtype=float)
    np.testing.assert_allclose(rear + front, total, rtol=1e-5, atol=1e-3)
    ratio = np.array(_trace(fig, "rear |Fx|/Fz").y, dtype=float)
    np.testing.assert_allclose(
        ratio, np.abs(ft["rear"]["fx"]) / np.array(ft["rear"]["fz"]), rtol=1e-5
    )
    mu = ballast["scenario"]["friction"]["mu_foot"]
    assert set(_trace(fig, "μ_foot").y) - {None} == {mu}
    assert np.nanmax(ratio) <= mu
    cop = np.array(_trace(fig, "rear CoP x").y, dtype=float)
    b = ballast["scenario"]["body"]
    assert np.all((cop >= -b["l_ab"]) & (cop <= b["l_af"]))
    assert not [a for a in fig.layout.annotations if a.name == "not-executable"]


def test_not_executable_is_marked(defaults):
    """Paper defaults under whole_body: fig. 11, the feet panel and the playback show the
    legs-welded trajectory, each marked not executable; the feet panel shows the rear foot
    pulling (Fz < 0), as the engine reports it."""
    s2 = defaults["stage2"]
    assert s2["trajectory_scope"] == "legs_welded" and s2["executable"] is False
    for name in ("fig11", "feet"):
        fig = F.figure(name, defaults)
        (note,) = [a for a in fig.layout.annotations if a.name == "not-executable"]
        assert "NOT EXECUTABLE" in note.text and f"{s2['sdot0']:.4g}" in note.text
    rear = np.array(_trace(F.figure("feet", defaults), "rear Fz").y, dtype=float)
    assert rear.min() == pytest.approx(s2["feet"]["min_fz_N"], rel=1e-5) and rear.min() < 0
    tl = P.timeline(defaults)
    assert tl["stage2_executable"] is False and tl["end"] > tl["stage2_start"]


def test_conflict_is_drawn(heavy_trunk):
    """Issue 21: trunk 9 kg on welded legs. The phase plane keeps the two contradicting edges
    (w > 0 from landing at rest, the f6 bound) and marks where they cross; fig. 11 (c) shows
    the closest infeasible ṡ0's f6 beyond its bound, marked not executable."""
    c = heavy_trunk["stage2"]["conflict"]
    ph = F.figure("phase", heavy_trunk)
    assert _trace(ph, "lower edge (needs ṡ0 ≥)") and _trace(ph, "upper edge (allows ṡ0 ≤)")
    marks = [t for t in ph.data if t.name == "conflict"]
    texts = " ".join(t.text[0] for t in marks)
    assert "1.297" in texts and "1.263" in texts and "edges cross" in texts
    assert "(w > 0)" in texts and "f6 ≤ f6_max allows" in texts
    cross = [t for t in marks if "edges cross" in t.text[0]][0]
    assert (cross.x[0], cross.y[0]) == pytest.approx(tuple(c["crossing"]))
    fig11 = F.figure("fig11", heavy_trunk)
    f6 = np.array(_trace(fig11, "f6 (not executable)").y, dtype=float)
    f6_max = heavy_trunk["scenario"]["bounds"]["f6_max"]
    np.testing.assert_allclose(f6, c["f6"], rtol=1e-5)
    assert np.abs(f6).max() > f6_max  # beyond the bound: why it is not executable
    assert [a for a in fig11.layout.annotations if a.name == "not-executable"]
    feet = F.figure("feet", heavy_trunk)
    np.testing.assert_allclose(
        np.array(_trace(feet, "total Fz").y, dtype=float), c["feet"]["total_fz"], rtol=1e-5
    )


def test_the_phase_plane_range_follows_the_trunk_mass_not_the_grid():
    """Issue 33 / MODEL.md N24: on the default (whole-body) scenario the trunk-mass slider's
    0.1 kg steps move the phase plane's w axis by the shown w, a few per cent a step; it
    jumped ×70 with the feet family's pole before, and the page relaid the axis out at 38 of
    40 steps. Every step's range still holds the shown and the closest infeasible w."""
    tops = []
    for m in (5.0, 5.1, 5.2, 5.3, 5.4, 5.5):
        r = analysis_dict(resolve_scenario({"body": {"M4": m}}))
        top = F.phase_spec(r)["layout"]["yaxis"]["range"][1]
        shown = np.asarray(r["stage2"]["phase"]["w"], dtype=float)
        closest = np.asarray(r["stage2"]["conflict"]["w"], dtype=float)
        assert np.nanmax(shown) < top and np.nanmax(closest) < top
        tops.append(top)
    steps = np.array(tops[1:]) / np.array(tops[:-1])
    assert np.all(np.abs(steps - 1.0) < 0.1), tops


def test_whole_step_verdict_and_paper_row(defaults, ballast):
    v = P.verdicts(defaults)[0]
    g = defaults["summary"]["gait_reason"]
    assert v["ok"] is False and v["reason"] == g["text"] and v["detail"] == g["detail"]
    st2 = {x["id"]: x for x in P.verdicts(defaults)}["stage2"]
    assert "whole body" in st2["title"] and "passive" in st2["title"]
    row = [x for x in P.paper_rows(ballast) if "feet on the ground" in x["quantity"]][0]
    assert row["ours"] == "yes"
    row = [x for x in P.paper_rows(defaults) if "feet on the ground" in x["quantity"]][0]
    assert row["ours"] == "no"


def test_the_feet_friction_ratio_axis_is_ranged_by_mu_foot():
    """Issue 33: under whole_body the default trunk masses show the welded trajectory, whose
    total friction ratio |Fx|/Fz peaks where the total Fz → 0+, at 17-190 between adjacent
    slider steps; panel (b) is ranged [0, 4 μ_foot] by the server, so the page keeps its axis
    while the ratios it is judged by (each foot's, μ_foot) stay on it."""
    peaks = []
    for k in range(6):
        r = analysis_dict(resolve_scenario({"body": {"M4": 6.1 + 0.2 * k}}))
        assert has_trajectory(r["stage2"])
        mu = r["scenario"]["friction"]["mu_foot"]
        spec = F.feet_spec(r, 400)
        assert spec["layout"]["yaxis2"]["range"] == [0.0, 4.0 * mu]
        ratios = {t["name"]: t["y"] for t in spec["data"] if t.get("yaxis") == "y2"}
        peaks.append(max(v for v in ratios["total |Fx|/Fz"] if v is not None))
        for foot in ("rear |Fx|/Fz", "front |Fx|/Fz"):
            assert np.nanpercentile([np.nan if v is None else v for v in ratios[foot]], 90) < 4 * mu
    assert min(peaks) > 4 * mu  # the peak the axis no longer follows


def test_each_differing_paper_row_says_why_in_words(paper):
    """Every ≠ of the paper-vs-ours table carries its reason in words (no field path), and a
    row that agrees carries none; the stage-1 row names the effort nearest its bound with the
    summary's own ratio."""
    rows = P.paper_rows(paper)
    for row in rows:
        assert bool(row["why"]) is (row["match"] is False), row
        assert not re.search(r"[a-z_]+\.[a-z_]", row["why"]), row  # no field paths
    mu = next(x for x in rows if x["quantity"].startswith("critical μ, crutch"))
    assert mu["match"] is False and "not reproduced" in mu["why"]
    ratio = paper["summary"]["stage1_peak_ratio"]
    name, peak = max(ratio.items(), key=lambda kv: kv[1])
    forced = {**paper, "summary": {**paper["summary"], "stage1_peak_ratio": {name: 0.5}}}
    row = next(x for x in P.paper_rows(forced) if x["quantity"].startswith("stage-1 peak"))
    assert row["match"] is False and f"{ACTUATOR_LABELS[name]} at 50.0 %" in row["why"]
    assert peak < 0.5


@pytest.mark.parametrize("preset", ["paper", "lumbar actuator", "tight-bounds"])
def test_each_panel_and_the_base_need_only_the_parts_declared(preset):
    """The page analyses with ``PAGE_PARTS`` and the parts of the panels it shows
    (``PANEL_PARTS``, issue 33): built from such an analysis, the page's base, each plane and
    each panel are those of the full result, on a feasible stage 2 (eq. 29's simulation drawn)
    and infeasible ones (the conflict drawn). Fails if a panel reads a part it does not declare."""
    from engine.params import scenario_from_dict, scenario_to_dict
    from engine.pipeline import analyze
    from engine.presets import PRESETS

    def dump(x):
        return orjson.dumps(x, option=orjson.OPT_SERIALIZE_NUMPY)

    sc = scenario_from_dict(
        {**scenario_to_dict(PRESETS[preset]()), "drives": {"preset": "mina-v2"}}
    )
    full = analyze(sc).to_dict(arrays=True)
    base = analyze(sc, parts=P.PAGE_PARTS).to_dict(arrays=True, partial=True)
    assert P.analysis_parts([]) == P.PAGE_PARTS < P.analysis_parts(None)
    drawn = {
        "simulation": full["stage2"]["tip_error_max_m"] is not None,
        "conflict": full["stage2"]["conflict"] is not None,
    }
    assert drawn["simulation"] != drawn["conflict"]  # the case covers one of the two
    assert base["stage2"]["tip_error_max_m"] is None and base["stage2"]["conflict"] is None

    def without_timing(b: dict) -> dict:
        sm = {k: v for k, v in b["summary"].items() if k != "timing_ms"}
        return {**b, "summary": sm}

    assert dump(without_timing(P.page_base(base))) == dump(without_timing(P.page_base(full)))
    assert dump(P.torque_speed(base, 120)) == dump(P.torque_speed(full, 120))
    for name, build in F.PANELS.items():
        parts = P.analysis_parts([name])
        r = base if parts == P.PAGE_PARTS else analyze(sc, parts=parts).to_dict(True, True)
        assert dump(build(r, 400)) == dump(build(full, 400)), name
