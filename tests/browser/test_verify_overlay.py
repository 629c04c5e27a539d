"""The on-demand MuJoCo verification in the browser: the button, the progress indicator, the
verdict chip, MuJoCo's traces overlaid on figs. 7, 8, 11(b) and the lift-off grid on fig. 12,
kept over re-renders of the same scenario and dropped when the scenario changes."""

from __future__ import annotations

import pytest
from browser_helpers import Console, open_app

pytestmark = [pytest.mark.browser, pytest.mark.slow]

OVERLAY_NAMES = (
    "([p]) => (document.getElementById('plot-' + p).data || [])"
    ".filter(t => t.meta === 'mujoco-overlay').map(t => t.name)"
)


def overlay(page, panel: str) -> list[str]:
    return page.evaluate(OVERLAY_NAMES, [panel])


def test_verify_overlays_and_chip(page, live, artifacts):
    console = Console(page)
    open_app(page, live)
    page.get_by_test_id("verify").click()
    # The progress indicator shows while MuJoCo runs; the controls stay usable.
    page.get_by_test_id("verify-progress").wait_for(state="visible")
    assert page.get_by_test_id("gait.d").is_enabled()
    chip = page.locator("[data-testid='verify-chip'][data-ok='true']")
    chip.wait_for(timeout=60_000)
    page.wait_for_function(
        "() => (document.getElementById('plot-fig12').data || [])"
        ".some(t => t.meta === 'mujoco-overlay')",
        timeout=60_000,
    )
    assert page.get_by_test_id("verify-progress").is_hidden()
    text = chip.inner_text()
    assert "MuJoCo agrees" in text and "relative error" in text and "lift-off agreement" in text

    fig7 = overlay(page, "fig7")
    assert len(fig7) == 8 and "MuJoCo (○, same colours)" in fig7
    assert "MuJoCo τ5 crutch shoulder" in fig7 and "MuJoCo f6 crutch rod" in fig7
    assert overlay(page, "fig8") == ["MuJoCo crutch tip λn", "MuJoCo stance foot λn"]
    assert overlay(page, "fig11") == ["MuJoCo tip path"]
    # The feet panel: MuJoCo's foot forces with free legs, and where its feet first gave way
    # (the paper's body cannot keep them down; the engine says so too: the chip is green).
    feet = overlay(page, "feet")
    assert feet[:3] == ["MuJoCo rear Fz", "MuJoCo front Fz", "MuJoCo total Fz"]
    assert len(feet) == 4 and feet[3].startswith("MuJoCo: the ")
    assert "feet: the engine says they do not hold, in MuJoCo the " in text
    fig12 = overlay(page, "fig12")
    assert "MuJoCo: tip lifts off" in fig12 and "MuJoCo: tip stays down" in fig12
    assert any(n.startswith("MuJoCo ≠ eq. 32") for n in fig12)
    npts = page.evaluate(
        "() => document.getElementById('plot-fig7').data"
        ".filter(t => t.meta === 'mujoco-overlay')[1].x.length"
    )
    assert 100 <= npts <= 260  # decimated for display
    # fig. 11(b): the tip path is on the tip subplot.
    assert (
        page.evaluate(
            "() => document.getElementById('plot-fig11').data"
            ".find(t => t.meta === 'mujoco-overlay').xaxis"
        )
        == "x2"
    )

    # Tall viewport: the chip in the summary strip and figs. 7, 8, 9, 12 in one shot.
    page.set_viewport_size({"width": 1366, "height": 2400})
    page.evaluate("window.scrollTo(0, 0)")
    page.wait_for_timeout(800)
    page.screenshot(path=str(artifacts / "verify-overlay.png"))
    fig11 = page.locator("[data-panel='fig11']")
    fig11.screenshot(path=str(artifacts / "verify-overlay-fig11.png"))
    page.set_viewport_size({"width": 1366, "height": 768})

    # A re-render of the same scenario keeps the overlays (they are re-applied).
    page.evaluate("window.dispatchEvent(new CustomEvent('exo:rendered'))")
    page.wait_for_timeout(300)
    assert len(overlay(page, "fig7")) == 8

    # Another scenario: the overlays go and the chip says the result is stale.
    box = page.get_by_test_id("gait.d")
    box.fill("0.22")
    box.dispatch_event("change")
    seq = page.evaluate("window.exo.seq")
    page.wait_for_function("(s) => window.exo.shownSeq >= s && window.exo.idle()", arg=seq)
    page.wait_for_function(
        "() => !(document.getElementById('plot-fig7').data || [])"
        ".some(t => t.meta === 'mujoco-overlay')"
    )
    assert "stale" in page.get_by_test_id("verify-chip").inner_text()
    assert overlay(page, "fig12") == []
    assert console.errors == []
