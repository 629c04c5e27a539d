"""The page's whole-body stage 2 (issue 16 items 5, 6) and the drawn conflict (issue 21 item 2)
in headless Chromium: the Whole step verdict with its detail behind a toggle, the feet panel
with the engine's numbers, the NOT EXECUTABLE marking (figures and scene) and the conflict of
an infeasible stage 2 (trunk 9 kg on welded legs)."""

from __future__ import annotations

import json
import urllib.request

import pytest
from browser_helpers import open_app

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def reveal(page, path: str):
    """The control of ``path``, its collapsed group opened."""
    box = page.get_by_test_id(path)
    box.evaluate("(e) => { const d = e.closest('details'); if (d) d.open = true; }")
    return box


def set_number(page, path: str, value: float) -> None:
    box = reveal(page, path)
    box.fill(str(value))
    box.dispatch_event("change")
    seq = page.evaluate("window.exo.seq")
    page.wait_for_function("(s) => window.exo.shownSeq >= s && window.exo.idle()", arg=seq)


def choose(page, path: str, value: str) -> None:
    reveal(page, path).select_option(value)
    seq = page.evaluate("window.exo.seq")
    page.wait_for_function("(s) => window.exo.shownSeq >= s && window.exo.idle()", arg=seq)


def analysis(live, scenario: dict) -> dict:
    req = urllib.request.Request(
        f"{live.url}/api/v1/analysis",
        data=json.dumps(scenario).encode(),
        headers={"Content-Type": "application/json"},
    )
    with urllib.request.urlopen(req) as r:
        return json.load(r)


def plot_trace(page, panel: str, name: str) -> dict | None:
    return page.evaluate(
        """([p, n]) => {
             const tr = document.getElementById('plot-' + p).data.find(t => t.name === n);
             return tr ? {x: Array.from(tr.x), y: Array.from(tr.y)} : null; }""",
        [panel, name],
    )


def notes(page, panel: str) -> list[str]:
    return page.evaluate(
        "(p) => Array.from(document.querySelectorAll('#plot-' + p + ' .annotation-text'))"
        ".map(e => e.textContent)",
        panel,
    )


def test_whole_step_verdict_comes_first_with_its_detail(page, live):
    open_app(page, live)
    first = page.locator("#verdicts [data-verdict]").first
    assert first.get_attribute("data-verdict") == "whole_step"
    assert first.get_attribute("data-ok") == "false"
    summary = page.evaluate("window.exo.data.summary")
    gait = summary["gait_reason"]
    assert first.locator(".v-reason").inner_text() == gait["text"]  # plain language
    detail = page.get_by_test_id("verdict-detail-whole_step")
    assert not detail.locator("div").is_visible()  # the technical sentence is behind a toggle
    detail.locator("summary").click()
    assert detail.locator("div").inner_text() == gait["detail"]
    chip = page.locator("[data-verdict='stage2'] .v-title").inner_text()
    assert "whole body" in chip and "passive" in chip
    row = page.locator("#paper-table tbody tr", has_text="feet on the ground")
    assert row.count() == 1


def test_feet_panel_draws_the_engine_feet(page, live):
    """The ballast scenario (feasible with the feet): the feet panel's total Fz is the API's
    stage2.feet.total_fz at the drawn samples, under no NOT EXECUTABLE banner."""
    open_app(page, live)
    # A 50 kg pelvis is beyond the slider's range (1–25 kg): written into the page's scenario
    # (SI), which the next control change sends whole.
    page.evaluate(
        """() => { const v = window.exo.values; v.body.M3 = 50; v.crutch.M5 = 1.5;
                   v.crutch.M6 = 1.5; v.gait.lean = 0.1; v.gait.crutch_lift = 0.02; }"""
    )
    set_number(page, "body.M4", 3)
    values = page.evaluate("window.exo.values")
    api = analysis(live, values)
    assert api["stage2"]["executable"] is True
    tr = plot_trace(page, "feet", "total Fz")
    assert tr is not None and len(tr["x"]) > 50
    t, fz = api["stage2"]["feet"]["t"], api["stage2"]["feet"]["total_fz"]
    for x, y in zip(tr["x"][::37], tr["y"][::37], strict=True):
        k = min(range(len(t)), key=lambda j: abs(t[j] - x))
        assert y == pytest.approx(fz[k], rel=1e-5)
    assert min(plot_trace(page, "feet", "rear Fz")["y"]) > 0  # both feet push
    assert not any("NOT EXECUTABLE" in n for n in notes(page, "feet"))
    assert page.locator("[data-verdict='stage2']").get_attribute("data-ok") == "true"


def test_not_executable_is_marked(page, live):
    """Paper defaults under whole_body: fig. 11, the feet panel and the scene's playback show the
    legs-welded trajectory, each saying NOT EXECUTABLE."""
    open_app(page, live)
    assert page.evaluate("window.exo.data.timeline.stage2_executable") is False
    for panel in ("fig11", "feet"):
        assert any("NOT EXECUTABLE" in n for n in notes(page, panel)), panel
    warn = page.get_by_test_id("scene-not-executable")
    assert not warn.is_visible()  # stage 1: nothing to warn about
    stage3 = page.evaluate("window.exo.data.timeline.stage3_start")  # stage 2 ends there
    page.locator("#scrub").evaluate(
        "(e, t) => { e.value = t; e.dispatchEvent(new Event('input')); }", stage3 - 0.01
    )
    warn.wait_for(state="visible")
    assert "NOT EXECUTABLE" in warn.inner_text()
    rear = plot_trace(page, "feet", "rear Fz")["y"]
    assert min(v for v in rear if v is not None) < 0  # the rear foot would have to pull


def test_conflict_is_drawn(page, live):
    """Trunk 9 kg on welded legs: the phase plane keeps the edges that contradict and marks
    where they cross; fig. 11 shows the closest infeasible ṡ0's f6 beyond its bound."""
    open_app(page, live)
    choose(page, "options.stage2_contacts", "legs_welded")
    set_number(page, "body.M4", 9)
    s2 = page.evaluate("window.exo.data.summary")
    assert s2["stage2_feasible"] is False
    assert plot_trace(page, "phase", "lower edge (needs ṡ0 ≥)") is not None
    assert plot_trace(page, "phase", "upper edge (allows ṡ0 ≤)") is not None
    texts = page.evaluate(
        "() => document.getElementById('plot-phase').data.filter(t => t.name === 'conflict')"
        ".map(t => t.text[0])"
    )
    assert any("edges cross: f6 ≤ f6_max" in t and "1.263" in t for t in texts), texts
    assert any("1.297" in t for t in texts), texts
    f6 = plot_trace(page, "fig11", "f6 (not executable)")
    f6_max = page.evaluate("window.exo.values.bounds.f6_max")
    assert f6 is not None and max(abs(v) for v in f6["y"]) > f6_max
    assert any("NOT EXECUTABLE" in n for n in notes(page, "fig11"))
    assert any("NOT EXECUTABLE" in n for n in notes(page, "feet"))
