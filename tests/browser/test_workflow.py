"""The clinician's workflow in the page (headless Chromium): the patient group fills Body,
degrees shown where radians are sent, body-mass normalisation, CSV per figure, saved
scenarios, a comparison overlay of two scenarios, a copied link reopening the same scenario."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from browser_helpers import Console, live_app, open_app
from numpy.testing import assert_allclose

from engine.anthropometry import Patient, patient_body

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def values(page) -> dict:
    return page.evaluate("JSON.parse(JSON.stringify(window.exo.values))")


def wait_idle(page) -> None:
    page.wait_for_function("() => window.exo.idle() && !window.exo.rendering")


def test_patient_group_fills_body(page, live):
    console = Console(page)
    open_app(page, live)
    seq = page.evaluate("window.exo.seq")
    page.get_by_test_id("patient-preset").select_option("female 1.62 m 60 kg")
    page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)
    body = values(page)["body"]
    want = patient_body(Patient(1.62, 60.0, "female"))
    for k in ("L0", "L1", "L2", "L3", "L4", "M0", "M1", "M2", "M3", "M4"):
        assert_allclose(body[k], getattr(want, k), rtol=1e-9)
    # The Body controls show the patient's numbers (what the analysis used).
    assert_allclose(float(page.get_by_test_id("body.M4").input_value()), want.M4, rtol=1e-5)
    shown = page.evaluate("window.exo.data.summary.total_mass_kg")
    assert_allclose(shown, 60.0 + 1.8 + 8.0, rtol=1e-9)
    # Body-mass normalisation: fig. 7's torques divided by the patient's 60 kg.
    raw = page.evaluate("Array.from(document.getElementById('plot-fig7').data[0].y)")
    page.get_by_test_id("normalise").check()
    page.wait_for_function(
        "() => document.getElementById('plot-fig7').layout.yaxis.title.text.includes('N·m/kg')"
    )
    per_kg = page.evaluate("Array.from(document.getElementById('plot-fig7').data[0].y)")
    assert_allclose([v / 60.0 for v in raw], per_kg, rtol=1e-9)
    assert "60" in page.get_by_test_id("normalise-basis").inner_text()
    page.get_by_test_id("normalise").uncheck()
    # A CSV per figure: its traces at full resolution (more samples than the plot's).
    with page.expect_download() as dl:
        page.locator("[data-csv=fig8]").click()
    lines = Path(dl.value.path()).read_text().splitlines()
    assert lines[0] == "trace,x,y,x_axis,y_axis"
    crutch = [ln for ln in lines if ln.startswith("crutch tip λn,")]
    plotted = page.evaluate("document.getElementById('plot-fig8').data[0].x.length")
    t = page.evaluate("window.exo.data.timeline")
    rate = values(page)["sampling"]["rate_hz"]
    assert len(crutch) == round((t["stage2_start"] - t["start"]) * rate) + 1 > plotted
    assert console.errors == []


def test_degrees_shown_where_radians_are_sent(page, live):
    open_app(page, live)
    box = page.get_by_test_id("gait.q_b")
    assert_allclose(float(box.input_value()), math.degrees(0.38), rtol=1e-5)
    seq = page.evaluate("window.exo.seq")
    box.fill("30")
    box.dispatch_event("change")
    page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)
    assert_allclose(values(page)["gait"]["q_b"], math.radians(30), rtol=1e-12)
    assert page.evaluate("window.exo.data.scenario.gait.q_b") == pytest.approx(math.radians(30))


def test_copied_link_reopens_the_same_scenario(page, live, context):
    open_app(page, live)
    for path, v in (("gait.d", "0.3"), ("bounds.tau5_max", "1800")):
        seq = page.evaluate("window.exo.seq")
        page.get_by_test_id(path).fill(v)
        page.get_by_test_id(path).dispatch_event("change")
        page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)
    page.get_by_test_id("copy-link").click()
    link = page.evaluate("window.exoWorkflow.last")
    assert "gait.d=0.3" in link and "bounds.tau5_max=1800" in link
    want = values(page)
    other = context.new_page()
    open_app(other, live)  # a fresh tab on the default page first: nothing carried over
    other.goto(link)
    other.wait_for_selector("body[data-ready='1']")
    assert values(other) == want
    assert other.evaluate("window.exo.data.scenario.gait.d") == 0.3
    assert other.get_by_test_id("gait.d").input_value() == "0.3"
    other.close()


def test_save_open_rename_delete_and_compare_two(page, live):
    console = Console(page)
    page.on("dialog", lambda d: d.accept("renamed scenario") if d.type == "prompt" else d.accept())
    open_app(page, live)
    seq = page.evaluate("window.exo.seq")
    page.get_by_test_id("body.M4").fill("7")
    page.get_by_test_id("body.M4").dispatch_event("change")
    page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)
    page.get_by_test_id("save-name").fill("heavier trunk")
    page.get_by_test_id("save").click()
    item = page.locator("[data-testid=saved-list] li", has_text="heavier trunk")
    item.wait_for()
    sid = item.get_attribute("data-saved")
    # Back to the paper's values, then open the saved one.
    page.locator("#reset").click()
    wait_idle(page)
    assert values(page)["body"]["M4"] == 5.0
    seq = page.evaluate("window.exo.seq")
    page.locator(f"[data-open='{sid}']").click()
    page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)
    assert values(page)["body"]["M4"] == 7.0
    # Compare the current scenario with the paper's: reset, tick the saved one, compare.
    page.locator("#reset").click()
    wait_idle(page)
    page.locator(f"[data-compare='{sid}']").check()
    page.get_by_test_id("compare").click()
    page.wait_for_function("() => document.getElementById('compare').dataset.ready >= 1")
    for fid in ("fig7", "fig8", "fig9", "fig11"):
        names = page.evaluate(f"document.getElementById('compare-{fid}').data.map(t => t.name)")
        groups = {n.split(":")[0] for n in names}
        assert groups == {"current", "heavier trunk"}, (fid, names)
        colors = page.evaluate(
            f"[...new Set(document.getElementById('compare-{fid}').data.map(t => t.line.color))]"
        )
        assert len(colors) == 2
    # The overlay carries each scenario's own numbers: fig. 8's crutch minimum per scenario.
    mins = page.evaluate("""() => {
        const d = document.getElementById('compare-fig8').data;
        return [0, 1].map(k => Math.min(...d.filter(t => t.legendgroup === 's' + k)[0].y
                                          .filter(v => v !== null)));
    }""")
    summ = page.evaluate("window.exoCompare.result.scenarios.map(s => s.summary.lambda_n_min)")
    assert_allclose(mins, summ, rtol=1e-3)
    assert mins[0] != pytest.approx(mins[1], rel=1e-3)
    row = page.locator("[data-testid=compare-table] tr[data-field='body.M4']")
    assert "differs" in row.get_attribute("class")
    assert page.locator("[data-testid=compare-table] tr[data-field]").count() == 1
    # Rename and delete.
    page.locator(f"[data-rename='{sid}']").click()
    page.locator("[data-testid=saved-list] li", has_text="renamed scenario").wait_for()
    page.locator(f"[data-delete='{sid}']").click()
    page.locator(f"[data-saved='{sid}']").wait_for(state="detached")
    assert console.errors == []


@pytest.fixture(scope="module")
def live_token(tmp_path_factory):
    """A second app whose saved scenarios need a bearer token."""
    with live_app(tmp_path_factory.mktemp("store-token"), api_token="tab-token") as app:
        yield app


def test_token_asked_once_and_kept_for_the_tab(page, live_token):
    prompts: list[str] = []

    def answer(dialog):
        prompts.append(dialog.message)
        dialog.accept("tab-token")

    page.on("dialog", answer)
    open_app(page, live_token)
    for name in ("first", "second"):
        page.get_by_test_id("save-name").fill(name)
        page.get_by_test_id("save").click()
        page.locator("[data-testid=saved-list] li", has_text=name).wait_for()
    assert len(prompts) == 1 and "EXOCRUTCH_API_TOKEN" in prompts[0]
    assert page.evaluate("sessionStorage.getItem('exocrutch-token')") == "tab-token"
