/* ExoCrutch: independent verification in MuJoCo, on demand.
 *
 * A "Verify in MuJoCo" button in the header POSTs the page's scenario (window.exo.values) to
 * /api/v1/verify?data=true in the background (the sliders stay live; a spinner shows the elapsed
 * time). The answer is kept with the scenario it was computed for: while the page shows that
 * scenario, MuJoCo's traces are overlaid on figs. 7, 8, 11(b) and the MuJoCo lift-off grid is
 * marked on fig. 12, MuJoCo's foot forces with free legs on real foot contacts are overlaid on the
 * feet panel with the first lift or slide marked (re-applied after every render, app.js dispatches "exo:rendered"), and a
 * verdict chip sits in the summary strip. When the scenario changes the overlays go (the plots
 * are redrawn without them) and the chip says the result is stale.
 */
(() => {
  "use strict";

  const META = "mujoco-overlay";
  const MAX_POINTS = 200;
  const V = { result: null, running: null, error: null };
  window.exoVerify = V; // for tests

  const key = () => JSON.stringify(window.exo && window.exo.values);

  const style = document.createElement("style");
  style.textContent = `
    .verify-btn { white-space: nowrap; }
    .verify-progress { display: inline-flex; align-items: center; gap: 6px; font-size: 13px; color: #ffd77a; }
    .verify-progress[hidden] { display: none; }
    .verdict.mujoco { border-style: dashed; }
    .verdict.mujoco.stale { opacity: 0.75; }
  `;
  document.head.append(style);

  function el(tag, attrs = {}, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v);
    }
    e.append(...kids);
    return e;
  }

  const button = el("button", { type: "button", class: "verify-btn", "data-testid": "verify",
    title: "Replay this scenario in MuJoCo and compare (takes a few seconds)", text: "Verify in MuJoCo" });
  const progress = el("span", { class: "verify-progress", "data-testid": "verify-progress", hidden: "", "aria-live": "polite" },
    el("span", { class: "spinner" }), el("span", { class: "verify-text", text: "verifying in MuJoCo…" }));
  const actions = document.querySelector("header .actions");
  if (actions) actions.prepend(progress, button);

  const stride = (n) => Math.max(1, Math.ceil(n / MAX_POINTS));
  function pick(arr, step) {
    const out = [];
    for (let i = 0; i < arr.length; i += step) out.push(arr[i]);
    if (arr.length && (arr.length - 1) % step) out.push(arr[arr.length - 1]);
    return out;
  }
  const fmtPct = (x) => (x == null ? "–" : (100 * x).toFixed(1) + " %");
  const fmtE = (x) => (x == null ? "–" : Number(x).toExponential(1));

  function colorOf(gd, name) {
    const i = (gd.data || []).findIndex((t) => t.name === name);
    return window.exoPaths.lineColor(gd, i);
  }

  function traceFor(gd, engineName, x, y, extra = {}) {
    return {
      type: "scatter", mode: "markers", name: "MuJoCo " + engineName, x, y, meta: META,
      legendgroup: "mujoco", hovertemplate: "MuJoCo " + engineName + ": %{y:.4g}<extra></extra>",
      // White dots ringed in the engine curve's colour: visible on top of the matching line.
      marker: { symbol: "circle", size: 6, color: "white", maxdisplayed: 80,
        line: { width: 1.6, color: colorOf(gd, engineName) || "#111" } },
      ...extra,
    };
  }

  async function clearOverlays(gd) {
    if (!gd || !gd.data) return;
    const idx = gd.data.map((t, i) => (t.meta === META ? i : -1)).filter((i) => i >= 0);
    if (idx.length) await Plotly.deleteTraces(gd, idx);
  }

  function fig7Traces(gd, s1) {
    const step = stride(s1.t.length);
    const t = pick(s1.t, step);
    const engine = (gd.data || []).filter((tr) => tr.meta !== META && !tr.legendgroup);
    // One legend entry for all seven (the colours match the engine's curves).
    const key = { type: "scatter", mode: "markers", name: "MuJoCo (○, same colours)", meta: META, legendgroup: "mujoco",
      x: [null], y: [null], marker: { symbol: "circle", size: 6, color: "white", line: { width: 1.6, color: "#333" } }, hoverinfo: "skip" };
    return [key, ...s1.effort_names.map((name, j) => {
      const tr = engine.find((e) => e.name && e.name.split(" ")[0] === name.replace(/^tau/, "τ"));
      const label = tr ? tr.name : name;
      return traceFor(gd, label, t, pick(s1.efforts.map((row) => row[j]), step),
        { xaxis: tr ? tr.xaxis || "x" : "x", yaxis: tr ? tr.yaxis || "y" : "y", showlegend: false });
    })];
  }

  function fig8Traces(gd, s1) {
    const step = stride(s1.t.length);
    const t = pick(s1.t, step);
    return [
      traceFor(gd, "crutch tip λn", t, pick(s1.crutch_force.map((r) => r[1]), step)),
      traceFor(gd, "stance foot λn", t, pick(s1.foot_force.map((r) => r[1]), step)),
    ];
  }

  function fig11Traces(gd, s2) {
    if (!s2 || !s2.tip || !s2.tip.length) return [];
    const step = stride(s2.tip.length);
    return [{
      type: "scatter", mode: "lines+markers", name: "MuJoCo tip path", meta: META, legendgroup: "mujoco",
      xaxis: "x2", yaxis: "y2", legend: "legend2", x: pick(s2.tip.map((r) => r[0]), step), y: pick(s2.tip.map((r) => r[1]), step),
      line: { color: "#111", dash: "dot", width: 1.5 },
      marker: { symbol: "circle", size: 6, color: "white", maxdisplayed: 30, line: { width: 1.6, color: "#111" } },
      hovertemplate: "MuJoCo tip x %{x:.4f}, z %{y:.4f}<extra></extra>",
    }];
  }

  // The feet panel: MuJoCo's ground force on each foot with free legs on real foot contacts
  // (engine/verify/feet.py), beside the engine's stage2.feet; gaps once the body has fallen.
  function feetTraces(gd, ft) {
    if (!ft || !ft.t || !ft.t.length) return [];
    const step = stride(ft.t.length);
    const t = pick(ft.t, step);
    const out = [
      traceFor(gd, "rear Fz", t, pick(ft.rear_fz, step)),
      traceFor(gd, "front Fz", t, pick(ft.front_fz, step)),
      traceFor(gd, "total Fz", t, pick(ft.total_fz, step)),
    ];
    if (ft.event) {
      const seen = `MuJoCo: the ${ft.event.foot} foot ${ft.event.kind}`;
      out.push({ type: "scatter", mode: "markers+text", name: seen, meta: META, legendgroup: "mujoco",
        x: [ft.event.t], y: [0], text: [seen], textposition: "top right", textfont: { size: 11, color: "#111" },
        marker: { symbol: "star", size: 14, color: "#111" }, hovertemplate: seen + " at t = %{x:.3f} s<extra></extra>" });
    }
    return out;
  }

  function fig12Traces(lo) {
    const sep = { x: [], y: [] }, stay = { x: [], y: [] }, bad = { x: [], y: [] };
    lo.tau5.forEach((t5, i) => {
      const s = lo.mujoco_separated[i];
      (s ? sep : stay).x.push(t5); (s ? sep : stay).y.push(lo.f6[i]);
      if (Boolean(s) !== Boolean(lo.engine_region[i])) { bad.x.push(t5); bad.y.push(lo.f6[i]); }
    });
    const base = { type: "scatter", mode: "markers", meta: META, legendgroup: "mujoco", xaxis: "x", yaxis: "y" };
    return [
      { ...base, name: "MuJoCo: tip lifts off", ...sep, marker: { symbol: "circle", size: 5, color: "rgba(44,160,44,0.75)" },
        hovertemplate: "MuJoCo lifts off at τ5 %{x:.4g}, f6 %{y:.4g}<extra></extra>" },
      { ...base, name: "MuJoCo: tip stays down", ...stay, marker: { symbol: "x-thin", size: 5, color: "rgba(120,120,120,0.8)", line: { width: 1.2, color: "rgba(120,120,120,0.8)" } },
        hovertemplate: "MuJoCo stays down at τ5 %{x:.4g}, f6 %{y:.4g}<extra></extra>" },
      { ...base, name: `MuJoCo ≠ eq. 32 (${bad.x.length})`, ...bad, marker: { symbol: "circle-open", size: 13, color: "#d62728", line: { width: 2.2 } },
        hovertemplate: "disagreement at τ5 %{x:.4g}, f6 %{y:.4g}<extra></extra>" },
    ];
  }

  let applying = Promise.resolve();
  function applyOverlays() {
    applying = applying.then(async () => {
      const r = V.result;
      const ids = ["fig7", "fig8", "fig11", "feet", "fig12"];
      const gds = Object.fromEntries(ids.map((id) => [id, document.getElementById("plot-" + id)]));
      for (const gd of Object.values(gds)) await clearOverlays(gd);
      if (!r || !r.report.data || r.key !== key()) return;
      const d = r.report.data;
      const add = async (id, traces) => { const gd = gds[id]; if (gd && gd.data && traces.length) await Plotly.addTraces(gd, traces); };
      await add("fig7", fig7Traces(gds.fig7, d.stage1));
      await add("fig8", fig8Traces(gds.fig8, d.stage1));
      await add("fig11", fig11Traces(gds.fig11, d.stage2));
      await add("feet", feetTraces(gds.feet, d.feet));
      if (d.liftoff) await add("fig12", fig12Traces(d.liftoff));
    }).catch((e) => console.warn("MuJoCo overlay:", e));
    return applying;
  }

  function summary(rep) {
    const s1 = rep.checks.filter((c) => c.name.startsWith("stage 1") && c.relative && !c.name.includes(" sim "));
    const worst = s1.reduce((m, c) => Math.max(m, c.error), 0);
    const lo = rep.data && rep.data.liftoff;
    const agree = lo ? `lift-off agreement ${fmtPct(lo.region_agreement)} (eq. 32), ${fmtPct(lo.consistency_agreement)} (modes)` : "";
    const ft = rep.data && rep.data.feet;
    const feet = !ft ? "" : `feet: the engine says they ${ft.predicted_down ? "stay down" : "do not hold"}, in MuJoCo `
      + (ft.event ? `the ${ft.event.foot} foot ${ft.event.kind} at ${ft.event.t.toFixed(3)} s` : "both stay down");
    return `stage 1 worst relative error ${fmtE(worst)}` + (agree ? "; " + agree : "") + (feet ? "; " + feet : "");
  }

  function chip() {
    const root = document.getElementById("verdicts");
    if (!root) return;
    const old = root.querySelector("[data-verdict='mujoco']");
    if (old) old.remove();
    let cls, mark, title, reason;
    const r = V.result;
    if (V.running) {
      cls = "na"; mark = "…"; title = "MuJoCo verifying…"; reason = "replaying this scenario in MuJoCo";
    } else if (V.error) {
      cls = "bad"; mark = "!"; title = "MuJoCo verification failed"; reason = V.error;
    } else if (!r) {
      return;
    } else {
      const failed = r.report.checks.filter((c) => !c.passed).map((c) => c.name);
      cls = r.report.passed ? "ok" : "bad"; mark = r.report.passed ? "✓" : "✗";
      title = r.report.passed ? "MuJoCo agrees" : "MuJoCo disagrees: " + failed.join(", ");
      reason = summary(r.report);
      if (r.key !== key()) { cls = "na stale"; mark = "–"; title += " (stale)"; reason = "scenario changed since — press Verify in MuJoCo again. " + reason; }
    }
    root.append(el("div", { class: "verdict mujoco " + cls, "data-verdict": "mujoco", "data-testid": "verify-chip",
      "data-ok": String(cls === "ok"), title: r ? r.report.notes.join("\n") : "" },
    el("div", { class: "v-title" }, el("span", { class: "badge", text: mark }), title),
    el("div", { class: "v-reason", text: reason })));
  }

  let ticker = null;
  function setProgress(on) {
    progress.hidden = !on;
    clearInterval(ticker);
    if (!on) return;
    const t0 = performance.now();
    const text = progress.querySelector(".verify-text");
    const tick = () => { text.textContent = `verifying in MuJoCo… ${((performance.now() - t0) / 1000).toFixed(0)} s`; };
    tick();
    ticker = setInterval(tick, 500);
  }

  async function verify() {
    if (V.running) V.running.abort();
    const controller = new AbortController();
    V.running = controller; V.error = null;
    const k = key();
    setProgress(true); chip();
    try {
      const res = await fetch("/api/v1/verify?data=true", {
        method: "POST", headers: { "Content-Type": "application/json" }, body: k, signal: controller.signal });
      const body = await res.json().catch(() => null);
      if (V.running !== controller) return;
      if (!res.ok) throw new Error((body && (typeof body.detail === "string" ? body.detail : JSON.stringify(body.detail))) || `HTTP ${res.status}`);
      V.result = { key: k, report: body };
    } catch (e) {
      if (e.name === "AbortError" || V.running !== controller) return;
      V.error = String(e.message || e);
    } finally {
      if (V.running === controller) { V.running = null; setProgress(false); }
    }
    chip();
    await applyOverlays();
    V.applied = V.result && V.result.key === key() ? V.result.key : null;
  }

  button.addEventListener("click", verify);
  window.addEventListener("exo:rendered", () => { chip(); applyOverlays(); });
  window.addEventListener("exo:parts", () => applyOverlays()); // panels drawn after the render
})();
