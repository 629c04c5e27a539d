"""static/paths.js in headless Chromium: new numbers the page draws into a Plotly panel itself
are drawn where Plotly draws them; what it cannot reproduce it leaves to Plotly untouched; and
Plotly's own state catches up before the user hovers, zooms or the panel is relaid out."""

from __future__ import annotations

import json

import pytest
from browser_helpers import assert_drawn_alike, drawn, open_app

pytestmark = [pytest.mark.browser, pytest.mark.slow]

PANELS = ("fig7", "fig8", "fig9", "fig11", "fig12", "phase")
DATA_ONLY = "{transition: {duration: 0}, frame: {duration: 0, redraw: false}, mode: 'immediate'}"

# Two subplots; lines, a gap, a "tonexty" band, a "toself" polygon, markers with labels (one
# empty), a trace hidden in the legend. Fixed ranges, as the page gives its panels.
FIGURE = {
    "data": [
        {"mode": "lines", "x": [0, 1, 2, 3, 4, 5], "y": [1, 2, 1, 3, 2, 4]},
        {"mode": "lines", "x": [0, 1, 2, 3, 4, 5], "y": [2, 3, 3, 4, 4, 5], "fill": "tonexty"},
        {"mode": "lines", "x": [1, 2, 2, 1, 1], "y": [6, 6, 7, 7, 6], "fill": "toself"},
        {
            "mode": "markers+text",
            "x": [1, 3, 4],
            "y": [8, 8.5, 8],
            "text": ["a", "", "c"],
            "textposition": "top center",
        },
        {
            "mode": "lines",
            "x": [0, 1, 2, None, 3, 4],
            "y": [1, 2, 3, None, 2, 1],
            "xaxis": "x2",
            "yaxis": "y2",
        },
        {"mode": "lines", "x": [0, 5], "y": [0, 0], "visible": "legendonly"},
    ],
    "layout": {
        "width": 600,
        "height": 400,
        "showlegend": False,
        "xaxis": {"range": [0, 5], "domain": [0, 0.45]},
        "yaxis": {"range": [0, 10]},
        "xaxis2": {"range": [0, 5], "domain": [0.55, 1], "anchor": "y2"},
        "yaxis2": {"range": [0, 4], "anchor": "x2"},
    },
}
# The same structure, other numbers (and one changed label; the band's traces get 8 points).
MOVED = [
    {"x": [0, 0.5, 1, 2, 3, 4, 4.5, 5], "y": [1.5, 2, 2.5, 1.2, 2.8, 2.2, 3, 3.5]},
    {"x": [0, 0.5, 1, 2, 3, 4, 4.5, 5], "y": [2.5, 3, 3.5, 3.1, 4.2, 4.4, 4, 5.5]},
    {"x": [1.5, 3, 3, 1.5, 1.5], "y": [5.5, 5.5, 7.5, 7.5, 5.5]},
    {"x": [1.2, 2.5, 4.5], "y": [7.5, 9, 8.2], "text": ["a", "", "c = 2"]},
    {"x": [0.5, 1, 2.5, None, 3.5, 4.5], "y": [0.5, 2.5, 3.5, None, 1, 2]},
    {"x": [0, 5], "y": [1, 1]},
]


def _open_bare(page, live) -> None:
    """A page with only plotly.js and paths.js, from the app (no panels, no scene)."""
    page.goto(f"{live.url}/api/v1/health")  # same origin as the scripts
    for src in ("/vendor/plotly.min.js", "/assets/paths.js"):
        page.add_script_tag(url=live.url + src)
    page.wait_for_function("() => window.Plotly && window.exoPaths")


def _plot(page, figure: dict) -> None:
    page.evaluate(
        """(fig) => {
             let gd = document.getElementById('synthetic');
             if (!gd) {
               gd = document.createElement('div'); gd.id = 'synthetic';
               document.body.prepend(gd);
             }
             return Plotly.newPlot(gd, fig.data.map((t) => ({type: 'scatter', ...t})), fig.layout);
           }""",
        figure,
    )


def _move(page, data: list) -> bool:
    return page.evaluate(
        "(d) => window.exoPaths.move(document.getElementById('synthetic'), d)", data
    )


def _plotly_draws(page, plot_id: str, data: list) -> None:
    page.evaluate(
        f"([id, d]) => Plotly.animate(id, {{data: d, traces: d.map((_, i) => i)}}, {DATA_ONLY})",
        [plot_id, data],
    )


def _gd_data(page, plot_id: str) -> list:
    return page.evaluate(
        "(id) => document.getElementById(id).data.map(t => ({x: t.x, y: t.y, text: t.text}))",
        plot_id,
    )


def test_moved_elements_are_where_plotly_draws_them(page, live):
    """Lines with a gap, a band filled to the next trace, a filled polygon, markers with labels
    (one changing its text), a second subplot: moved by the page, then drawn by Plotly from
    the same numbers: the same picture (paths within 1 px, markers and labels exactly)."""
    _open_bare(page, live)
    _plot(page, FIGURE)
    before = drawn(page, "synthetic")
    assert _move(page, MOVED), page.evaluate("window.exoPaths.why()")
    mine = drawn(page, "synthetic")
    assert mine != before
    assert [t["labels"][-1][2] for t in mine["traces"] if t["labels"]] == ["c = 2"]
    data = _gd_data(page, "synthetic")  # what Plotly plots from next
    for got, want in zip(data, MOVED, strict=True):
        assert got["x"] == want["x"] and got["y"] == want["y"]
    assert data[3]["text"] == ["a", "", "c = 2"]
    _plotly_draws(page, "synthetic", MOVED)
    assert_drawn_alike(mine, drawn(page, "synthetic"))


def _with(index: int, **change) -> list:
    data = [dict(t) for t in MOVED]
    data[index] = {**data[index], **change}
    return data


@pytest.mark.parametrize(
    ("data", "layout", "reason"),
    [
        (_with(4, y=[0.5, None, 3.5, None, 1, 2]), {}, "line segments"),  # a new gap
        (_with(3, text=["a", "b", "c"]), {}, "labels: 2 → 3"),  # a label appears
        (_with(3, text=["a", "", "<b>c</b>"]), {}, "label not plain text"),
        (_with(3, y=[7.5, None, 8.2]), {}, "markers"),  # a marker goes
        (MOVED, {"yaxis": {"type": "log", "range": [-1, 1]}}, "axis type"),
        (_with(0, x=[0, 0.5, 1, 2, 3, 4, 4.5, 1e16]), {}, "out of reach"),  # ~1e15 px away
    ],
)
def test_what_it_cannot_redraw_is_left_to_plotly_untouched(page, live, data, layout, reason):
    _open_bare(page, live)
    _plot(page, {**FIGURE, "layout": {**FIGURE["layout"], **layout}})
    before, before_data = drawn(page, "synthetic"), _gd_data(page, "synthetic")
    assert not _move(page, data)
    assert reason in page.evaluate("window.exoPaths.why()")
    assert drawn(page, "synthetic") == before
    assert _gd_data(page, "synthetic") == before_data


def test_other_trace_types_are_left_to_plotly(page, live):
    _open_bare(page, live)
    fig = json.loads(json.dumps(FIGURE))
    fig["data"].append({"type": "bar", "x": [1, 2], "y": [1, 2]})
    _plot(page, fig)
    before = drawn(page, "synthetic")
    assert not _move(page, [*MOVED, {"x": [1, 2], "y": [2, 1]}])
    assert "trace not drawn" in page.evaluate("window.exoPaths.why()")
    assert drawn(page, "synthetic") == before


# A centred note (as the page's "stage 2 infeasible" ones) and a left-anchored title.
NOTES = [
    {
        "text": "<b>(a) title</b>",
        "x": 0,
        "y": 1,
        "xref": "paper",
        "yref": "paper",
        "xanchor": "left",
        "yanchor": "bottom",
        "showarrow": False,
    },
    {
        "text": "Stage 2 infeasible: needs 1.312 1/s",
        "x": 0.5,
        "y": 0.5,
        "xref": "paper",
        "yref": "paper",
        "showarrow": False,
        "font": {"size": 13, "color": "#b42318"},
    },
]

_NOTE_DRAWN = """(i) => {
  const t = document.querySelector(`#synthetic g.annotation[data-index="${i}"] text`);
  const lines = t.children.length ? [...t.children] : [t];
  return lines.map((l) => {
    const b = l.getBoundingClientRect();
    return {text: l.textContent, middle: (b.left + b.right) / 2, y: b.top};
  });
}"""


def _note(page, i: int, text: str) -> bool:
    return page.evaluate(
        "([i, t]) => window.exoPaths.note(document.getElementById('synthetic'), i, t)", [i, text]
    )


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (None, "Stage 2 infeasible: ṡ0 ≥ 1.299 1/s but f6 <= f6_max needs ṡ0 ≤ 1.2 1/s, longer"),
        (
            "Stage 2 infeasible: w > 0 needs ṡ0 ≥ 1.3 1/s<br>but f6 ≤ f6_max needs ṡ0 ≤ 1.2 1/s",
            "Stage 2 infeasible: w > 0 needs ṡ0 ≥ 1.35 1/s<br>but τ5 ≤ τ5_max needs ṡ0 ≤ 1.1 1/s",
        ),
    ],
    ids=["one line", "two lines"],
)
def test_a_new_note_text_is_where_plotly_draws_it(page, live, old, new):
    """A centred plain-text annotation (one line, or lines split at <br>) gets its new text from
    the page, where Plotly puts it (its relayout of an annotation text recomputes the whole
    figure)."""
    _open_bare(page, live)
    notes = [NOTES[0], {**NOTES[1], "text": old or NOTES[1]["text"]}]
    _plot(page, {**FIGURE, "layout": {**FIGURE["layout"], "annotations": notes}})
    assert _note(page, 1, new), page.evaluate("window.exoPaths.why()")
    mine = page.evaluate(_NOTE_DRAWN, 1)
    assert page.evaluate("document.getElementById('synthetic').layout.annotations[1].text") == new
    page.evaluate("(t) => Plotly.relayout('synthetic', {'annotations[1].text': t})", new)
    plotly = page.evaluate(_NOTE_DRAWN, 1)
    assert [m["text"] for m in mine] == [p["text"] for p in plotly] == new.split("<br>")
    for m, p in zip(mine, plotly, strict=True):
        assert abs(m["middle"] - p["middle"]) <= 1 and m["y"] == p["y"]


@pytest.mark.parametrize(
    ("index", "text", "change", "reason"),
    [
        (0, "<b>(a) other</b>", {}, "not plain text"),
        (1, "needs <b>1.3</b> 1/s", {}, "not plain text"),
        (0, "(a) other", {"annotations[0].text": "(a) title"}, "not centred"),  # left-anchored
        (1, "needs 1.3 1/s", {"annotations[1].bgcolor": "#eee"}, "not bare"),
        (1, "needs 1.3 1/s", {"annotations[1].showarrow": True}, "not bare"),
        (1, "needs 1.3 1/s", {"annotations[1].xanchor": "left"}, "not centred"),
        (1, "needs 1.3 1/s<br>but 1.2", {}, "annotation lines: 1 → 2"),
    ],
)
def test_a_note_it_cannot_redraw_is_left_to_plotly_untouched(
    page, live, index, text, change, reason
):
    _open_bare(page, live)
    _plot(page, {**FIGURE, "layout": {**FIGURE["layout"], "annotations": NOTES}})
    if change:
        page.evaluate("(c) => Plotly.relayout('synthetic', c)", change)
    before = page.evaluate(_NOTE_DRAWN, index)
    assert not _note(page, index, text)
    assert reason in page.evaluate("window.exoPaths.why()")
    assert page.evaluate(_NOTE_DRAWN, index) == before


def _change(page, value: float) -> dict:
    seq = page.evaluate(
        """(v) => { const s = document.querySelector("[data-path='body.M4'] input[type=range]");
                    s.value = v; s.dispatchEvent(new Event('input')); return window.exo.seq; }""",
        value,
    )
    page.wait_for_function("(s) => window.exo.shownSeq >= s && window.exo.idle()", arg=seq)
    return page.evaluate("window.exo.panelModes")


def _assert_new_y_range_holds_the_data(page, panel: str) -> None:
    """After a "range" update that re-ranged the y axis (not one the server ranges itself, as
    the phase plane's), the range on screen holds the shown traces' data."""
    lo, hi, ys = page.evaluate(
        """(p) => {
             const gd = document.getElementById('plot-' + p), spec = window.exo.data.panels[p];
             if (!window.exo.panelRanged[p].includes('yaxis') || (spec.layout.yaxis || {}).range)
               return [0, 0, []];
             const ys = spec.data
               .filter(t => t.visible !== 'legendonly' && (t.yaxis || 'y') === 'y')
               .flatMap(t => t.y).filter(v => v !== null);
             return [...gd._fullLayout.yaxis.range.slice().sort((a, b) => a - b), ys];
           }""",
        panel,
    )
    assert all(lo <= y <= hi for y in ys), (panel, lo, hi)


def test_the_app_panels_drawn_by_the_page_match_plotly(page, live):
    """Slider steps of the patient's trunk mass: the panels whose axes stay are drawn by the
    page (mode "paths"), and so are the traces of panels whose outgrown axes Plotly gave new
    ranges (mode "range"); they look as Plotly draws the same numbers, in all six panels."""
    open_app(page, live)
    page.evaluate("window.exo.catchUpMs = 1e9")  # Plotly redraws only when asked here
    seen, ranged = set(), set()
    for value in (5.2, 5.4, 5.6, 7.0, 8.0):
        modes = _change(page, value)
        assert sum(m in ("paths", "range") for m in modes.values()) >= 5, (
            modes,
            page.evaluate("window.exo.panelRefusals"),
        )
        for panel in PANELS:
            if modes[panel] not in ("paths", "range"):
                continue
            seen.add(panel)
            if modes[panel] == "range":
                ranged.add(panel)
                _assert_new_y_range_holds_the_data(page, panel)
            mine = drawn(page, "plot-" + panel)
            assert page.evaluate("(p) => window.exo.panelBehind(p)", panel)
            page.evaluate("(p) => window.exo.catchUp(p)", panel)
            assert not page.evaluate("(p) => window.exo.panelBehind(p)", panel)
            assert_drawn_alike(mine, drawn(page, "plot-" + panel))
    assert seen == set(PANELS) and ranged, ranged


def _calc_y(page, panel: str, index: int = 0) -> list:
    """Plotly's own numbers for trace ``index`` (its calc data: what hover labels read)."""
    return page.evaluate(
        """([p, i]) => document.getElementById('plot-' + p).calcdata
             .find(cd => cd[0].trace.index === i).map(pt => pt.y)""",
        [panel, index],
    )


def test_plotly_catches_up_before_hover_relayout_and_when_idle(page, live):
    open_app(page, live)
    page.evaluate("window.exo.catchUpMs = 1e9")
    old = page.evaluate("document.getElementById('plot-fig8').data[0].y.slice()")
    modes = _change(page, 5.3)
    assert modes["fig8"] == modes["fig7"] == "paths", modes
    new = page.evaluate("document.getElementById('plot-fig8').data[0].y.slice()")
    assert new != old
    assert _calc_y(page, "fig8") == pytest.approx(old)  # behind: the previous numbers
    # The pointer over the panel (before any hover label or zoom): Plotly has the new ones.
    page.locator("#plot-fig8").hover()  # scrolled into view, the pointer to its centre
    page.wait_for_function("() => !window.exo.panelBehind('fig8')")
    assert _calc_y(page, "fig8") == pytest.approx(new)
    # A new width relays fig. 7 out from the new numbers, not the ones Plotly last had.
    page.mouse.move(0, 0)
    assert page.evaluate("window.exo.panelBehind('fig7')")
    want = page.evaluate("document.getElementById('plot-fig7').data[0].y.slice()")
    width = page.evaluate("document.getElementById('plot-fig7')._fullLayout.width")
    page.set_viewport_size({"width": 1500, "height": 768})
    page.wait_for_function(
        "(w) => document.getElementById('plot-fig7')._fullLayout.width !== w", arg=width
    )
    assert _calc_y(page, "fig7") == pytest.approx(want)
    # Idle: every panel catches up by itself.
    page.evaluate("window.exo.catchUpMs = 200")
    _change(page, 5.5)
    page.wait_for_function(f"() => !{list(PANELS)}.some(window.exo.panelBehind)")
    for panel in PANELS:
        want = page.evaluate(f"document.getElementById('plot-{panel}').data[0].y")
        got = [v for v in _calc_y(page, panel) if v is not None]
        assert got == pytest.approx([v for v in want if v is not None])


def test_another_plotly_release_is_left_to_plotly(page, live):
    """paths.js reads plotly.js internals: on any release but the validated one it draws
    nothing itself and says why (the panel is then Plotly's)."""
    _open_bare(page, live)
    _plot(page, FIGURE)
    before = drawn(page, "synthetic")
    assert page.evaluate("Plotly.version") == page.evaluate("window.exoPaths.PLOTLY_VALIDATED")
    page.evaluate("Plotly.version = '9.9.9'")
    assert not _move(page, MOVED)
    assert "9.9.9" in page.evaluate("window.exoPaths.why()")
    assert drawn(page, "synthetic") == before
