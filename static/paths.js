/* ExoCrutch: the one module that reads plotly.js internals; the rest of the page uses Plotly's
 * public API only (tests/test_plotly_internals.py checks every other static/*.js).
 *
 * Two parts: new numbers drawn into a panel's SVG by the page (`move`, `note`, below), and
 * what the page reads of a drawn panel that the public API does not give (`drawn`, `ranges`,
 * `frame`, `height`, `lineColor`, at the end): the axis ranges and pixel maps Plotly laid out,
 * the layout height, the default colours it gave traces.
 *
 * While a slider moves only the numbers of a panel change. Plotly.animate (data only, no
 * transition) still recomputes the defaults of every axis and trace and their calc data before
 * it redraws the traces: 10-30 ms of CPU per panel here, ~100 ms per update for the six panels
 * (measured with the CDP profiler), most of the page's part of an update. With the axes laid
 * out, new numbers only move what is drawn: the line and fill paths, the marker and text
 * positions. `move(gd, data)` does that with the axes' own data → pixel maps (`l2p`, for the
 * ranges now on screen) and stores the arrays in `gd.data` (what Plotly plots from next time:
 * downloads, relayouts). Plotly's own state for hover labels (its calc data) is then behind;
 * the caller has Plotly redraw the panel once the page is idle, or before the user points at
 * it (static/app.js, catchUp). Each drawn trace group is matched to its trace by the datum d3
 * bound to it (`__data__[0].trace`, Plotly's calc data); `tests/browser/test_paths.py`
 * compares what this file draws with what Plotly draws from the same numbers.
 *
 * It draws only what it can reproduce: scatter traces on linear axes, lines of linear shape
 * without connected gaps, "toself" and "tonexty" fills of one segment, markers and text labels
 * at the points. When anything else is drawn, or the shape of what is drawn would change (a gap
 * opens, a marker or label appears or goes, a new label is not plain text), nothing is touched
 * and it returns false (`why()` says why): the caller gives the panel to Plotly.
 *
 * `note(gd, i, text)` gives annotation i a new text the same way. Plotly.relayout of an
 * annotation text recomputes the whole figure (its edit type is "calc": 30-45 ms for fig. 11
 * here), though only the text moves: Plotly centres the text of an annotation on its anchor
 * point (text-anchor "middle"), so for a centred one the new text goes where Plotly would put
 * it. It does that for a plain-text annotation (lines split at "<br>", as many as before) that
 * Plotly anchors at its centre, without an arrow, background or border (whose boxes would keep
 * the old text's size).
 */
(() => {
  "use strict";

  // The plotly.js release whose internals (_fullLayout, _fullData, l2p, the calc data d3 binds
  // to trace groups) this file was checked against by tests/browser/test_paths.py. Any other
  // release gets every panel drawn by Plotly itself; tests/test_plotly_pin.py fails when the
  // served plotly.min.js is another release, so an upgrade is checked before it lands.
  const PLOTLY_VALIDATED = "4.1.1";
  const validated = () => window.Plotly?.version === PLOTLY_VALIDATED;

  const PX_LIMIT = 1e5; // pixels: beyond, Plotly clips the path; we leave it to Plotly
  const FILLS = new Set(["none", "toself", "tonexty"]);
  const r2 = (v) => Math.round(v * 100) / 100; // as Plotly writes coordinates

  const axis = (fl, ref, kind) => fl[kind + "axis" + (ref && ref.length > 1 ? ref.slice(1) : "")];
  const textAt = (tr, j) => String((Array.isArray(tr.text) ? tr.text[j] : tr.text) ?? "");
  // Text Plotly draws as it is: no "<…>" (what its text parser takes for a tag), "&" or line
  // break; a "<" or ">" that is not part of one is text ("f6 <= f6_max").
  const plain = (s) => !/<[^<>]*>|&|\n/.test(s);

  // Pixel positions of a trace's points (null where there is no point), or null when one is
  // out of reach.
  function pixels(xa, ya, tr) {
    const xs = tr.x || [], ys = tr.y || [];
    const n = Math.min(xs.length, ys.length);
    const out = new Array(n);
    for (let j = 0; j < n; j++) {
      const x = xs[j], y = ys[j];
      if (x === null || y === null || !Number.isFinite(x) || !Number.isFinite(y)) { out[j] = null; continue; }
      const px = r2(xa.l2p(x)), py = r2(ya.l2p(y));
      if (!(Math.abs(px) < PX_LIMIT && Math.abs(py) < PX_LIMIT)) return null;
      out[j] = [px, py];
    }
    return out;
  }

  function segments(pts) {
    const segs = [];
    let cur = null;
    for (const p of pts) {
      if (p === null) { cur = null; continue; }
      if (!cur) segs.push((cur = []));
      cur.push(p);
    }
    return segs;
  }

  const path = (seg) => "M" + seg.map((p) => p[0] + "," + p[1]).join("L");

  let why = ""; // why the last move() left its panel to Plotly (for tests and debugging)
  const no = (reason) => { why = reason; return null; };
  const refuse = (reason) => { why = reason; return false; };

  // What moves for one drawn trace: [element, attribute, value] edits, or null if the trace is
  // not one this file can redraw.
  function plan(fl, g, ft, tr) {
    if (ft.type !== "scatter" || !FILLS.has(ft.fill || "none") || ft.connectgaps || ft.texttemplate) return no("kind of trace");
    if (ft.error_x?.visible || ft.error_y?.visible) return no("error bars");
    const xa = axis(fl, ft.xaxis, "x"), ya = axis(fl, ft.yaxis, "y");
    if (!xa || !ya || xa.type !== "linear" || ya.type !== "linear") return no("axis type");
    const pts = pixels(xa, ya, tr);
    if (!pts) return no(`points out of reach (${ft.name})`);
    const mode = ft.mode || "";
    const edits = [];
    const segs = segments(pts);
    const lines = g.querySelectorAll(":scope > g.lines > path.js-line");
    if (mode.includes("lines")) {
      if ((ft.line?.shape || "linear") !== "linear" || lines.length !== segs.length || segs.some((s) => s.length < 2)) return no(`line segments (${ft.name})`);
      segs.forEach((s, k) => edits.push([lines[k], "d", path(s)]));
    } else if (lines.length) return no("lines");
    const drawn = pts.filter((p) => p !== null);
    const marks = g.querySelectorAll(":scope > g.points > path.point");
    if (mode.includes("markers")) {
      if (marks.length !== drawn.length) return no(`markers (${ft.name})`);
      drawn.forEach((p, k) => edits.push([marks[k], "transform", `translate(${p[0]},${p[1]})`]));
    } else if (marks.length) return no("markers");
    // A label is a <text> in a g.textpoint; Plotly may or may not keep an empty g.textpoint for a
    // point without one: the labelled points and the <text>s on screen are matched in order.
    const labels = [...g.querySelectorAll(":scope > g.text > g.textpoint > text")];
    if (mode.includes("text")) {
      const now = pts.flatMap((p, j) => (p === null || !textAt(tr, j) ? [] : [j]));
      if (labels.length !== now.length) return no(`labels: ${labels.length} → ${now.length} (${ft.name})`);
      for (let k = 0; k < now.length; k++) {
        const node = labels[k], text = textAt(tr, now[k]);
        const changed = text !== (node.getAttribute("data-unformatted") ?? node.textContent);
        if (changed && (!plain(text) || node.children.length)) return no(`label not plain text (${ft.name})`);
        edits.push([node, "x", pts[now[k]][0]], [node, "y", pts[now[k]][1]]);
        if (changed) edits.push([node, "text", text]);
      }
    } else if (labels.length) return no("labels");
    return { edits, segs };
  }

  // Moves the drawn traces of panel `gd` to `data` (one {x, y[, text]} per trace of gd.data, in
  // order); true when done, false (nothing changed) when Plotly has to draw it.
  function move(gd, data) {
    why = "";
    if (!validated()) return refuse(`plotly.js ${window.Plotly?.version} is not ${PLOTLY_VALIDATED}`);
    const fl = gd._fullLayout;
    if (!fl || !gd.data || data.length > gd.data.length) return refuse("not drawn yet");
    const edits = [], shown = new Set();
    for (const layer of gd.querySelectorAll(".scatterlayer")) {
      const groups = [...layer.children].filter((g) => g.classList.contains("trace"));
      const fulls = groups.map((g) => g.__data__?.[0]?.trace);
      if (fulls.some((ft) => !ft)) return refuse("drawn trace unknown");
      for (const ft of fulls) shown.add(ft.index);
      const plans = fulls.map((ft, k) => (ft.index < data.length
        ? plan(fl, groups[k], ft, data[ft.index]) : { edits: [], keep: true }));
      for (let k = 0; k < groups.length; k++) {
        const p = plans[k];
        if (!p) return false; // why: set by plan()
        if (p.keep) { // a trace the page added (verify.js): left as drawn, and no fill to it
          if (fulls[k + 1]?.fill === "tonexty" || fulls[k].fill !== "none") return refuse("fill next to an added trace");
          continue;
        }
        edits.push(...p.edits);
        const fills = groups[k].querySelectorAll(":scope > g.fills path.js-fill");
        const own = fulls[k].fill === "toself", next = fulls[k + 1]?.fill === "tonexty";
        if (fills.length !== (own ? 1 : 0) + (next ? 1 : 0) || (own && next)) return refuse(`fills ${fills.length} (${fulls[k].name}: own ${own}, next ${next})`);
        if (own || next) {
          const a = p.segs, b = next ? plans[k + 1]?.segs : null;
          if (a.length !== 1 || (next && (!b || b.length !== 1))) return refuse("fill segments");
          const d = next ? path(a[0]) + "L" + path(b[0].slice().reverse()).slice(1) + "Z" : path(a[0]) + "Z";
          edits.push([fills[0], "d", d]);
        }
      }
    }
    const lost = (gd._fullData || []).find((ft) => ft.index < data.length && ft.visible === true && !shown.has(ft.index));
    if (lost) return refuse(`trace not drawn (${lost.name})`);
    for (const [node, attr, value] of edits) {
      if (attr === "text") { node.textContent = value; node.setAttribute("data-unformatted", value); }
      else node.setAttribute(attr, value);
    }
    data.forEach((d, i) => Object.assign(gd.data[i], d));
    return true;
  }

  const CLEAR = "rgba(0,0,0,0)";

  // Annotation `i` of panel `gd` with the text `text`: true when drawn, false (nothing changed)
  // when Plotly has to draw it. Lines are split at "<br>" (Plotly draws one tspan.line each,
  // all centred on the same x); the number of lines must stay. "Centred" is read off the
  // drawing: the text's middle is at the annotation's anchor point.
  function note(gd, i, text) {
    why = "";
    if (!validated()) return refuse(`plotly.js ${window.Plotly?.version} is not ${PLOTLY_VALIDATED}`);
    const fl = gd._fullLayout, fa = fl?.annotations?.[i], a = gd.layout?.annotations?.[i];
    const node = gd.querySelector(`g.annotation[data-index="${i}"] text.annotation-text`);
    if (!fa || !a || !node) return refuse("annotation not drawn");
    const lines = text.split("<br>"), was = String(fa.text).split("<br>");
    if (![...lines, ...was].every(plain) || /\$/.test(text)) return refuse("annotation not plain text");
    const spans = [...node.children];
    const drawn = lines.length === 1 ? !spans.length
      : spans.length === lines.length && spans.every((t) => t.matches("tspan.line") && !t.children.length);
    if (!drawn || was.length !== lines.length) return refuse(`annotation lines: ${was.length} → ${lines.length}`);
    if (fa.showarrow || fa.bgcolor !== CLEAR || fa.bordercolor !== CLEAR || fa.textangle || fa.xref !== "paper") return refuse("annotation not bare");
    const box = node.parentNode.getAttribute("transform")?.match(/^translate\(([-\d.e]+)[ ,]/);
    const middle = box ? Number(box[1]) + Number(node.getAttribute("x")) : NaN;
    const anchor = fl._size.l + fa.x * fl._size.w + (fa.xshift || 0);
    if (node.getAttribute("text-anchor") !== "middle" || !(Math.abs(middle - anchor) <= 1)) return refuse("annotation not centred");
    if (spans.length) lines.forEach((line, k) => { spans[k].textContent = line; });
    else node.textContent = text;
    node.setAttribute("data-unformatted", text);
    a.text = fa.text = text;
    return true;
  }

  // ---------------------------------------------------------------- reading a drawn panel
  // Unguarded by PLOTLY_VALIDATED: the page has no Plotly-drawn fallback for these; on a
  // release without them the cursors and the overlay colours go, the panels stay.

  const AXIS_RE = /^[xy]axis\d*$/;

  // Plotly has laid panel `gd` out (its full layout exists).
  const drawn = (gd) => Boolean(gd._fullLayout);

  // The range on screen of every axis of panel `gd`: {xaxis: [a, b], yaxis2: [a, b], …}.
  function ranges(gd) {
    const out = {};
    for (const [k, ax] of Object.entries(gd._fullLayout)) if (AXIS_RE.test(k) && ax.range) out[k] = ax.range.slice();
    return out;
  }

  // The axes `xref`, `yref` ("x", "y2", …) of panel `gd` for the ranges on screen: the x range,
  // data → pixel maps `x(v)`, `y(v)` from the panel's corner, the y axis' `top` and `height`
  // [px]; null when either axis is not drawn.
  function frame(gd, xref, yref) {
    const fl = gd._fullLayout, xa = fl && axis(fl, xref, "x"), ya = fl && axis(fl, yref, "y");
    if (!xa || !ya) return null;
    return {
      xRange: xa.range,
      x: (v) => xa._offset + xa.l2p(v),
      y: (v) => ya._offset + ya.l2p(v),
      top: ya._offset,
      height: ya._length,
    };
  }

  // The height [px] Plotly laid panel `gd` out at.
  const height = (gd) => gd._fullLayout.height;

  // The line colour of trace `i` of panel `gd` as Plotly draws it (its default when the trace
  // names none); undefined when there is none.
  const lineColor = (gd, i) => gd._fullData?.[i]?.line?.color;

  window.exoPaths = { move, note, why: () => why, PLOTLY_VALIDATED, drawn, ranges, frame, height, lineColor };
})();
