"""The page asks for the panels near its view with each scenario and for the others when they
come near it or the page is idle (issue 33): a slider change with every panel out of view
sends none of them, and once the page is idle every panel shows the new scenario, as the
whole payload of a POST has it."""

from __future__ import annotations

import json

from browser_helpers import open_app


def _sent_parts(page) -> list:
    """The ``parts`` of every scenario request the page sends over its socket from now on."""
    sent: list = []

    def on_socket(ws) -> None:
        if "/api/v1/ui/session/" not in ws.url:
            return  # the viser scene's socket

        def on_frame(payload) -> None:
            msg = json.loads(payload)
            if msg.get("type") in ("scenario", "parts"):
                sent.append((msg["type"], msg.get("parts")))

        ws.on("framesent", on_frame)

    page.on("websocket", on_socket)
    return sent


def _change_trunk_mass(page, value: float) -> None:
    seq = page.evaluate("window.exo.seq")
    page.evaluate("(v) => window.exo.apply('body.M4', v)", value)
    page.wait_for_function("(s) => window.exo.shownSeq > s && window.exo.idle()", arg=seq)


def test_panels_out_of_view_come_when_idle_and_near_ones_with_the_answer(page, live):
    sent = _sent_parts(page)
    open_app(page, live)
    page.evaluate("window.scrollTo(0, 0)")
    page.wait_for_function("() => window.exo.idle()")
    sent.clear()
    _change_trunk_mass(page, 6.3)
    # every panel is far below the verdicts at 1366x768: the answer carried none of them,
    # and the page asked for all of them afterwards
    panels = page.evaluate("window.exo.data.panels")
    scenario_parts = [p for kind, p in sent if kind == "scenario"]
    assert scenario_parts == [[]]
    asked = {p for kind, parts in sent if kind == "parts" for p in parts}
    assert asked >= set(panels)
    whole = page.evaluate(
        """async () => (await (await fetch(`/api/v1/ui/session/check-${Date.now()}/scenario`,
             {method: 'POST', headers: {'Content-Type': 'application/json'},
              body: JSON.stringify({scenario: window.exo.values, seq: 1})})).json())"""
    )
    assert whole["panels"] == panels
    assert page.evaluate("window.exo.data.digests") == whole["digests"]
    # what Plotly holds of every panel is the new scenario's (the page's path moves caught up)
    for pid, spec in whole["panels"].items():
        ys = page.evaluate(
            """async ([id, n]) => { await window.exo.catchUp(id);
                 const gd = document.getElementById('plot-' + id);
                 return gd.data.slice(0, n).map((t) => Array.from(t.y ?? [])); }""",
            [pid, len(spec["data"])],
        )
        assert ys == [list(t.get("y") or []) for t in spec["data"]], pid

    # scrolled to fig. 11: the panels near it come with the answer, the far ones after it
    page.locator("#plot-fig11").scroll_into_view_if_needed()
    # the page knows what is near its view from its observers, which report the scroll at
    # the next frame (it reads no box at a request)
    page.wait_for_function("() => window.exo.partsNear().includes('fig11')")
    page.wait_for_function("() => window.exo.idle()")
    sent.clear()
    _change_trunk_mass(page, 6.4)
    first = next(p for kind, p in sent if kind == "scenario")
    assert "fig11" in first and "cycle" not in first
    assert {"fig7", "cycle"} <= {p for kind, parts in sent if kind == "parts" for p in parts}
