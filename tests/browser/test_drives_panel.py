"""The drives panel (static/drives.js, issue 28): the preset from the catalogue, the sizing table
of the engine's result, the torque–speed plane, a chosen preset analysed by the server, and the
lumbar concept's motor tau4 in the table and the plane's selector."""

from __future__ import annotations

import pytest
from browser_helpers import Console, open_app

from engine.params import scenario_from_dict
from engine.pipeline import analyze
from engine.reasons import CODES

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_preset_table_and_plane(page, live, artifacts):
    console = Console(page)
    open_app(page, live)
    panel = page.get_by_test_id("drives")
    assert panel.is_visible()
    options = page.get_by_test_id("drives-preset").locator("option").all_inner_texts()
    assert options[0] == "none" and "mina-v2" in options and options[-1] == "custom"
    assert "no drives chosen" in page.get_by_test_id("drives-totals").inner_text()
    # choosing a catalogue preset is analysed by the server: tau5's row says it does not fit
    page.get_by_test_id("drives-preset").select_option("mina-v2")
    row = page.locator('[data-testid="drives-table"] tr[data-actuator="tau5"]')
    page.wait_for_function(
        "(document.querySelector('[data-testid=drives-table] tr[data-actuator=tau5]')"
        " || {}).textContent?.includes('peak rating')"
    )
    # in words (issue 32): engine.reasons' text of the code, not the code
    assert f"no: {CODES['drive_peak_torque']}" in row.inner_text()
    sc = scenario_from_dict({**page.evaluate("window.exo.values"), "drives": {"preset": "mina-v2"}})
    need = analyze(sc).sizing.actuators["tau5"].peak
    cells = row.locator("td").all_inner_texts()
    assert float(cells[2]) == pytest.approx(need, rel=1e-3) and float(cells[3]) == 110
    # the plane: stage-2 markers reach the need, the drive's peak drawn at ±110 N·m
    traces = page.evaluate(
        "Array.from(document.querySelector('[data-testid=drives-plot]').data)"
        ".map(t => ({name: t.name, y: t.y}))"
    )
    stage2 = next(t for t in traces if t["name"] == "stage 2")
    assert max(abs(v) for v in stage2["y"]) == pytest.approx(need, rel=1e-3)
    assert [t["y"] for t in traces if t["name"] == "peak"] == [[110, 110], [-110, -110]]
    page.screenshot(path=str(artifacts / "drives_panel.png"), full_page=True)

    # the "lumbar actuator" concept under mina-v2: a tau4 row (its drive's peak as the limit,
    # the engine's need) and tau4 in the plane's selector, which drives.js rebuilds
    page.select_option("#preset", "lumbar actuator")
    page.wait_for_function(
        "() => window.exo.idle() && window.exo.data?.scenario.joints.lumbar.kind === 'actuated'",
        timeout=120_000,
    )
    if page.get_by_test_id("drives-preset").input_value() != "mina-v2":
        page.get_by_test_id("drives-preset").select_option("mina-v2")
    # its limit is the drive's peak, named by that control's label (issue 32: no field path)
    label = page.evaluate("window.exo.controls.get('drives.tau4.peak').spec.label")
    page.wait_for_function(
        "(l) => (document.querySelector('[data-testid=drives-table] tr[data-actuator=tau4]')"
        " || {}).textContent?.includes(l)",
        arg=label,
    )
    assert "drives.tau4" not in page.get_by_test_id("drives-table").inner_text()
    sc = scenario_from_dict({**page.evaluate("window.exo.values"), "drives": {"preset": "mina-v2"}})
    a = analyze(sc)
    need = a.sizing.actuators["tau4"].peak
    cells = page.locator('[data-testid="drives-table"] tr[data-actuator="tau4"] td')
    assert float(cells.all_inner_texts()[2]) == pytest.approx(need, rel=1e-3)
    page.get_by_test_id("drives-actuator").select_option("tau4")
    # its plane comes from the server when first shown (app.js asks for it, issue 33)
    page.wait_for_function(
        "() => (document.querySelector('[data-testid=drives-plot]').layout?.title?.text || '')"
        ".startsWith('tau4')"
    )
    traces = page.evaluate(
        "Array.from(document.querySelector('[data-testid=drives-plot]').data)"
        ".map(t => ({name: t.name, y: t.y}))"
    )
    # each stage's markers reach that stage's τ4 (stage 1: the motor's share, MODEL.md N-J11)
    peaks = {"stage 1": abs(a.stage1.tau[:, 3]).max(), "stage 2": abs(a.stage2.tau4).max()}
    for name, peak in peaks.items():
        shown = next(t for t in traces if t["name"] == name)
        assert max(abs(v) for v in shown["y"]) == pytest.approx(peak, rel=1e-3), name
    assert max(peaks.values()) == pytest.approx(need, rel=1e-9)
    assert not console.errors, console.errors
