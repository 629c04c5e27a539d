"""The browser app in headless Chromium: page, 3D scene, panels, what-if, errors, tabs,
playback, downloads. Serial; one live app (real create_app + real start_viewer) per module."""

from __future__ import annotations

import json
import time
import urllib.parse
import urllib.request
import zipfile
from io import BytesIO

import pytest
from browser_helpers import (
    Console,
    dismiss_scene_notices,
    open_app,
    pixel_diff,
    pixel_stats,
    wait_paired,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]

PANELS = ("fig7", "fig8", "fig9", "fig11", "fig12", "feet", "phase", "stage3", "cycle")


def set_number(page, path: str, value: float | str) -> int:
    """Type ``value`` into the number box of control ``path``; returns the request's seq."""
    box = page.get_by_test_id(path)
    box.fill(str(value))
    box.dispatch_event("change")
    return page.evaluate("window.exo.seq")


def wait_shown(page, seq: int) -> None:
    """Until the answer to request ``seq`` (or a newer one) is drawn, every panel included:
    those out of view come after the answer (issue 33), once the page is idle."""
    page.wait_for_function("(s) => window.exo.shownSeq >= s && window.exo.idle()", arg=seq)


def trace_y(page, panel: str, index: int = 0) -> list:
    return page.evaluate(
        "([p, i]) => Array.from(document.getElementById('plot-' + p).data[i].y)", [panel, index]
    )


def session(live, sid: str) -> dict | None:
    try:
        with urllib.request.urlopen(f"{live.url}/api/v1/ui/session/{sid}") as r:
            return json.load(r)
    except urllib.error.HTTPError as e:
        if e.code == 404:
            return None
        raise


def test_page_loads_without_console_errors(page, live, artifacts):
    console = Console(page)
    outside: list[str] = []
    ports: set[int | None] = set()

    def offline(route):  # works offline: nothing may leave the machine
        url = urllib.parse.urlsplit(route.request.url)
        ports.add(url.port)
        if url.hostname in ("127.0.0.1", "localhost"):
            route.continue_()
        else:
            outside.append(route.request.url)
            route.abort()

    page.context.route("**/*", offline)
    open_app(page, live)
    page.wait_for_timeout(1500)  # let the iframe settle; late errors count too
    assert console.errors == []
    assert outside == []
    assert ports == {live.port}  # the page and the scene's client page come from the app
    src = urllib.parse.urlsplit(page.locator("iframe#scene").get_attribute("src"))
    assert src.port == live.port and src.path == "/scene/"  # its websocket: the viser port
    assert f":{live.viewer.port}/session/" in urllib.parse.unquote(src.query)
    assert page.title().startswith("ExoCrutch")
    # Offline: every script comes from this server, none from a CDN.
    srcs = page.evaluate("Array.from(document.scripts).map(s => s.src).filter(Boolean)")
    assert srcs and all(s.startswith(live.url) for s in srcs)
    assert page.evaluate("typeof Plotly") == "object"


def test_scene_renders_the_model(page, live, artifacts):
    open_app(page, live)
    dismiss_scene_notices(page)
    page.wait_for_timeout(1000)
    shot = page.locator("iframe#scene").screenshot(path=str(artifacts / "scene.png"))
    stats = pixel_stats(page, shot)
    assert stats["width"] > 400 and stats["height"] > 250
    assert stats["variance"] > 50, stats  # a blank or single-colour canvas has ~0
    assert stats["colours"] > 40, stats


def test_every_panel_is_present_with_data(page, live):
    open_app(page, live)
    for p in PANELS:
        info = page.evaluate(
            """(p) => { const gd = document.getElementById('plot-' + p);
                 const fl = gd._fullLayout;
                 const axes = Object.keys(fl).filter(k => /^[xy]axis\\d*$/.test(k))
                     .map(k => (fl[k].title && fl[k].title.text) || '');
                 return {n: gd.data.length,
                         points: Math.max(...gd.data.map(t => (t.x || []).length)),
                         title: fl.title.text, axes,
                         svg: gd.querySelectorAll('.main-svg').length}; }""",
            p,
        )
        assert info["n"] > 0 and info["points"] >= 2, (p, info)
        assert info["svg"] > 0 and info["title"], (p, info)
        titled = [a for a in info["axes"] if a]
        assert titled and all("[" in a for a in titled), (p, info["axes"])  # units on axes
    verdicts = page.locator("[data-verdict]")
    assert (
        verdicts.count() == 7
    )  # Whole step first (issue 16), Walking (issue 29), the paper's five
    assert verdicts.first.get_attribute("data-verdict") == "whole_step"
    for i in range(6):
        assert verdicts.nth(i).locator(".v-reason").inner_text().strip()
    assert page.locator("#mobility-table tbody tr").count() == 3
    assert page.locator("#paper-table tbody tr").count() >= 6


def test_control_change_updates_plots_and_scene(page, live, artifacts):
    open_app(page, live)
    dismiss_scene_notices(page)
    page.wait_for_timeout(800)
    before = trace_y(page, "fig8", 0)
    scene_before = page.locator("iframe#scene").screenshot()
    rev0 = page.evaluate("window.exo.data.rev")
    seq = set_number(page, "gait.d", 0.22)
    wait_shown(page, seq)
    after = trace_y(page, "fig8", 0)
    assert after != before
    rev = page.evaluate("window.exo.data.rev")
    assert rev > rev0
    wait_paired(page, rev)  # the viser client shows this scenario
    page.wait_for_timeout(800)
    scene_after = page.locator("iframe#scene").screenshot(path=str(artifacts / "scene-d022.png"))
    assert pixel_diff(page, scene_before, scene_after) > 0.002
    sid = page.evaluate("window.exo.sid")
    assert session(live, sid)["rev"] == rev
    # The slider path works too (a drag fires input events).
    slider = page.locator("[data-path='body.M4'] input[type=range]")
    slider.evaluate("(e) => { e.value = 8; e.dispatchEvent(new Event('input')); }")
    seq = page.evaluate("window.exo.seq")
    wait_shown(page, seq)
    assert page.evaluate("window.exo.values.body.M4") == 8


def test_a_scene_out_of_view_is_left_until_it_comes_near(page, live):
    """Scrolled down to the last panels, a change leaves the scene at the revision it shows
    (the server builds no frames for it); scrolled back, the scene asks for and shows the
    latest one, that of the scenario shown."""
    open_app(page, live)
    page.locator("#plot-cycle").scroll_into_view_if_needed()
    page.wait_for_function("() => window.exo.sceneNear === false")
    rev0 = page.evaluate("window.exo.sceneRev")
    seq = set_number(page, "body.M4", 6.6)
    wait_shown(page, seq)
    rev = page.evaluate("window.exo.data.rev")
    assert rev > rev0
    page.wait_for_timeout(500)
    assert page.evaluate("window.exo.sceneRev") == rev0
    wait_paired(page, rev)  # scrolls the scene into view
    assert page.evaluate("window.exo.sceneRev") == rev
    assert page.evaluate("window.exo.sceneNear") is True


def test_invalid_value_shows_engine_message_and_keeps_result(page, live):
    open_app(page, live)
    shown = page.evaluate("window.exo.shownSeq")
    before = trace_y(page, "fig7", 0)
    rev = page.evaluate("window.exo.data.rev")
    set_number(page, "gait.v", -0.2)
    err = page.locator("[data-err='gait.v']")
    err.wait_for(state="visible")
    assert "must be positive" in err.inner_text()
    assert page.locator("[data-path='gait.v']").get_attribute("class").count("invalid")
    assert page.evaluate("window.exo.shownSeq") == shown
    assert trace_y(page, "fig7", 0) == before
    assert page.evaluate("window.exo.data.rev") == rev
    assert session(live, page.evaluate("window.exo.sid"))["rev"] == rev
    # A valid value clears the message.
    seq = set_number(page, "gait.v", 0.3)
    wait_shown(page, seq)
    assert err.inner_text() == ""
    # An error that names no field (unreachable geometry) shows next to the control changed.
    set_number(page, "gait.d", 0.45)
    err = page.locator("[data-err='gait.d']")
    err.wait_for(state="visible")
    assert "out of reach" in err.inner_text()
    assert page.evaluate("window.exo.data.scenario.gait.d") == 0.27


def test_drag_updates_while_dragging_and_latest_value_wins(page, live):
    open_app(page, live)
    seq0 = page.evaluate("window.exo.seq")
    shown0 = len(page.evaluate("window.exo.timings"))
    # A drag: 90 input events, 16 ms apart (later if the page is busy), M3 from 6 to 15 kg.
    page.evaluate("""() => new Promise((done) => {
        const e = document.querySelector("[data-path='body.M3'] input[type=range]");
        let k = 0;
        const tick = () => {
            k += 1; e.value = (6 + 0.1 * k).toFixed(1); e.dispatchEvent(new Event('input'));
            if (k < 90) setTimeout(tick, 16); else done();
        };
        tick();
    })""")
    requests = page.evaluate("window.exo.seq") - seq0
    assert 2 <= requests < 90  # values in between are never sent
    page.wait_for_function("() => window.exo.idle()")
    assert page.evaluate("window.exo.data.scenario.body.M3") == 15.0
    drawn = len(page.evaluate("window.exo.timings")) - shown0
    assert drawn >= 2, "nothing was drawn while dragging"
    sid = page.evaluate("window.exo.sid")
    deadline = time.monotonic() + 30
    while session(live, sid)["rev"] != page.evaluate("window.exo.data.rev"):
        assert time.monotonic() < deadline
        time.sleep(0.2)
    wait_paired(page, page.evaluate("window.exo.data.rev"))  # the scene shows the last value


def test_two_pages_are_independent(browser, live, artifacts):
    ctx_a = browser.new_context(viewport={"width": 1366, "height": 768})
    ctx_b = browser.new_context(viewport={"width": 1366, "height": 768})
    try:
        a, b = ctx_a.new_page(), ctx_b.new_page()
        open_app(a, live)
        open_app(b, live)
        sid_a, sid_b = a.evaluate("window.exo.sid"), b.evaluate("window.exo.sid")
        assert sid_a != sid_b
        b_before = trace_y(b, "fig8", 0)
        seq = set_number(a, "body.M4", 9)
        wait_shown(a, seq)
        a.wait_for_timeout(500)
        assert trace_y(b, "fig8", 0) == b_before
        assert b.evaluate("window.exo.values.body.M4") == 5
        sa, sb = session(live, sid_a), session(live, sid_b)
        assert sa["rev"] == 2 and sb["rev"] == 1
        assert sa["client_id"] != sb["client_id"]
        wait_paired(a, 2)
        wait_paired(b, 1)
        # Playback is per tab too.
        a.get_by_role("button", name="Play").click()
        a.wait_for_timeout(1200)
        a.get_by_role("button", name="Pause").click()
        ta, tb = a.evaluate("window.exo.t"), b.evaluate("window.exo.t")
        assert ta > tb
        deadline = time.monotonic() + 10
        while abs(session(live, sid_a)["t"] - ta) > 1e-9:
            assert time.monotonic() < deadline
            time.sleep(0.1)
        assert session(live, sid_b)["t"] == pytest.approx(tb)
        # A closed tab frees its state.
        a.close()
        deadline = time.monotonic() + 20
        while session(live, sid_a) is not None:
            assert time.monotonic() < deadline, "closed tab's session still alive"
            time.sleep(0.25)
        assert session(live, sid_b) is not None
    finally:
        ctx_a.close()
        ctx_b.close()


def test_playback_moves_cursor_and_scene(page, live):
    open_app(page, live)
    dismiss_scene_notices(page)
    page.select_option("#speed", "1")
    left0 = page.evaluate("document.querySelector('#plot-fig8 .vline').style.left")
    shot0 = page.locator("iframe#scene").screenshot()
    page.get_by_role("button", name="Play").click()
    page.wait_for_timeout(700)
    page.get_by_role("button", name="Pause").click()
    t = page.evaluate("window.exo.t")
    assert t > page.evaluate("window.exo.timeline.start")
    assert page.evaluate("document.querySelector('#plot-fig8 .vline').style.left") != left0
    page.wait_for_timeout(600)
    shot1 = page.locator("iframe#scene").screenshot()
    assert pixel_diff(page, shot0, shot1) > 0.001
    # Scrub into stage 2: the stage-2 panels show their cursors.
    tl = page.evaluate("window.exo.timeline")
    scrub = "(e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }"
    page.locator("#scrub").evaluate(scrub, (tl["stage2_start"] + tl["stage3_start"]) / 2)
    assert page.locator("#plot-fig11 .dot").is_visible()
    assert "step 1 of 3 · stage 2" in page.locator("#clock").inner_text()
    # The third step's stage 3: the stage-3 panel's cursor sits where the first step's would.
    local = (tl["stage3_start"] + tl["start"] + tl["step_time"]) / 2
    page.locator("#scrub").evaluate(scrub, local + 2 * tl["step_time"])
    assert "step 3 of 3 · stage 3" in page.locator("#clock").inner_text()
    cursor = "parseFloat(document.querySelector('#plot-stage3 .vline').style.left)"
    third = page.evaluate(cursor)
    page.locator("#scrub").evaluate(scrub, local)
    assert "step 1 of 3 · stage 3" in page.locator("#clock").inner_text()
    # within the scrub's 1 ms step on the panel's axis (~0.1 px per ms here)
    assert page.evaluate(cursor) == pytest.approx(third, abs=0.5)


def test_downloads(page, live, artifacts):
    open_app(page, live)
    checks = {
        "json": lambda b: "stage1" in json.loads(b),
        "csv": lambda b: zipfile.is_zipfile(BytesIO(b)),
        "mot": lambda b: b"endheader" in b,
        "mot_cycle": lambda b: b"endheader" in b and b"phi_rear" in b,
        "urdf": lambda b: b"<robot" in b,
        "mjcf": lambda b: b"<mujoco" in b,
    }
    for kind, ok in checks.items():
        page.locator("#downloads summary").click()
        with page.expect_download() as info:
            page.locator(f"[data-download='{kind}']").click()
        path = artifacts / f"download-{kind}-{info.value.suggested_filename}"
        info.value.save_as(path)
        assert ok(path.read_bytes()), kind
    for fmt in ("png", "svg"):
        with page.expect_download() as info:
            page.locator(f"[data-{fmt}='fig7']").click()
        path = artifacts / f"fig7.{fmt}"
        info.value.save_as(path)
        data = path.read_bytes()
        assert data[:4] == b"\x89PNG" if fmt == "png" else b"<svg" in data[:500]


def test_presets_and_reset(page, live):
    open_app(page, live)
    page.select_option("#preset", "tight-bounds")
    page.wait_for_function(
        "() => window.exo.data && window.exo.data.scenario.bounds.tau5_max === 1025"
    )
    assert page.get_by_test_id("bounds.tau5_max").input_value() == "1025"
    page.get_by_role("button", name="Reset to paper").click()
    page.wait_for_function("() => window.exo.data.scenario.bounds.tau5_max === 4100")
    page.get_by_test_id("options.sdot0").select_option("highest")
    page.wait_for_function("() => window.exo.data.scenario.options.sdot0 === 'highest'")
    # Under whole_body the paper's body has no interval with the feet: its trajectory is shown
    # at the legs-welded interval's ṡ0 (issue 16 item 6), the highest of that one.
    sm = page.evaluate("window.exo.data.summary")
    iv = sm["sdot0_interval"] or sm["welded_sdot0_interval"]
    assert sm["sdot0"] == pytest.approx(iv[1])


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080)])
def test_layout_screenshots(browser, live, artifacts, size):
    ctx = browser.new_context(viewport={"width": size[0], "height": size[1]})
    try:
        page = ctx.new_page()
        open_app(page, live)
        dismiss_scene_notices(page)
        page.wait_for_timeout(1500)
        name = f"page-{size[0]}x{size[1]}"
        page.screenshot(path=str(artifacts / f"{name}-viewport.png"))
        page.screenshot(path=str(artifacts / f"{name}-full.png"), full_page=True)
        # Panels readable: no panel narrower than 440 px, the scene at least 60 % of main.
        widths = page.evaluate(
            "Array.from(document.querySelectorAll('.panel')).map(p => p.clientWidth)"
        )
        assert min(widths) >= 440, widths
        scene_w = page.evaluate("document.querySelector('.scene-wrap').clientWidth")
        main_w = page.evaluate("document.querySelector('main').clientWidth")
        assert scene_w >= 0.6 * main_w
        # A card contains its paint (static/app.css): what it would draw outside is cut off.
        assert page.evaluate(OUTSIDE_CARDS) == []
    finally:
        ctx.close()


#: The boxes drawn outside their card (``.card``: ``contain: content``), each as "card › tag.class
#: left,top,right,bottom": those inside an SVG (clipped by their plot), a scroller or a
#: clipping box are left out, which cut them off themselves.
OUTSIDE_CARDS = """() => {
  const out = [];
  for (const card of document.querySelectorAll('.card')) {
    if (!card.getClientRects().length) continue;
    const c = card.getBoundingClientRect();
    for (const e of card.querySelectorAll('*')) {
      if (e.parentElement.closest('svg')) continue;
      let clipped = false;
      for (let p = e.parentElement; p !== card; p = p.parentElement) {
        const s = getComputedStyle(p);
        if (s.overflowX !== 'visible' || s.overflowY !== 'visible') { clipped = true; break; }
      }
      const r = e.getBoundingClientRect();
      if (clipped || !r.width || !r.height) continue;
      const inside = r.left >= c.left - 1 && r.top >= c.top - 1
        && r.right <= c.right + 1 && r.bottom <= c.bottom + 1;
      if (!inside) {
        const box = [r.left, r.top, r.right, r.bottom].map(Math.round).join(',');
        out.push(`${card.id || card.className} › ${e.tagName.toLowerCase()}.${e.className} ${box}`);
      }
    }
  }
  return out;
}"""


def _plot_state(page, panel: str) -> dict:
    return page.evaluate(
        """(p) => {
             const gd = document.getElementById('plot-' + p), fl = gd._fullLayout, ranges = {};
             for (const k of Object.keys(fl)) {
               if (/^[xy]axis\\d*$/.test(k)) ranges[k] = fl[k].range.slice();
             }
             const lines = [...gd.querySelectorAll('.scatterlayer .trace path.js-line')];
             return {ranges, y: gd.data.map(t => Array.from(t.y || [])),
                     text: gd.data.map(t => t.text ? Array.from(t.text) : null),
                     paths: lines.map(e => e.getAttribute('d'))}; }""",
        panel,
    )


def test_data_only_updates_draw_the_new_numbers(page, live):
    """A change of numbers only takes the data-only path (no axes/legend redraw), and what is
    drawn then is exactly the server's new data: arrays, texts and the SVG lines."""
    open_app(page, live)
    slider = page.locator("[data-path='body.M4'] input[type=range]")
    step = float(slider.get_attribute("step"))
    base = page.evaluate("window.exo.values.body.M4")
    slider.evaluate("(e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }", base + step)
    wait_shown(page, page.evaluate("window.exo.seq"))
    before = {p: _plot_state(page, p) for p in PANELS}
    slider.evaluate(
        "(e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }", base + 2 * step
    )
    wait_shown(page, page.evaluate("window.exo.seq"))
    page.wait_for_function("() => window.exo.idle()")
    modes = page.evaluate("window.exo.panelModes")
    assert sum(m in ("fast", "paths") for m in modes.values()) >= 4, modes
    spec = page.evaluate("window.exo.data.panels")
    for p in PANELS:
        now = _plot_state(page, p)
        assert now["y"] == [tr["y"] for tr in spec[p]["data"]][: len(now["y"])], p
        assert now["text"] == [tr.get("text") for tr in spec[p]["data"]][: len(now["text"])], p
        if modes[p] in ("fast", "paths"):
            assert now["ranges"] == before[p]["ranges"], p  # axes kept
        if p in ("fig7", "fig8", "fig11"):
            assert now["paths"] != before[p]["paths"], p  # the lines moved on screen
    # The ranges hold the data they show.
    fig8 = spec["fig8"]["data"][0]["y"]
    lo, hi = sorted(_plot_state(page, "fig8")["ranges"]["yaxis"])
    assert lo <= min(fig8) and max(fig8) <= hi


def _shown(page, path: str, value: float) -> dict:
    wait_shown(page, set_number(page, path, value))
    page.wait_for_function("() => window.exo.idle()")
    return page.evaluate("window.exo.panelModes")


def test_outgrown_axes_and_changed_notes_are_redrawn_without_a_full_redraw(page, live):
    """Data that outgrow an axis get new ranges with the data (mode "range": ticks redrawn,
    no full redraw); a note whose numbers change (why stage 2 is infeasible) is redrawn by the
    page (no relayout). What is drawn is the server's: ranges hold the data, ticks span the new
    range, the note reads the new text. The requests go over the page's socket, not as POSTs."""
    open_app(page, live)
    posts: list[str] = []
    page.on("request", lambda r: "/scenario" in r.url and posts.append(r.url))
    before = _plot_state(page, "fig8")
    modes = _shown(page, "body.M4", 14.0)  # 5 → 14 kg: the normal forces outgrow its axis
    after = _plot_state(page, "fig8")
    ys = [v for tr in page.evaluate("window.exo.data.panels.fig8.data") for v in tr["y"]]
    lo, hi = sorted(after["ranges"]["yaxis"])
    assert max(ys) > max(before["ranges"]["yaxis"])  # the old range no longer held them
    assert modes["fig8"] == "range", modes
    assert page.evaluate("window.exo.panelRanged.fig8") == ["yaxis"]  # time still fits
    assert after["ranges"]["xaxis"] == before["ranges"]["xaxis"]
    assert lo <= min(ys) and max(ys) <= hi
    ticks = page.evaluate(
        "[...document.querySelectorAll('#plot-fig8 .ytick text')]"
        ".map(t => Number(t.textContent.replace('\u2212', '-')))"
    )
    assert max(ticks) > max(before["ranges"]["yaxis"]) and max(ticks) <= hi  # ticks redrawn

    def notes(panel: str) -> tuple[list, list]:
        spec = page.evaluate(f"window.exo.data.panels.{panel}.layout.annotations || []")
        drawn = page.evaluate(  # a line per tspan when Plotly broke the text at <br>
            f"[...document.querySelectorAll('#plot-{panel} .annotation-text')].map(t =>"
            " (t.children.length ? [...t.children] : [t]).map(l => l.textContent).join('<br>'))"
        )
        return [a["text"] for a in spec if "infeasible" in a["text"]], drawn

    _shown(page, "body.M4", 8.7)  # stage 2 infeasible: fig. 11 and the phase plane say why
    first = notes("fig11")[0]
    page.evaluate(
        """() => { window.__relayouts = 0;
                   for (const p of ['fig11', 'phase'])
                     document.getElementById('plot-' + p).on('plotly_relayout',
                                                              () => window.__relayouts++); }"""
    )
    modes = _shown(page, "body.M4", 9.0)  # infeasible for other numbers
    for panel in ("fig11", "phase"):
        wanted, drawn = notes(panel)
        assert modes[panel] in ("fast", "paths", "range"), modes
        assert len(wanted) == 1 and wanted[0] in drawn, (wanted, drawn)
        layout = page.evaluate(
            f"document.getElementById('plot-{panel}').layout.annotations.map(a => a.text)"
        )
        assert wanted[0] in layout  # what downloads and later redraws use
    assert notes("fig11")[0] != first
    assert page.evaluate("window.__relayouts") == 0  # the page drew the new notes itself
    assert posts == []
    assert not page.evaluate(f"{list(PANELS)}.some(window.exo.panelZoomed)")  # ours, not a zoom


def test_user_zoom_is_kept_across_changes(page, live):
    open_app(page, live)
    page.evaluate(
        "() => Plotly.relayout('plot-fig8', {'xaxis.range': [0.6, 0.9], 'yaxis.range': [10, 60]})"
    )
    seq = set_number(page, "body.M3", 6.5)
    wait_shown(page, seq)
    page.wait_for_function("() => window.exo.idle()")
    ranges = _plot_state(page, "fig8")["ranges"]
    assert ranges["xaxis"] == pytest.approx([0.6, 0.9])
    assert ranges["yaxis"] == pytest.approx([10, 60])
    # A double-click gives the ranges back to the page: the next change fits them to the data.
    page.locator("#plot-fig8 .nsewdrag").first.dblclick()
    page.wait_for_function("() => !window.exo.panelZoomed('fig8')")
    seq = set_number(page, "body.M3", 9)
    wait_shown(page, seq)
    page.wait_for_function("() => window.exo.idle()")
    lo, hi = sorted(_plot_state(page, "fig8")["ranges"]["yaxis"])
    ys = [v for tr in page.evaluate("window.exo.data.panels.fig8.data") for v in tr["y"]]
    assert lo <= min(ys) and max(ys) <= hi and hi - lo > 100


def test_scene_renders_at_half_resolution_without_gpu(page, live):
    """Headless chromium renders WebGL in software: the page loads the lite viser client at a
    fixed DPR of 0.5 (?sceneDpr= and ?sceneLite=0 override them)."""
    responses = []
    page.on("response", lambda r: "/scene/" in r.url and responses.append(r))
    open_app(page, live)
    src = page.locator("iframe#scene").get_attribute("src")
    assert "fixedDpr=0.5" in src and "lite=1" in src
    assert [r.headers["x-scene-client"] for r in responses] == ["lite"]
    canvas = scene_canvas_size(page)
    assert canvas["width"] <= 0.55 * canvas["css_width"]
    page.goto(live.url + "/?sceneDpr=1&sceneLite=0")
    page.wait_for_selector("body[data-ready='1']")
    src = page.locator("iframe#scene").get_attribute("src")
    assert "fixedDpr=1" in src and "lite=1" not in src


def scene_canvas_size(page) -> dict:
    frame = page.frame(url=lambda u: "websocket=" in u)
    return frame.evaluate(
        """() => {
           const c = [...document.querySelectorAll('canvas')].sort((a, b) => b.width - a.width)[0];
             return {width: c.width, css_width: c.clientWidth}; }"""
    )


def test_list_fields_have_a_control_per_element(page, live):
    """body.motor_masses (9, eq. 1 order) and body.com_fractions (7): one control each, sent
    as the scenario's lists; an element's error shows next to that element."""
    open_app(page, live)
    assert page.locator("[data-path^='body.motor_masses.'] input[type=number]").count() == 9
    assert page.locator("[data-path^='body.com_fractions.'] input[type=number]").count() == 7
    page.locator("details[data-group='motors'] summary").click()
    page.locator("details[data-group='coms'] summary").click()
    before = trace_y(page, "fig7", 0)
    seq = set_number(page, "body.motor_masses.4", 1.5)
    wait_shown(page, seq)
    masses = page.evaluate("window.exo.data.scenario.body.motor_masses")
    assert masses[4] == 1.5 and masses[:4] == [0.2] * 4 and len(masses) == 9
    assert trace_y(page, "fig7", 0) != before
    seq = set_number(page, "body.com_fractions.6", 0.8)
    wait_shown(page, seq)
    assert page.evaluate("window.exo.data.scenario.body.com_fractions")[6] == 0.8
    set_number(page, "body.motor_masses.2", -1)
    err = page.locator("[data-err='body.motor_masses.2']")
    err.wait_for(state="visible")
    assert "negative" in err.inner_text()
    assert page.evaluate("window.exo.data.scenario.body.motor_masses")[4] == 1.5  # kept


def test_unchanged_panels_are_not_redrawn(page, live):
    """μ enters only the friction checks: a change of μ redraws fig. 9, the stage-3 panel and
    the cycle timeline alone (stage 3's free internal force maximises the friction margins,
    MODEL.md N-S3.6, which moves its efforts and so its energy; each panel's digest tells the
    page which ones changed)."""
    open_app(page, live)
    seq = set_number(page, "friction.mu_crutch", 0.7)
    wait_shown(page, seq)
    page.wait_for_function("() => window.exo.idle()")
    modes = page.evaluate("window.exo.panelModes")
    assert modes["fig9"] in ("paths", "fast", "full")
    assert all(modes[p] == "same" for p in PANELS if p not in ("fig9", "stage3", "cycle")), modes
    assert 0.7 in trace_y(page, "fig9", 1)  # the user's μ line moved


# Records, in the viser iframe, every WebGL frame (three.js clears before it draws) with what
# it is about to draw of the step marks (a checksum of their line-segment buffer), and when the
# marks' new props reach viser's scene-tree store (the message batch applied).
_FRAME_LOG = """() => {
  const marks = () => {
    let line = null;
    window.__viserMutable.nodeRefFromName['/exo/marks'].traverse((o) => {
      if (o.isLineSegments2) line = o;
    });
    const a = line.geometry.attributes.instanceStart.data.array;
    let s = 0;
    for (let i = 0; i < a.length; i++) s += a[i] * (1 + (i % 7));
    return s;
  };
  window.__frames = [];
  window.__applied = [];
  for (const P of [WebGL2RenderingContext.prototype, WebGLRenderingContext.prototype]) {
    const clear = P.clear;
    P.clear = function (...a) {
      window.__frames.push([performance.now(), marks()]);
      return clear.apply(this, a);
    };
  }
  window.__viserSceneTree.subscribe(() => window.__applied.push(performance.now()));
  window.__marks = marks;
}"""


#: viser's client asks for a frame every second whatever happens (its heartbeat, a
#: ``setInterval``) [ms]; the first frame within HEARTBEAT_FRAME_MS after a beat fired is its
#: frame (one was seen 84 ms after its beat).
HEARTBEAT_MS, HEARTBEAT_FRAME_MS = 1000, 200.0

# Records when the heartbeat fires, in every frame of the page (an init script: it wraps
# setInterval before viser's client sets the heartbeat up). The beat's own time is read, not
# guessed from its phase: a beat fires late while the iframe's thread is busy.
_BEAT_LOG = f"""(() => {{
  window.__beats = [];
  const every = window.setInterval;
  window.setInterval = function (fn, ms, ...rest) {{
    if (ms === {HEARTBEAT_MS} && typeof fn === "function") {{
      const beat = fn;
      fn = function (...a) {{
        window.__beats.push(performance.now());
        return beat.apply(this, a);
      }};
    }}
    return every.call(this, fn, ms, ...rest);
  }};
}})();"""


@pytest.mark.parametrize("lite", [True, False], ids=["lite", "stock"])
def test_the_lite_scene_client_draws_an_update_in_its_next_frame(page, live, lite):
    """The lite client applies a scene update on arrival, so the next WebGL frame draws it, and
    that frame is all it renders for the update; viser's stock client applies it in a frame
    that still draws the old scene, and draws the new one a frame later (and more after it).
    Frames of viser's 1-s heartbeat are told apart by when the heartbeat fired."""
    page.set_default_timeout(90_000)
    page.add_init_script(_BEAT_LOG)
    page.goto(live.url + ("/" if lite else "/?sceneLite=0"))
    page.wait_for_selector("body[data-ready='1']")
    wait_paired(page)
    # an iframe out of the viewport gets no animation frames (Chromium throttles it): the
    # scene is measured where a user watches it
    page.locator("iframe#scene").scroll_into_view_if_needed()
    frame = page.frame(url=lambda u: "websocket=" in u)
    frame.evaluate(_FRAME_LOG)
    firsts, extras = [], []
    for i, d in enumerate((0.24, 0.25, 0.26)):
        time.sleep(1.5)  # the last update's frames are over, and a heartbeat has fired
        before = frame.evaluate("() => window.__marks()")
        frame.evaluate("() => { window.__applied.length = 0; }")
        seq = set_number(page, "gait.d", d)
        wait_shown(page, seq)
        wait_paired(page, page.evaluate("window.exo.data.rev"))
        page.wait_for_timeout(300)
        applied, frames, after, beats = frame.evaluate(
            "() => [window.__applied, window.__frames, window.__marks(), window.__beats]"
        )
        assert applied and after != before, f"change {i}: the marks did not change"
        t0 = applied[0]
        assert any(b < t0 for b in beats), f"change {i}: the heartbeat was not seen"

        times = [t for t, _ in frames]
        beat_frames = {
            nxt
            for b in beats
            if (nxt := next((t for t in times if t >= b), None)) is not None
            and nxt - b <= HEARTBEAT_FRAME_MS
        }
        drawn = [(t, m) for t, m in frames if t >= t0]
        assert drawn, f"change {i}: no frame after the update was applied"
        firsts.append(drawn[0][1] == after)
        extras.append(len([t for t, _ in drawn[1:] if t <= t0 + 250 and t not in beat_frames]))
    if lite:
        assert all(firsts), firsts
        assert extras == [0, 0, 0], extras
    else:
        assert not any(firsts), firsts
        # Frames keep coming for 250 ms after a batch arrives; a batch applied late (the iframe
        # busy) leaves fewer of them after its first frame.
        assert max(extras) >= 1, extras
