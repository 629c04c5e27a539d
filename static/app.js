/* ExoCrutch browser app.
 *
 * The page holds the controls and the Plotly panels; the 3D scene is the viser client in an
 * iframe, paired with this tab through a session id (the iframe's viser websocket path is
 * /session/<id>). Every control change POSTs the whole scenario to
 * /api/v1/ui/session/<id>/scenario: the server analyses it (cached), shows it in this tab's
 * viser scene and answers the panels as Plotly JSON. Stale requests are aborted and their
 * answers ignored (sequence numbers): the latest value wins. Playback is driven here: the page
 * animates the time, moves the plot cursors and tells the server the time over a websocket
 * (throttled), which poses this tab's scene.
 */
(() => {
  "use strict";

  const PANELS = [
    { id: "fig7", tools: ["bounds"] },
    { id: "fig8" },
    { id: "fig9" },
    { id: "fig12" },
    { id: "fig11" },
    { id: "feet" },
    { id: "phase" },
    { id: "stage3" },
    { id: "cycle" },
  ];
  const BUSY_DELAY_MS = 300;
  const TIME_SEND_MS = 33;
  const RENDER_SLICE_MS = 80;
  const CAMERA = "initialCameraPosition=0.8,-2.15,0.98&initialCameraLookAt=0.12,0,0.66&initialCameraUp=0,0,1&initialCameraFov=0.75";

  const sid = (crypto.randomUUID ? crypto.randomUUID() : String(Math.random()).slice(2) + Date.now()).replace(/[^A-Za-z0-9_-]/g, "");
  const S = {
    sid,
    config: null,
    values: null,        // the full scenario, SI units
    controls: new Map(), // path -> {spec, root, set(value), err}
    seq: 0,
    shownSeq: -1,
    controller: null,
    busyTimer: null,
    lastChanged: null,
    dirty: false,        // a drag moved on while a request was in flight
    waiting: new Map(),  // seq -> the request sent over the websocket, until answered
    pending: null,       // the newest answer waiting to be drawn
    rendering: false,
    data: null,
    timeline: { start: 0, stage2_start: 0, end: 1 },
    t: 0,
    playing: false,
    speed: 0.5,
    loop: true,
    lastFrame: null,
    looping: false,      // the animation loop is running
    lastSent: 0,
    sentT: null,
    ws: null,
    paired: false,
    sceneRev: 0,
    sceneTimes: {},      // scene revision -> {ms: server time to show it, frames_ms: to build its frames, sent_wall: epoch ms when it began to go out}
    showBounds: false,
    cursors: {},         // panel id -> its playback cursors (layout.meta.cursor of its spec)
    timings: [],
    errors: 0,
    missing: new Set(),  // parts of the shown revision not received yet (partsNear)
    asked: new Set(),    // of those, the ones asked for
    partsInFlight: 0,
    partsDrawing: 0,
  };
  // Exposed for tests and the benchmark; S.load(scenario) shows a whole scenario (design.js).
  window.exo = S;
  // The newest scenario drawn (settled), and every part of it too (idle).
  S.settled = () => !S.controller && !S.dirty && !S.pending && !S.rendering && S.shownSeq === S.seq;
  S.idle = () => S.settled() && !S.missing.size && !S.partsInFlight && !S.partsDrawing;

  const $ = (sel, root = document) => root.querySelector(sel);
  const el = (tag, attrs = {}, ...kids) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? "" : v);
    }
    for (const k of kids) if (k !== null && k !== undefined) e.append(k);
    return e;
  };
  S.el = el; // for the page's other modules (sweep.js)
  const clone = (x) => JSON.parse(JSON.stringify(x));
  const getPath = (obj, path) => path.split(".").reduce((o, k) => (o == null ? o : o[k]), obj);
  const setPath = (obj, path, v) => {
    const ks = path.split(".");
    const last = ks.pop();
    ks.reduce((o, k) => (o[k] ??= {}), obj)[last] = v;
  };
  const fmt = (v, digits = 4) => {
    if (v === null || v === undefined || Number.isNaN(v)) return "";
    const x = Number(v);
    if (!Number.isFinite(x)) return String(v);
    return String(Number(x.toPrecision(digits)));
  };

  // ------------------------------------------------------------------ controls

  function buildControls() {
    const root = $("#controls");
    root.innerHTML = "";
    for (const group of S.config.controls) {
      const det = el("details", { open: ["body", "gait", "bounds", "friction", "device", "stage2"].includes(group.id) ? true : null, "data-group": group.id },
        el("summary", { text: group.title }));
      for (const spec of group.controls) det.append(buildControl(spec));
      root.append(det);
    }
  }

  function rangeText(spec) {
    // The engine's accepted range (what the number box may hold); the slider spans a
    // practical part of it.
    if (spec.valid) return spec.valid;
    if (spec.kind === "number" || spec.kind === "int") return `${fmt(spec.min)} – ${fmt(spec.max)} ${spec.unit}`;
    return "";
  }

  function buildControl(spec) {
    const id = "c-" + spec.path.replace(/\W/g, "-");
    const err = el("div", { class: "err", "data-err": spec.path, role: "alert" });
    const tip = [spec.doc, spec.help, spec.valid && `accepted: ${spec.valid}`,
      (spec.kind === "number" || spec.kind === "int") && `slider: ${fmt(spec.min)} – ${fmt(spec.max)} ${spec.unit}`]
      .filter(Boolean).join("\n");
    const root = el("div", { class: "ctl", "data-path": spec.path, title: tip });
    const top = el("div", { class: "ctl-top" }, el("label", { for: id, text: spec.label }),
      el("span", { class: "range", text: rangeText(spec), title: "accepted range" }));
    root.append(top);
    let set;
    if (spec.kind === "number" || spec.kind === "int") {
      const scale = spec.scale || 1;
      const slider = el("input", { type: "range", min: spec.min, max: spec.max, step: spec.step, "aria-label": spec.label + " slider" });
      const box = el("input", { type: "number", id, step: spec.step, "data-testid": spec.path, placeholder: spec.nullable || "" });
      const unit = el("span", { class: "unit", text: spec.unit });
      const toSI = (shown) => {
        if (shown === "" || shown === null) return spec.nullable ? null : NaN;
        const x = Number(shown);
        if (spec.kind === "int") return Number.isInteger(x) ? x : x;
        return x / scale;
      };
      set = (v) => {
        if (v === null || v === undefined) { box.value = ""; slider.value = spec.min; return; }
        const shown = v * scale;
        box.value = spec.kind === "int" ? String(v) : fmt(shown, 6);
        slider.value = shown;
      };
      slider.addEventListener("input", () => {
        box.value = spec.kind === "int" ? slider.value : fmt(Number(slider.value), 6);
        change(spec.path, toSI(slider.value), true);
      });
      box.addEventListener("change", () => {
        const raw = box.value.trim();
        let v = toSI(raw);
        if (raw !== "" && Number.isNaN(v)) v = raw; // let the engine name the problem
        if (typeof v === "number" && Number.isFinite(v)) slider.value = v * scale;
        change(spec.path, v);
      });
      root.append(el("div", { class: "ctl-row" }, slider, box, unit));
    } else if (spec.kind === "choice") {
      const sel = el("select", { id, "data-testid": spec.path });
      // a null option (a field whose null means "as another field") is the empty value
      for (const o of spec.options) sel.append(el("option", { value: o ?? "", text: o ?? spec.null_text }));
      sel.addEventListener("change", () => change(spec.path, sel.value === "" ? null : sel.value));
      set = (v) => { sel.value = v ?? ""; };
      root.append(el("div", { class: "ctl-row choice" }, sel));
    } else if (spec.kind === "bool") {
      const cb = el("input", { type: "checkbox", id, "data-testid": spec.path });
      cb.addEventListener("change", () => change(spec.path, cb.checked));
      set = (v) => { cb.checked = !!v; };
      top.prepend(cb);
    } else if (spec.kind === "sdot0") {
      const sel = el("select", { id, "data-testid": spec.path });
      for (const o of spec.options) sel.append(el("option", { value: o, text: o === "number" ? "a value…" : o + " feasible" }));
      const box = el("input", { type: "number", step: spec.step, min: spec.min, "data-testid": spec.path + ".value", "aria-label": "ṡ0 value" });
      const unit = el("span", { class: "unit", text: spec.unit });
      const send = () => {
        if (sel.value !== "number") { box.disabled = true; change(spec.path, sel.value); return; }
        box.disabled = false;
        if (box.value === "") {
          const iv = S.data?.summary?.sdot0_interval;
          box.value = iv ? fmt((iv[0] + iv[1]) / 2, 5) : "1";
        }
        const x = Number(box.value);
        change(spec.path, Number.isFinite(x) ? x : box.value);
      };
      sel.addEventListener("change", send);
      box.addEventListener("change", send);
      set = (v) => {
        if (typeof v === "number") { sel.value = "number"; box.disabled = false; box.value = fmt(v, 6); }
        else { sel.value = v; box.disabled = true; }
      };
      root.append(el("div", { class: "ctl-row sdot0" }, sel, box, unit));
    }
    root.append(err);
    S.controls.set(spec.path, { spec, root, set, err });
    return root;
  }

  const markChanged = (path, c) =>
    c.root.classList.toggle("changed", JSON.stringify(getPath(S.config.defaults, path)) !== JSON.stringify(getPath(S.values, path)));

  function setAllControls() {
    for (const [path, c] of S.controls) {
      c.set(getPath(S.values, path));
      markChanged(path, c);
    }
    applyWhen(null);
  }

  // A control with `when` (app/views/controls.py) is shown only while the field it depends on
  // holds one of its values (a joint's fields for its kind). When that field changes, a field
  // that no longer applies takes its `off` value (what the engine requires of it) and one that
  // applies again starts from `on` (when given).
  function applyWhen(changed) {
    for (const [path, c] of S.controls) {
      const w = c.spec.when;
      if (!w) continue;
      const on = w.values.includes(getPath(S.values, w.path));
      c.root.hidden = !on;
      if (changed !== w.path) continue;
      const v = getPath(S.values, path);
      const next = !on ? w.off : (w.on !== null && (v === null || v === undefined) ? w.on : v);
      if (JSON.stringify(next) === JSON.stringify(v)) continue;
      setPath(S.values, path, next);
      c.set(next);
      markChanged(path, c);
    }
  }

  function change(path, value, drag = false) {
    setPath(S.values, path, value);
    S.lastChanged = path;
    const c = S.controls.get(path);
    if (c) markChanged(path, c);
    applyWhen(path);
    choosePreset("");
    scheduleRequest(drag);
  }

  // One field set from outside the controls (static/fixes.js applies a fix), SI units.
  S.apply = (path, value) => { S.controls.get(path)?.set(value); change(path, value); };

  // A discrete change (a typed value, a choice, a preset) aborts the request in flight and
  // sends at once. While a slider is dragged, the request in flight is let finish (its answer
  // is newer than what is on screen) and only the latest value is sent after it: the values
  // in between are never sent, and the page keeps updating during the drag.
  function scheduleRequest(drag = false) {
    if (drag && S.controller) { S.dirty = true; return; }
    requestAnalysis();
  }

  // ------------------------------------------------------------------ requests

  function setBusy(on) {
    clearTimeout(S.busyTimer);
    if (on) S.busyTimer = setTimeout(() => { $("#busy").hidden = false; }, BUSY_DELAY_MS);
    else $("#busy").hidden = true;
  }

  async function requestAnalysis() {
    S.dirty = false;
    const seq = ++S.seq;
    if (S.controller) S.controller.abort(); // the older answer would be stale: drop it
    const ctrl = new AbortController();
    S.controller = ctrl;
    setBusy(true);
    const mark = { seq, t0: performance.now(), wall0: performance.timeOrigin + performance.now(), path: S.lastChanged, wall_all_painted: null };
    let ans;
    try {
      ans = await ask({ scenario: S.values, seq }, ctrl.signal, mark);
    } catch (e) {
      if (e.name === "AbortError") return;
      if (seq === S.seq) {
        S.controller = null;
        setBusy(false);
        banner(`Cannot reach the server: ${e.message}`);
        if (S.dirty) requestAnalysis();
      }
      return;
    }
    if (seq !== S.seq) return; // a newer request is on its way: this answer is stale
    S.controller = null;
    if (S.dirty) requestAnalysis(); // the drag moved on: ask for its latest value now
    if (ans.status === 409) return;
    if (ans.status !== 200) {
      setBusy(false); // the last good result stays on screen
      let detail = ans.data?.detail ?? [{ loc: [], msg: String(ans.data) }];
      if (!Array.isArray(detail)) detail = [{ loc: [], msg: String(detail) }];
      showErrors(detail, ans.status);
      S.errors += 1;
      return;
    }
    const data = ans.data;
    mark.server = data.timing;
    mark.bytes = ans.bytes;
    mark.rev = data.rev;
    clearErrors();
    setBusy(false);
    S.pending = { data, seq, mark };
    if (!S.rendering) drawLoop();
  }

  // One request, answered {status, data (the parsed JSON body), bytes}: over the page's
  // websocket while it is open (a few milliseconds less per change than a fetch), else as a
  // POST. An abort drops the answer (the server skips work a newer request overtook).
  function ask(body, signal, mark) {
    const ws = S.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN) return post(body, signal, mark);
    return new Promise((resolve, reject) => {
      const seq = body.seq;
      S.waiting.set(seq, { resolve, reject, mark });
      signal.addEventListener("abort", () => {
        S.waiting.delete(seq);
        reject(new DOMException("aborted", "AbortError"));
      });
      ws.send(JSON.stringify({ type: "scenario", max_points: S.config.max_points, parts: partsNear(), scene: S.sceneNear, ...body }));
    });
  }

  async function post(body, signal, mark) {
    const res = await fetch(`/api/v1/ui/session/${S.sid}/scenario?max_points=${S.config.max_points}`, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify(body),
      signal,
    });
    const text = await res.text();
    mark.t_body = performance.now();
    let data;
    try { data = JSON.parse(text); } catch { data = { detail: [{ loc: [], msg: text }] }; }
    mark.t_parsed = performance.now();
    return { status: res.status, data, bytes: text.length };
  }

  // Draws the newest answer; an answer that arrives while one is being drawn waits, and only
  // the newest of those is drawn next (latest wins, intermediate ones are skipped).
  async function drawLoop() {
    S.rendering = true;
    try {
      while (S.pending) {
        const { data, seq, mark } = S.pending;
        S.pending = null;
        mark.t_draw = performance.now();
        if (!(await render(data, mark))) continue; // overtaken: the newer answer is drawn instead
        mark.t_rendered = performance.now();
        mark.t_visible = S.renderTimes.visible;
        mark.panels = S.renderTimes;
        mark.wall_rendered = performance.timeOrigin + mark.t_rendered;
        // Every panel on screen: after the next frame's style, layout and paint (a task queued
        // in its rAF); wall_painted is when the panels in view were (render).
        nextPaint().then(() => {
          mark.wall_all_painted = performance.timeOrigin + performance.now();
          mark.wall_painted ??= mark.wall_all_painted;
        });
        S.timings.push(mark);
        if (S.timings.length > 500) S.timings.shift();
        S.shownSeq = seq;
      }
    } finally {
      S.rendering = false;
    }
    if (S.missing.size) {
      requestParts(partsNear()); // what came near the view meanwhile
      scheduleParts();
    }
  }

  // ------------------------------------------------------------------ parts on demand

  // Issue 33: a scenario request over the socket names the parts (the panels, the drive
  // plane shown) near the view; its answer carries those, and the page asks for the others
  // ({"type": "parts"}) when they come near the view or once the page has been settled for
  // PARTS_IDLE_MS. While a slider moves, the panels out of view cost no server, socket or
  // drawing time; when it stops, every panel is drawn (S.idle() waits for that). The answer
  // over a POST (no socket) carries every part.
  const PARTS_IDLE_MS = 150;
  const NEAR = 0.5; // of the viewport's height, above and below it
  const PLANE = "torque_speed."; // + an actuator: its torque-speed plane (drives.js)
  // the plane drives.js shows (S.planeActuator: its actuator) as a part's name
  S.planePart = () => (S.planeActuator ? PLANE + S.planeActuator() : null);
  const lazyParts = () => [...PANELS.map((p) => p.id), ...(S.planeActuator ? [S.planePart()] : [])];
  const has = (data, id) => !id.startsWith(PLANE) ? !!data.panels[id] : !data.sizing || !!data.torque_speed?.[id.slice(PLANE.length)];

  // The parts near the view as the observers last reported them (nearObserver below, drives.js
  // for its plane, which counts only in view): reading the panels' boxes at each request forced
  // a layout of the whole page before the request went out (issue 33).
  const near = new Set();
  function partsNear() {
    const ids = PANELS.map((p) => p.id).filter((id) => near.has(id));
    if (S.planeActuator && S.planeInView?.()) ids.push(S.planePart());
    return ids;
  }
  S.partsNear = partsNear; // for tests: the observers report a scroll at the next frame

  function requestParts(ids) {
    const ws = S.ws, data = S.data;
    if (!data) return;
    const want = ids.filter((id) => !has(data, id) && !S.asked.has(id));
    if (!want.length || !ws || ws.readyState !== WebSocket.OPEN) return;
    for (const id of want) { S.asked.add(id); S.missing.add(id); }
    S.partsInFlight += 1;
    ws.send(JSON.stringify({ type: "parts", rev: data.rev, parts: want }));
  }
  S.requestParts = requestParts; // drives.js: its plane when it is to be drawn

  let partsTimer = null;
  function scheduleParts() {
    clearTimeout(partsTimer);
    partsTimer = setTimeout(() => {
      if (!S.missing.size) return;
      if (!S.settled()) { scheduleParts(); return; }
      requestParts([...S.missing]);
    }, PARTS_IDLE_MS);
  }

  // Every part of the shown revision (a download of every figure waits for them, at most
  // PARTS_WAIT_MS: without the socket they never come, and the figures drawn are downloaded).
  const PARTS_WAIT_MS = 10000;
  function allParts() {
    requestParts([...S.missing]);
    const until = performance.now() + PARTS_WAIT_MS;
    return new Promise((resolve) => {
      const check = () => (!S.missing.size && !S.partsDrawing) || performance.now() > until ? resolve() : setTimeout(check, 20);
      check();
    });
  }

  const nearObserver = new IntersectionObserver((entries) => {
    const ids = [];
    for (const e of entries) {
      const id = e.target.id.slice(5); // plot-<panel>
      if (e.isIntersecting) { near.add(id); ids.push(id); } else near.delete(id);
    }
    if (ids.length) requestParts(ids);
  }, { rootMargin: `${NEAR * 100}% 0px` });

  // The parts of the shown revision asked for: kept in S.data and drawn (a 409: a newer
  // revision is on its way, whose answer asks again).
  async function receiveParts(m) {
    S.partsInFlight = Math.max(0, S.partsInFlight - 1);
    if (m.status !== 200) {
      if (m.status !== 409) console.error("parts request refused", m.body);
      return;
    }
    const data = S.data;
    if (!data || m.rev !== data.rev) return;
    const got = m.parts; // the names asked: a plane the result has not is not sent
    Object.assign(data.panels, m.body.panels);
    Object.assign((data.digests ??= {}), m.body.digests);
    if (m.body.torque_speed) data.torque_speed = { ...data.torque_speed, ...m.body.torque_speed };
    for (const id of got) { S.missing.delete(id); S.asked.delete(id); }
    S.partsDrawing += 1;
    try {
      while (S.rendering) await nextPaint(); // the render in progress ends first
      if (S.data !== data) return;
      await Promise.all(got.filter((id) => data.panels[id]).map((id) => {
        const st = panelOf(id);
        const digest = data.digests[id];
        if (digest === st.digest) { S.panelModes[id] = "same"; return null; }
        return drawPanel(id, data.panels[id]).then(() => { st.digest = digest; });
      }));
      if (PANELS.some((p) => S.panelBehind(p.id))) scheduleCatchUp();
      drawCursors();
      window.dispatchEvent(new CustomEvent("exo:parts", { detail: { rev: data.rev, parts: got } })); // drives.js, verify.js
    } finally {
      S.partsDrawing -= 1;
    }
  }

  // The control an error's loc names: ["body", group, field] or, for one element of a list
  // field, ["body", group, field, index] (the leading "body" is the request body).
  function controlForLoc(loc) {
    const parts = (loc || []).map(String);
    for (let len = 3; len >= 2; len--) {
      for (let i = parts.length - len; i >= 0; i--) {
        const path = parts.slice(i, i + len).join(".");
        if (S.controls.has(path)) return path;
      }
    }
    return null;
  }

  function clearErrors() {
    for (const c of S.controls.values()) { c.err.textContent = ""; c.root.classList.remove("invalid"); }
    banner(null);
  }

  function showErrors(detail, status) {
    clearErrors();
    const loose = [];
    for (const d of detail) {
      const path = controlForLoc(d.loc) || S.lastChanged;
      const c = path && S.controls.get(path);
      if (c) {
        c.err.textContent = (c.err.textContent ? c.err.textContent + "; " : "") + d.msg;
        c.root.classList.add("invalid");
        const det = c.root.closest("details");
        if (det) det.open = true;
      } else loose.push(d.msg);
    }
    $("#status").textContent = "invalid input — showing the last valid result";
    if (loose.length) banner(`Error ${status}: ${loose.join("; ")}`);
  }

  function banner(text) {
    const b = $("#banner");
    b.hidden = !text;
    b.textContent = text || "";
  }

  // ------------------------------------------------------------------ rendering

  const PLOT_CONFIG = {
    responsive: false, // widths are set here (layout.width): Plotly need not measure the page
    displaylogo: false,
    modeBarButtonsToRemove: ["select2d", "lasso2d", "autoScale2d", "toggleSpikelines"],
    toImageButtonOptions: { format: "png", scale: 2 },
  };

  function buildPanels() {
    const root = $("#panels");
    root.innerHTML = "";
    for (const p of PANELS) {
      const tools = el("div", { class: "panel-tools" });
      if ((p.tools || []).includes("bounds")) {
        const cb = el("input", { type: "checkbox", "data-testid": "show-bounds" });
        cb.addEventListener("change", () => {
          S.showBounds = cb.checked;
          if (S.data) drawPanel("fig7", S.data.panels.fig7);
        });
        tools.append(el("label", {}, cb, "show actuator bounds"));
      }
      tools.append(el("span", { class: "tools-label", text: "download" }));
      tools.append(el("button", { type: "button", text: "PNG", "data-png": p.id, onclick: () => allParts().then(() => downloadFigure(p.id, "png")) }));
      tools.append(el("button", { type: "button", text: "SVG", "data-svg": p.id, onclick: () => allParts().then(() => downloadFigure(p.id, "svg")) }));
      const plot = el("div", { class: "plot", id: "plot-" + p.id, "data-testid": "panel-" + p.id });
      for (const type of ["pointerenter", "pointermove"]) plot.addEventListener(type, () => catchUp(p.id), { passive: true });
      const layer = el("div", { class: "cursor-layer" });
      plot.append(layer);
      const card = el("div", { class: "card panel", "data-panel": p.id }, plot, tools);
      card.style.gridArea = p.id;
      root.append(card);
      nearObserver.observe(plot);
    }
  }

  // A panel is drawn in one of three ways. Its first draw, and any change of its structure (the
  // traces and their styles, the layout apart from axis ranges and annotation texts), is a
  // Plotly.react with axis ranges chosen here. Otherwise only numbers changed (the usual case
  // while a slider moves): while every axis keeps its range the page moves the drawn lines,
  // fills, markers and labels itself (mode "paths", static/paths.js), or, where it cannot,
  // Plotly.animate redraws the traces with neither a transition nor a redraw of axes, legends
  // and titles (mode "fast"; the full redraw costs several times more). An axis keeps its range
  // while the new data fit it well: inside it and spanning at least RANGE_KEEP of it; the axes
  // that no longer fit get new ranges with the data (mode "range": their ticks are redrawn
  // too). A changed annotation text is written by the page where it can (paths.js, note), else
  // relaid out on its own. A range the user zoomed or panned to is never replaced (a
  // double-click gives it back).
  const AXIS_RE = /^[xy]axis\d*$/;
  const RANGE_PAD = 0.05;  // of the data span on each side of a padded axis
  const GROW_PAD = 0.25;   // more, on a side the data outgrew
  const RANGE_KEEP = 0.45;
  const panelState = new Map(); // id -> its state (panelOf)
  S.panelModes = {};           // id -> "full" | "range" | "fast" | "paths" | "same" (unchanged, not redrawn)
  S.panelRefusals = {};        // id -> why paths.js left the panel's last data-only update to Plotly
  S.panelRanged = {};          // id -> the axes its last "range" update gave new ranges
  S.panelZoomed = (id) => !!panelState.get(id)?.userZoom;

  const axisName = (ref, kind) => kind + "axis" + (ref && ref.length > 1 ? ref.slice(1) : "");

  function structureKey(spec) {
    const data = spec.data.map(({ x, y, text, ...rest }) => rest);
    const layout = {};
    for (const [k, v] of Object.entries(spec.layout)) {
      if (k === "meta" || k === "width") continue;
      if (AXIS_RE.test(k)) { const { range, autorange, ...rest } = v; layout[k] = rest; }
      else if (k === "annotations") layout[k] = v.map(({ text, ...rest }) => rest);
      else layout[k] = v;
    }
    return JSON.stringify([data, layout]);
  }

  // The data extent of every axis: finite values of the shown traces; 0 included on a
  // "tozero" axis; a range the server set is taken as is; matched axes share one extent.
  function extents(spec) {
    const ext = {};
    const grow = (name, vals) => {
      let lo = Infinity, hi = -Infinity;
      for (const v of vals || []) {
        if (v === null) continue;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
      if (!(lo <= hi)) return;
      const e = (ext[name] ??= [lo, hi]);
      if (lo < e[0]) e[0] = lo;
      if (hi > e[1]) e[1] = hi;
    };
    for (const tr of spec.data) {
      if (tr.visible === false || tr.visible === "legendonly") continue;
      grow(axisName(tr.xaxis, "x"), tr.x);
      grow(axisName(tr.yaxis, "y"), tr.y);
    }
    const lay = spec.layout;
    for (const name of Object.keys(ext)) {
      const ax = lay[name] || {};
      if (Array.isArray(ax.range)) ext[name] = ax.range.slice();
      else if (ax.rangemode === "tozero") ext[name] = [Math.min(ext[name][0], 0), Math.max(ext[name][1], 0)];
    }
    for (const [name, ax] of Object.entries(lay)) {
      if (!AXIS_RE.test(name) || !ax.matches) continue;
      const other = axisName(ax.matches, name[0]);
      if (ext[name] && ext[other]) {
        const u = [Math.min(ext[name][0], ext[other][0]), Math.max(ext[name][1], ext[other][1])];
        ext[name] = u; ext[other] = u.slice();
      }
    }
    return ext;
  }

  function niceStep(x) {
    const p = 10 ** Math.floor(Math.log10(x));
    const f = x / p;
    return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10) * p;
  }

  // A range around [lo, hi], padded (unless the axis is "tight", e.g. time) and rounded out to a
  // tenth of a nice tick step, so that small changes of the data still fit it. A side the data
  // outgrew since `prev` gets GROW_PAD more room: data that moved one way tends to go on.
  function niceRange([lo, hi], tight, tozero, prev) {
    let span = hi - lo;
    if (!(span > 0)) { const m = Math.abs(hi) || 1; lo -= 0.05 * m; hi += 0.05 * m; span = hi - lo; }
    const pad = tight ? 0 : RANGE_PAD * span;
    const grow = (out) => (out ? GROW_PAD * span : 0);
    const step = niceStep(span / 10);
    let a = Math.floor((lo - pad - grow(prev && lo < Math.min(...prev))) / step + 1e-9) * step;
    let b = Math.ceil((hi + pad + grow(prev && hi > Math.max(...prev))) / step - 1e-9) * step;
    if (tozero && lo >= 0) a = Math.max(a, 0);
    if (tozero && hi <= 0) b = Math.min(b, 0);
    return [a, b];
  }

  function constrained(lay, name) {
    if (lay[name]?.scaleanchor) return true;
    const ref = name[0] + name.slice(5);
    return Object.entries(lay).some(([k, ax]) => AXIS_RE.test(k) && ax.scaleanchor === ref);
  }

  // The axes whose range on screen the new extents no longer fit (the others keep theirs).
  function misfits(st, ext, lay) {
    return Object.entries(ext).filter(([name, e]) => {
      const r = st.ranges[name];
      if (!r) return true;
      const lo = Math.min(r[0], r[1]), hi = Math.max(r[0], r[1]);
      return e[0] < lo || e[1] > hi || (!constrained(lay, name) && e[1] - e[0] < RANGE_KEEP * (hi - lo));
    }).map(([name]) => name);
  }

  function panelOf(id) {
    let st = panelState.get(id);
    if (st) return st;
    // key: structure drawn; ranges: on screen; ours: the page's choice; n: the spec's traces
    // (later ones are the page's overlays, verify.js); behind: Plotly's state lags what
    // paths.js drew; syncing: its catch-up; relaying: the page's own relayout in progress.
    st = { key: null, ranges: {}, ours: {}, userZoom: false, width: 0, digest: null, n: 0, behind: false, syncing: null, relaying: false };
    panelState.set(id, st);
    return st;
  }

  function watchZoom(gd, st) {
    // A relayout that leaves other ranges than ours on screen is the user's zoom or pan; one
    // back to ours (Plotly's double-click reset) ends it.
    const differs = (a, b) => a.some((v, i) => Math.abs(v - b[i]) > 1e-9 * (Math.abs(b[i]) + 1));
    gd.on("plotly_relayout", () => {
      if (st.relaying) return; // the page's own new ranges (drawPanel)
      const now = window.exoPaths.ranges(gd);
      st.userZoom = Object.entries(st.ours).some(([k, r]) => now[k] && differs(now[k], r));
      st.ranges = now;
      requestAnimationFrame(drawCursors);
    });
  }

  // Draws panel `id` from `spec` (Plotly JSON from the server); resolves when it is on screen.
  function drawPanel(id, spec) {
    const gd = document.getElementById("plot-" + id);
    if (!spec || !gd) return Promise.resolve();
    if (S.transform) spec = S.transform(id, spec); // e.g. body-mass-normalised units (workflow.js)
    const st = panelOf(id);
    const lay = spec.layout;
    S.cursors[id] = lay.meta?.cursor || [];
    if (id === "fig7") {
      for (const tr of spec.data) if (tr.legendgroup === "tb" || tr.legendgroup === "fb") tr.visible = S.showBounds ? true : "legendonly";
    }
    const key = structureKey(spec);
    const ext = extents(spec);
    if (key !== st.key) return fullDraw(gd, id, spec, st, key, ext);
    const data = numbers(spec.data);
    st.n = data.length;
    const notes = () => relabel(gd, lay.annotations || []);
    const outgrown = st.userZoom ? [] : misfits(st, ext, lay);
    let ranges = null;
    if (outgrown.length) { // the outgrown axes get new ranges: their ticks are redrawn
      const fresh = chooseRanges(spec, st, ext);
      ranges = {};
      for (const k of outgrown) { st.ours[k] = fresh[k]; ranges[k + ".range"] = fresh[k]; }
      S.panelRanged[id] = outgrown;
    }
    const own = () => { // paths.js: the page moves the drawn SVG itself
      if (!OWN_PATHS || st.syncing) { S.panelRefusals[id] = OWN_PATHS ? "catching up" : "?paths=0"; return false; }
      if (!window.exoPaths.move(gd, data)) { S.panelRefusals[id] = window.exoPaths.why(); return false; }
      delete S.panelRefusals[id];
      st.behind = true;
      return true;
    };
    const plotly = () => { // Plotly recomputes and redraws the traces (no transition)
      st.behind = false;
      return redrawData(gd, data);
    };
    if (!ranges) {
      if (own()) { S.panelModes[id] = "paths"; return Promise.resolve(notes()); }
      S.panelModes[id] = "fast";
      return plotly().then(notes).catch(() => fullDraw(gd, id, spec, st, key, ext));
    }
    // New ranges: Plotly relays the outgrown axes out (ticks, grid; it redraws the traces from
    // its own, possibly older numbers), then, before the browser paints (Plotly draws
    // synchronously here), the page moves the traces to the new numbers, or Plotly does.
    S.panelModes[id] = "range";
    st.relaying = true; // not the user's zoom (watchZoom)
    return Plotly.relayout(gd, ranges)
      .then(() => {
        st.relaying = false;
        st.ranges = window.exoPaths.ranges(gd); // what Plotly made of them (e.g. an equal-aspect pair)
        for (const k of Object.keys(st.ours)) st.ours[k] = st.ranges[k];
        return own() ? notes() : plotly().then(notes);
      })
      .catch(() => { st.relaying = false; return fullDraw(gd, id, spec, st, key, ext); });
  }

  const OWN_PATHS = new URLSearchParams(location.search).get("paths") !== "0"; // ?paths=0: always Plotly

  // No transition, no redraw of axes, legends and titles: the traces are recomputed and drawn.
  const DATA_ONLY = { transition: { duration: 0 }, frame: { duration: 0, redraw: false }, mode: "immediate" };
  const redrawData = (gd, data) => Plotly.animate(gd, { data, traces: data.map((_, i) => i) }, DATA_ONLY);
  S.redrawData = redrawData; // drives.js
  // The numbers of traces: what changes between scenarios of the same structure.
  const numbers = (traces) => traces.map((tr) => (tr.text ? { x: tr.x, y: tr.y, text: tr.text } : { x: tr.x, y: tr.y }));

  // A panel the page drew into itself (paths.js) shows the new numbers, but Plotly's own state
  // behind it (what its hover labels read) still holds the previous ones: Plotly redraws it
  // (same numbers, nothing visible changes) when the pointer enters or moves over the panel,
  // i.e. before a hover, zoom or legend click (a hover label can lag one pointer move), before a
  // relayout to a new width, and once the page has been idle for S.catchUpMs.
  S.catchUpMs = 1500;
  function catchUp(id) {
    const st = panelOf(id);
    if (!st.behind) return st.syncing || Promise.resolve();
    const gd = document.getElementById("plot-" + id);
    const data = numbers(gd.data.slice(0, st.n));
    st.behind = false;
    st.syncing = redrawData(gd, data)
      .catch(() => {}).then(() => { st.syncing = null; });
    return st.syncing;
  }

  S.catchUp = catchUp; // for tests
  S.panelBehind = (id) => !!panelState.get(id)?.behind;

  let catchUpTimer = null;
  function scheduleCatchUp() {
    clearTimeout(catchUpTimer);
    catchUpTimer = setTimeout(async () => {
      for (const p of PANELS) {
        if (!S.idle()) { scheduleCatchUp(); return; }
        await catchUp(p.id);
      }
    }, S.catchUpMs);
  }

  // Annotation texts carry numbers (e.g. why stage 2 is infeasible). The page writes a changed
  // one itself where it can (paths.js, note); the others are relaid out on their own (Plotly
  // recomputes the figure and redraws the annotations), not the whole panel redrawn.
  function relabel(gd, notes) {
    const now = gd.layout.annotations || [];
    const edits = {};
    notes.forEach((a, i) => {
      if (!now[i] || now[i].text === a.text) return;
      if (!(OWN_PATHS && window.exoPaths.note(gd, i, a.text))) edits[`annotations[${i}].text`] = a.text;
    });
    return Object.keys(edits).length ? Plotly.relayout(gd, edits) : undefined;
  }

  // The ranges the page gives a panel's axes: nice ranges around the data (growth-aware), or
  // the user's while zoomed.
  function chooseRanges(spec, st, ext) {
    const lay = spec.layout;
    const tight = new Set(lay.meta?.tight || []);
    const out = {};
    for (const [name, e] of Object.entries(ext)) {
      out[name] = st.userZoom && st.ranges[name] ? st.ranges[name]
        : niceRange(e, tight.has(name), lay[name]?.rangemode === "tozero", st.ranges[name]);
    }
    return out;
  }

  function fullDraw(gd, id, spec, st, key, ext) {
    S.panelModes[id] = "full";
    st.behind = false;
    const lay = spec.layout;
    st.ours = chooseRanges(spec, st, ext);
    for (const [name, r] of Object.entries(st.ours)) Object.assign((lay[name] ??= {}), { range: r, autorange: false });
    lay.width = st.width || undefined;
    lay.autosize = !st.width;
    const first = st.key === null;
    return Plotly.react(gd, spec.data, lay, PLOT_CONFIG).then(() => {
      st.key = key;
      st.ranges = window.exoPaths.ranges(gd);
      if (!st.userZoom) for (const k of Object.keys(st.ours)) st.ours[k] = st.ranges[k];
      if (first) watchZoom(gd, st);
    });
  }

  // The plot widths come from a ResizeObserver (no layout pass of ours per render); a drawn
  // panel whose width changed is relaid out to it.
  const resizer = new ResizeObserver((entries) => {
    for (const e of entries) {
      const gd = e.target;
      const st = panelOf(gd.id.slice(5));
      const w = Math.round(e.contentRect.width);
      if (!w || w === st.width) continue;
      st.width = w;
      if (st.key !== null) catchUp(gd.id.slice(5)).then(() => Plotly.relayout(gd, { width: w }));
    }
    requestAnimationFrame(drawCursors);
  });

  // After the next frame's style, layout and paint (a task queued in its rAF).
  const nextPaint = () => new Promise((r) => requestAnimationFrame(() => setTimeout(r)));

  async function render(data, mark) {
    // Nearest to the viewport first, so what the user looks at is drawn first; measured before
    // the DOM changes below (reading positions after them would force a layout pass).
    const order = panelOrder();
    S.data = data;
    S.missing = new Set(lazyParts().filter((id) => !has(data, id)));
    S.asked.clear();
    renderVerdicts(data.verdicts);
    renderTables(data);
    const tl = data.timeline;
    S.timeline = tl;
    const scrub = $("#scrub");
    scrub.min = tl.start; scrub.max = tl.end;
    if (S.t < tl.start || S.t > tl.end) S.t = tl.start;
    scrub.value = S.t;
    S.tLocal = stepAt(S.t, tl).local;
    const times = { visible: null };
    const drawn = [];
    let slice = performance.now();
    for (const { p, d } of order) {
      if (d > 0 && times.visible === null) {
        times.visible = performance.now();
        // The panels in view go to screen first; those out of view are drawn after that
        // paint (a relayout of the phase plane's axis costs 10-20x its path update, and
        // under whole_body its range changes at most slider steps, issue 33), before the
        // answer counts as shown (S.shownSeq, idle()).
        await Promise.all(drawn);
        await nextPaint();
        if (mark) mark.wall_painted = performance.timeOrigin + performance.now();
        slice = performance.now();
        if (S.pending) return false;
      }
      // Yield to the browser whenever a time slice is used up (full redraws take tens of ms
      // each, the page's own path updates about one): it paints what is on screen, handles
      // input (a drag goes on) and lets a newer answer arrive; when one has, the panels not
      // drawn yet are left for it (latest wins: stale data is not drawn once newer data is
      // here). Without a full redraw everything goes to screen in one frame.
      if (performance.now() - slice > RENDER_SLICE_MS) {
        await new Promise((r) => setTimeout(r, 0));
        slice = performance.now();
        if (S.pending) { await Promise.all(drawn); return false; }
      }
      const st = panelOf(p.id);
      if (S.missing.has(p.id)) continue; // not sent: asked for when near the view or idle
      const digest = data.digests?.[p.id];
      if (digest && digest === st.digest) { S.panelModes[p.id] = "same"; times[p.id] = 0; continue; }
      const t0 = performance.now();
      drawn.push(drawPanel(p.id, data.panels[p.id]).then(() => { st.digest = digest; }));
      times[p.id] = performance.now() - t0; // the synchronous part of the draw
    }
    await Promise.all(drawn);
    if (PANELS.some((p) => S.panelBehind(p.id))) scheduleCatchUp();
    drawCursors();
    const s = data.summary;
    $("#status").textContent = `scenario #${data.rev} · analysis ${fmt(s.timing_ms?.total, 3)} ms`;
    // the modes of the panels this answer drew (or found unchanged), not those drawn before
    const modes = Object.fromEntries(Object.keys(times).filter((k) => k !== "visible").map((k) => [k, S.panelModes[k]]));
    S.renderTimes = { ...times, visible: times.visible ?? performance.now(), modes };
    window.dispatchEvent(new CustomEvent("exo:rendered", { detail: { rev: data.rev } })); // verify.js
    return true;
  }

  function panelOrder() {
    const vh = window.innerHeight;
    return PANELS.map((p) => {
      const r = document.getElementById("plot-" + p.id).getBoundingClientRect();
      return { p, d: r.bottom < 0 ? -r.bottom : r.top > vh ? r.top - vh : 0 };
    }).sort((a, b) => a.d - b.d);
  }

  function renderVerdicts(items) {
    const root = $("#verdicts");
    const key = JSON.stringify(items);
    if (root.dataset.key === key) return; // unchanged: no DOM work
    root.dataset.key = key;
    root.querySelectorAll(".verdict:not(.mujoco)").forEach((n) => n.remove());
    for (const v of items) {
      const cls = v.ok === true ? "ok" : v.ok === false ? "bad" : "na";
      const mark = v.ok === true ? "✓" : v.ok === false ? "✗" : "–";
      // The plain reason first; the technical sentence (numbers, symbols) behind a toggle.
      const detail = v.detail ? [el("details", { class: "v-detail", "data-testid": "verdict-detail-" + v.id },
        el("summary", { text: "details" }), el("div", { text: v.detail }))] : [];
      root.append(el("div", { class: "verdict " + cls, "data-verdict": v.id, "data-ok": String(v.ok) },
        el("div", { class: "v-title" }, el("span", { class: "badge", text: mark }), v.title),
        el("div", { class: "v-reason", text: v.reason }), ...detail));
    }
  }

  function renderTables(data) {
    const pt = $("#paper-table tbody");
    const key = JSON.stringify([data.paper, data.mobility]);
    if (pt.dataset.key === key) return;
    pt.dataset.key = key;
    pt.innerHTML = "";
    for (const r of data.paper) {
      const m = r.match === true ? el("span", { class: "match-yes", text: "✓" }) : r.match === false ? el("span", { class: "match-no", text: "≠" }) : "";
      const why = r.why ? el("div", { class: "match-why", text: r.why }) : "";
      pt.append(el("tr", {}, el("td", { text: r.quantity }, why), el("td", { class: "num", text: r.paper }), el("td", { class: "num", text: r.ours }), el("td", { title: r.why || "" }, m)));
    }
    const mt = $("#mobility-table tbody");
    mt.innerHTML = "";
    for (const r of data.mobility) {
      mt.append(el("tr", {}, ...["stage", "n", "p", "dof", "actuated", "class"].map((k) => el("td", { class: "num", text: String(r[k]) }))));
    }
  }

  // ------------------------------------------------------------------ cursors

  function interp(ts, vs, t) {
    const n = ts.length;
    if (!n || t < ts[0] || t > ts[n - 1]) return null;
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
    const h = ts[hi] - ts[lo];
    const a = h > 0 ? (t - ts[lo]) / h : 0;
    const v0 = vs[lo], v1 = vs[hi];
    if (v0 === null || v1 === null) return null;
    return v0 + a * (v1 - v0);
  }

  function drawCursors() {
    for (const p of PANELS) {
      const gd = document.getElementById("plot-" + p.id);
      const layer = gd && gd.querySelector(".cursor-layer");
      if (!gd || !layer || !window.exoPaths.drawn(gd)) continue;
      const cur = S.cursors[p.id] || [];
      while (layer.children.length < cur.length) layer.append(el("div"));
      while (layer.children.length > cur.length) layer.lastChild.remove();
      cur.forEach((c, k) => {
        const node = layer.children[k];
        const f = window.exoPaths.frame(gd, c.xaxis, c.yaxis);
        if (!f) { node.style.display = "none"; return; }
        let x = null, y = null;
        const t = S.tLocal ?? S.t; // every panel is on the first step's clock
        if (c.kind === "t") x = t;
        else if (c.kind === "line") x = interp(c.t, c.v, t);
        else if (c.kind === "point") { x = interp(c.t, c.x, t); y = interp(c.t, c.y, t); }
        const r = f.xRange;
        const inside = x !== null && x >= Math.min(r[0], r[1]) && x <= Math.max(r[0], r[1]);
        if (!inside || (c.kind === "point" && y === null)) { node.style.display = "none"; return; }
        const px = f.x(x);
        node.style.display = "";
        if (c.kind === "point") {
          node.className = "dot";
          node.style.left = px + "px";
          node.style.top = f.y(y) + "px";
        } else {
          node.className = "vline";
          node.style.left = px + "px";
          node.style.top = f.top + "px";
          node.style.height = f.height + "px";
        }
      });
    }
  }

  // ------------------------------------------------------------------ playback

  // The step playing at the playback time t and t on the first step's clock, the one every
  // panel is drawn on: the page and the scene play the whole cycle's step tl.steps times, the
  // legs swapping roles (app.services.PLAYBACK_STEPS).
  function stepAt(t, tl) {
    if (!(tl.steps > 1) || !(tl.step_time > 0)) return { k: 0, local: t };
    const k = Math.min(Math.floor((t - tl.start) / tl.step_time), tl.steps - 1);
    return { k, local: t - k * tl.step_time };
  }

  function setTime(t, send = true) {
    const tl = S.timeline;
    S.t = Math.min(Math.max(t, tl.start), tl.end);
    $("#scrub").value = S.t;
    const { k, local } = stepAt(S.t, tl);
    S.tLocal = local;
    const inStage3 = tl.stage3_start != null && local > tl.stage3_start;
    const inStage2 = !inStage3 && local > tl.stage2_start && tl.end > tl.stage2_start;
    const stage = inStage3 ? "stage 3 (feet roll to the next step)"
      : inStage2 ? "stage 2 (crutch swing)" : "stage 1 (leg swing)";
    const step = tl.steps > 1 ? `step ${k + 1} of ${tl.steps} · ` : "";
    $("#clock").textContent = `t = ${S.t.toFixed(3)} s · ${step}${stage}`;
    // A stage-2 trajectory that cannot be carried out (shown at the legs-welded ṡ0, N15).
    $("#scene-warning").hidden = !(inStage2 && tl.stage2_executable === false);
    drawCursors();
    if (send) { sendTime(false); wake(); }
  }

  function sendTime(force) {
    const now = performance.now();
    if (!force && now - S.lastSent < TIME_SEND_MS) return;
    if (S.ws && S.ws.readyState === 1 && S.sentT !== S.t) {
      S.ws.send(JSON.stringify({ t: S.t }));
      S.sentT = S.t;
      S.lastSent = now;
    }
  }

  // The animation loop runs only while playing or while a time is still to be sent (a throttled
  // scrub): an idle page asks the browser for no frames at all.
  function wake() {
    if (S.looping) return;
    S.looping = true;
    S.lastFrame = null;
    requestAnimationFrame(frame);
  }

  function frame(now) {
    if (S.playing) {
      const dt = S.lastFrame === null ? 0 : (now - S.lastFrame) / 1000;
      let t = S.t + dt * S.speed;
      const tl = S.timeline;
      if (t > tl.end) {
        if (S.loop) t = tl.start + ((t - tl.start) % Math.max(tl.end - tl.start, 1e-6));
        else { t = tl.end; setPlaying(false); }
      }
      setTime(t);
    } else if (S.sentT !== S.t) sendTime(true);
    S.lastFrame = now;
    S.looping = S.playing || (S.sentT !== S.t && S.ws?.readyState === 1);
    if (S.looping) requestAnimationFrame(frame);
  }

  function setPlaying(on) {
    S.playing = on;
    const b = $("#play");
    b.textContent = on ? "❚❚ Pause" : "▶ Play";
    b.setAttribute("aria-label", on ? "Pause" : "Play");
    if (on && S.t >= S.timeline.end) setTime(S.timeline.start);
    if (on) wake();
  }

  // ------------------------------------------------------------------ viser pairing

  function connectSocket() {
    const proto = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${proto}://${location.host}/api/v1/ui/session/${S.sid}/ws`);
    S.ws = ws;
    ws.onopen = () => { S.sentT = null; sendTime(true); };
    ws.onmessage = (ev) => {
      const t_body = performance.now();
      const m = JSON.parse(ev.data);
      if (m.type === "answer") {
        const w = S.waiting.get(m.seq);
        if (!w) return; // aborted
        S.waiting.delete(m.seq);
        Object.assign(w.mark, { t_body, t_parsed: performance.now() });
        w.resolve({ status: m.status, data: m.body, bytes: ev.data.length });
      } else if (m.type === "parts") {
        receiveParts(m);
      } else if (m.type === "viewer") {
        S.paired = !!m.connected;
        const pill = $("#scene-state");
        pill.textContent = m.connected ? "3D scene live" : "3D scene disconnected";
        pill.title = S.sceneDpr ? `rendered at ${S.sceneDpr}× resolution; ?sceneDpr=1 for full` : "";
        pill.classList.toggle("ok", !!m.connected);
        if (m.connected) { S.sentT = null; sendTime(true); askScene(); }
      } else if (m.type === "scene") {
        S.sceneRev = m.rev;
        S.sceneTimes[m.rev] = { ms: m.scene_ms, frames_ms: m.frames_ms, sent_wall: m.sent_wall_ms };
        for (const r of Object.keys(S.sceneTimes)) if (r < m.rev - 50) delete S.sceneTimes[r];
      }
    };
    ws.onclose = () => {
      for (const w of S.waiting.values()) w.reject(new Error("the connection closed"));
      S.waiting.clear();
      S.partsInFlight = 0; // asked again after the reconnection's answer
      S.asked.clear();
      if (S.closing) return;
      setTimeout(() => { connectSocket(); if (S.values) requestAnalysis(); }, 1000);
    };
  }

  function startScene() {
    const port = S.config.viser.port;
    const frame = $("#scene");
    if (!port) {
      $("#scene-state").textContent = "3D scene not running (start with `exocrutch serve`)";
      return;
    }
    // On a loopback address, load the scene under the *other* loopback name: a cross-site
    // iframe gets its own renderer process, so its WebGL work and the page's plots run in
    // parallel instead of taking turns on one thread. Any other host is used as is.
    const swap = { "127.0.0.1": "localhost", localhost: "127.0.0.1" };
    const name = new URLSearchParams(location.search).has("sameHostScene") ? location.hostname
      : (swap[location.hostname] ?? location.hostname);
    const host = name.includes(":") ? `[${name}]` : name;
    const wsProto = location.protocol === "https:" ? "wss" : "ws";
    const ws = `${wsProto}://${host}:${port}/session/${S.sid}`;
    const q = new URLSearchParams(location.search);
    const software = softwareWebGL();
    const dpr = Number(q.get("sceneDpr")) || (software ? SOFTWARE_DPR : null);
    const lite = software && q.get("sceneLite") !== "0";
    S.sceneDpr = dpr;
    // The client page comes from this server (/scene/, app.scene.client), its websocket goes
    // to the viser port; without a GPU it is the lite client (scene messages applied on
    // arrival, one frame per update, no multisampling; ?sceneLite=0 for the stock one).
    const origin = `${location.protocol}//${host}${location.port ? ":" + location.port : ""}`;
    frame.src = `${origin}/scene/?websocket=${encodeURIComponent(ws)}&hideViserLogo&${CAMERA}` +
      (lite ? "&lite=1" : "") + (dpr ? `&fixedDpr=${dpr}` : "");
    sceneObserver.observe(frame);
  }

  // The scene follows the scenario only while it is near the view (issue 33): a scenario
  // request says so ("scene": false leaves the scene as it is), and the scene, coming near,
  // asks for the revision shown. In software WebGL a frame of a scene nobody sees cost ~20 ms
  // of the scene's process and ~30 ms of the GPU process, on the cores the plots need.
  S.sceneNear = true; // until the observer reports
  const sceneObserver = new IntersectionObserver(([e]) => {
    S.sceneNear = e.isIntersecting;
    askScene();
  }, { rootMargin: `${NEAR * 100}% 0px` });
  function askScene() {
    if (S.sceneNear && S.data && S.sceneRev !== S.data.rev && S.ws?.readyState === WebSocket.OPEN) {
      S.ws.send(JSON.stringify({ type: "scene" }));
    }
  }

  // Without a GPU (software WebGL) every scene frame is rasterised on the CPU, at a cost that
  // grows with its pixels: the scene then renders at SOFTWARE_DPR (half the resolution, a
  // quarter of the pixels) so it leaves the plots their share of the processor.
  // ?sceneDpr=<x> sets it (e.g. 1 for full).
  const SOFTWARE_DPR = 0.5;
  function softwareWebGL() {
    let renderer = "";
    try {
      const gl = document.createElement("canvas").getContext("webgl");
      if (!gl) return true;
      const info = gl.getExtension("WEBGL_debug_renderer_info");
      renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
      gl.getExtension("WEBGL_lose_context")?.loseContext();
    } catch {
      return false;
    }
    return /swiftshader|llvmpipe|softpipe|software/i.test(renderer);
  }

  // ------------------------------------------------------------------ downloads

  function saveBlob(blob, name) {
    const a = el("a", { href: URL.createObjectURL(blob), download: name });
    document.body.append(a);
    a.click();
    setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }

  const DOWNLOADS = {
    json: { url: "/api/v1/export?format=json", name: "exocrutch-result.json" },
    csv: { url: "/api/v1/export?format=csv", name: "exocrutch-timeseries.zip" },
    mot: { url: "/api/v1/export?format=mot", name: "exocrutch-motion.mot" },
    mot_cycle: { url: "/api/v1/export?format=mot_cycle", name: "exocrutch-cycle.mot" },
    urdf: { url: "/api/v1/model?format=urdf", name: "exocrutch.urdf" },
    mjcf: { url: "/api/v1/model?format=mjcf", name: "exocrutch.xml" },
    osim: { url: "/api/v1/model?format=osim", name: "exocrutch.osim" },
  };

  function filenameFrom(res, fallback) {
    const cd = res.headers.get("Content-Disposition") || "";
    const m = /filename\*?=(?:UTF-8'')?"?([^";]+)"?/i.exec(cd);
    return m ? decodeURIComponent(m[1]) : fallback;
  }

  async function download(kind) {
    if (kind === "png" || kind === "svg") {
      await allParts();
      for (const p of PANELS) await downloadFigure(p.id, kind);
      return;
    }
    const d = DOWNLOADS[kind];
    const body = JSON.stringify(S.values);
    let res = await fetch(d.url, { method: "POST", headers: { "Content-Type": "application/json" }, body });
    if (res.status === 405) {
      const sep = d.url.includes("?") ? "&" : "?";
      res = await fetch(`${d.url}${sep}scenario=${encodeURIComponent(body)}`);
    }
    if (!res.ok) {
      let msg = await res.text();
      try { msg = (JSON.parse(msg).detail || []).map((x) => x.msg).join("; ") || msg; } catch { /* plain text */ }
      banner(`Download failed (${res.status}): ${msg}`);
      return;
    }
    saveBlob(await res.blob(), filenameFrom(res, d.name));
  }

  function downloadFigure(id, format) {
    const gd = document.getElementById("plot-" + id);
    if (!gd || !gd.data) return Promise.resolve();
    const w = Math.max(gd.clientWidth, 800);
    return Plotly.downloadImage(gd, { format, filename: `exocrutch-${id}`, width: w, height: window.exoPaths.height(gd), scale: format === "png" ? 2 : 1 });
  }

  // The preset shown as chosen ("" = custom) and, for a red one, its note (why it is red).
  function choosePreset(name) {
    $("#preset").value = name;
    const note = name ? (S.config.preset_notes || {})[name] : null;
    const box = $("#preset-note");
    box.textContent = note || "";
    box.hidden = !note;
  }

  // Hooks of workflow.js / compare.js: load a whole scenario, redraw every panel.
  S.setValues = (values) => { S.values = clone(values); setAllControls(); choosePreset(""); };
  S.load = (values) => { S.setValues(values); S.lastChanged = null; return requestAnalysis(); };
  S.redraw = () => S.data && Promise.all(PANELS.map((p) => drawPanel(p.id, S.data.panels[p.id])));

  // ------------------------------------------------------------------ start

  async function init() {
    const res = await fetch("/api/v1/ui/config");
    S.config = await res.json();
    S.values = clone(S.config.defaults);
    buildControls();
    setAllControls();
    buildPanels();
    const preset = $("#preset");
    const aliases = S.config.preset_aliases || {};
    const paper = aliases.paper || "paper";
    preset.append(el("option", { value: "", text: "— custom —" }));
    for (const name of Object.keys(S.config.presets)) {
      if (!(name in aliases)) preset.append(el("option", { value: name, text: name }));
    }
    choosePreset(paper);
    preset.addEventListener("change", () => {
      if (!preset.value) return choosePreset("");
      const name = preset.value;
      S.values = clone(S.config.presets[name]);
      setAllControls();
      choosePreset(name);
      S.lastChanged = null;
      requestAnalysis();
    });
    // Load a whole scenario (SI) into the controls and analyse it (sweep.js: a clicked cell).
    S.load = (values) => {
      S.values = clone(values);
      setAllControls();
      choosePreset("");
      S.lastChanged = null;
      requestAnalysis();
    };
    $("#reset").addEventListener("click", () => {
      S.values = clone(S.config.defaults);
      setAllControls();
      choosePreset(paper);
      S.lastChanged = null;
      requestAnalysis();
    });
    $("#play").addEventListener("click", () => setPlaying(!S.playing));
    $("#scrub").addEventListener("input", (e) => setTime(Number(e.target.value)));
    $("#speed").addEventListener("change", (e) => { S.speed = Number(e.target.value); });
    $("#loop").addEventListener("change", (e) => { S.loop = e.target.checked; });
    for (const b of document.querySelectorAll("[data-download]")) {
      b.addEventListener("click", () => { $("#downloads").open = false; download(b.dataset.download); });
    }
    for (const p of PANELS) resizer.observe(document.getElementById("plot-" + p.id));
    window.dispatchEvent(new CustomEvent("exo:init", { detail: S })); // may restore a shared link
    window.addEventListener("pagehide", () => {
      S.closing = true;
      navigator.sendBeacon(`/api/v1/ui/session/${S.sid}/close`);
    });
    connectSocket();
    startScene();
    await requestAnalysis();
    while (S.rendering || S.pending) await new Promise((r) => setTimeout(r, 20));
    setTime(S.timeline.start);
    document.body.dataset.ready = "1";
  }

  // Called by main.js once every module of the page has registered its listeners.
  S.start = () => init().catch((e) => { console.error(e); banner(`The app failed to start: ${e.message}`); });
})();
